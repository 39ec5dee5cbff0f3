//! Size limits of what scales with user input: the samples a run stores, the nodes and
//! modes an example builder makes, the nodal field of many states.  Each is estimated
//! before it is allocated and refused with [`CoreError::InvalidInput`] naming the argument
//! and the estimate when it exceeds [`MAX_BYTES`]; what stays under the cap is reserved
//! with fallible allocation ([`try_reserve`]) so that a process with less memory (an
//! address-space limit, a busy machine) gets [`CoreError::OutOfMemory`] — Python's
//! `MemoryError` — instead of an abort.  `sailcore_fe::limits` does the same for the FE
//! model.

use crate::error::human_bytes;
use crate::error::CoreError;
use sailcore_ode::Num;

/// Largest estimated memory of one user-scaled allocation group accepted, bytes (2 GiB):
/// a run's stored samples, an example body, a nodal-displacement field.  The Python side
/// copies what the core returns once more, so the peak is about twice this.
pub const MAX_BYTES: u64 = 2 << 30;

/// Largest number of substeps of one `step` (and of steps a run may need at its
/// `max_step`): the default `max_steps` of a run.
pub const MAX_SUBSTEPS: usize = 10_000_000;

/// `Ok` when `bytes` ≤ [`MAX_BYTES`]; else an input error on `field` saying what it asked
/// for (`got`, e.g. "200000000 samples") and the estimate.
pub fn check_bytes(field: &str, got: impl std::fmt::Display, bytes: u64) -> Result<(), CoreError> {
    if bytes <= MAX_BYTES {
        return Ok(());
    }
    Err(CoreError::InvalidInput {
        field: field.to_string(),
        expected: format!("a size whose memory estimate is at most {} (too large)", human_bytes(MAX_BYTES)),
        got: format!("{got}, which would need about {}", human_bytes(bytes)),
    })
}

/// `count · per_item · 8` bytes (saturating): the memory of `count` items of `per_item`
/// f64 values.
pub fn f64_bytes(count: u64, per_item: u64) -> u64 {
    count.saturating_mul(per_item).saturating_mul(8)
}

/// Reserve room for `additional` more elements in `v` without aborting on failure:
/// [`CoreError::OutOfMemory`] naming `what`.
pub fn try_reserve<T>(v: &mut Vec<T>, additional: usize, what: &str) -> Result<(), CoreError> {
    v.try_reserve_exact(additional).map_err(|_| CoreError::OutOfMemory {
        what: what.to_string(),
        bytes: (additional as u64).saturating_mul(std::mem::size_of::<T>() as u64),
    })
}

/// A message-ready count ("2e8", "30000").
pub fn count(n: u64) -> String {
    Num(n as f64).to_string()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn estimates_over_the_cap_are_refused_with_the_field_and_the_estimate() {
        assert!(check_bytes("t_eval", "10 samples", 800).is_ok());
        let e = check_bytes("t_eval", "2e8 samples", f64_bytes(200_000_000, 41)).unwrap_err();
        let s = e.to_string();
        assert!(s.starts_with("invalid t_eval: "), "{s}");
        assert!(s.contains("65.6 GB") && s.contains("at most 2.1 GB") && s.contains("too large") && s.contains("2e8 samples"), "{s}");
        assert_eq!(f64_bytes(u64::MAX, 3), u64::MAX);
    }

    #[test]
    fn a_failed_reservation_is_an_error_not_an_abort() {
        let mut v: Vec<f64> = Vec::new();
        let e = try_reserve(&mut v, usize::MAX / 4, "samples").unwrap_err();
        assert!(matches!(e, CoreError::OutOfMemory { .. }), "{e}");
        assert!(e.to_string().contains("samples"), "{e}");
        try_reserve(&mut v, 10, "samples").unwrap();
        assert!(v.capacity() >= 10);
    }
}
