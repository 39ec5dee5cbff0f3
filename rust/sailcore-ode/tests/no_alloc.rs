//! Nothing is allocated after construction: stepping, stop times, dense output, the
//! driver and fixed steps, counted by a global allocator.

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::ops::ControlFlow;

use common::*;
use sailcore_ode::{Dop853, Dopri5, Options};

struct Counting;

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

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCS.with(|c| c.get())
}

#[test]
fn no_allocation_after_construction() {
    let start = allocations();
    let mut rk = Dopri5::new(4, Options::with_tol(1e-9, 1e-12)).unwrap();
    assert!(
        allocations() > start,
        "the counter sees the construction's buffers"
    );
    let mut sys = Arenstorf;
    let t_eval: Vec<f64> = (0..170).map(|i| i as f64 * 0.1).collect();
    let mut out = [0.0; 4];
    let mut sum = 0.0;
    let before = allocations();

    rk.init(0.0, &Y0_ARENSTORF).unwrap();
    rk.set_stop_time(1.0).unwrap();
    while !rk.step(&mut sys).unwrap().stop_reached {
        rk.interpolate_into(rk.t_old() + 0.5 * (rk.t() - rk.t_old()), &mut out)
            .unwrap();
    }
    rk.integrate(&mut sys, T_ARENSTORF, &t_eval[10..], |_, _, y| {
        sum += y[0];
        ControlFlow::Continue(())
    })
    .unwrap();
    let mut y = Y0_ARENSTORF;
    rk.step_fixed_substeps(&mut sys, 0.0, &mut y, 0.1, 10)
        .unwrap();

    assert_eq!(
        allocations() - before,
        0,
        "allocations in the integration loop"
    );
    assert!(sum.is_finite());
}

#[test]
fn dop853_allocates_nothing_after_construction() {
    let mut rk = Dop853::new(4, Options::with_tol(1e-11, 1e-12)).unwrap();
    let mut sys = Arenstorf;
    let t_eval: Vec<f64> = (0..170).map(|i| i as f64 * 0.1).collect();
    let mut sum = 0.0;
    let before = allocations();
    rk.init(0.0, &Y0_ARENSTORF).unwrap();
    rk.integrate(&mut sys, T_ARENSTORF, &t_eval, |_, _, y| {
        sum += y[0];
        ControlFlow::Continue(())
    })
    .unwrap();
    let mut y = Y0_ARENSTORF;
    rk.step_fixed(&mut sys, 0.0, &mut y, 0.01).unwrap();
    assert_eq!(
        allocations() - before,
        0,
        "allocations in the integration loop"
    );
    assert!(sum.is_finite());
}
