//! Test support: a global allocator that counts allocations per thread, so that a test can
//! check that a code path allocates nothing (the other tests of the same binary, running on
//! other threads, do not count).  Use it in a test binary as
//!
//! ```ignore
//! #[global_allocator]
//! static GLOBAL: sailcore_ode::alloc_count::Counting = sailcore_ode::alloc_count::Counting;
//! let (allocs, value) = sailcore_ode::alloc_count::count(|| work());
//! ```

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The system allocator, counting `alloc` and `realloc` calls of the current thread.
pub struct Counting;

thread_local! {
    static ALLOCS: Cell<usize> = const { Cell::new(0) };
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations made so far on this thread (only counted where [`Counting`] is the global
/// allocator).
pub fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

/// Allocations made on this thread by `f`, and its value.
pub fn count<R>(f: impl FnOnce() -> R) -> (usize, R) {
    let before = allocations();
    let value = f();
    (allocations() - before, value)
}
