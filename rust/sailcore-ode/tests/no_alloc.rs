//! Nothing is allocated after construction: stepping, stop times, dense output, the
//! driver and fixed steps, counted by a global allocator.

mod common;

use std::ops::ControlFlow;

use common::*;
use sailcore_ode::alloc_count::{allocations, Counting};
use sailcore_ode::{Dop853, Dopri5, Options, Stepper};

#[global_allocator]
static GLOBAL: Counting = Counting;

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
