//! Deterministic workloads for `valgrind --tool=callgrind` (instruction counts are stable on a
//! shared, noisy machine where wall-clock timings are not).  See docs/performance.md.
//!
//! ```text
//! cargo build --release -p sailcore-benches --example profile
//! valgrind --tool=callgrind target/release/examples/profile rhs 3 100000
//! valgrind --tool=callgrind target/release/examples/profile maneuver 3 1
//! valgrind --tool=callgrind target/release/examples/profile step 3 100000
//! target/release/examples/profile rhs-min 20 2000   # wall clock, fastest of 200 batches
//! ```
//! (`maneuver-sail`, `step-sail`: the same on sailcore-fe's default sail; the FE analysis
//! is in the count, so subtract a run with 0 repetitions.)
//! The nonlinear model against the foreshortening one on the same random body (issue 24
//! item 3): `rhs-nonlinear n reps` (beside `rhs n reps`), `rhs-nonlinear-min n reps`,
//! `step-random n reps [RK45|LAWSON45]` and `step-nonlinear n reps [RK45|LAWSON45]` (held
//! torque and force, `step(0.1, 1)`), `linearize n reps` and `linearize-nonlinear n reps`
//! (torque and tip-1 force in; attitude, rates and tip 1 out; `linearize-min`,
//! `linearize-nonlinear-min`: wall clock, the fastest of `reps` single calls).
//! Prints nothing but a checksum (so the work is not optimised away) and the counters.

use std::hint::black_box;

use sailcore_benches::{
    control_simulator, cross_model, default_sail, generic_state, maneuver_model, nonlinear_rhs_model, pressure_model, rhs_model, run_maneuver,
    run_maneuver_with,
};
use sailcore_core::dynamics::rhs;
use sailcore_core::{Controls, Drive, Formulation, Input, Method, Output, Workspace};

fn main() {
    #[cfg(target_arch = "x86_64")]
    if std::env::var_os("SAILCORE_FTZ").is_some() {
        // Flush denormals to zero (FTZ | DAZ), as some Python extension modules leave the
        // MXCSR: an experiment on denormal costs (docs/performance-history.md).
        #[allow(deprecated)]
        unsafe {
            std::arch::x86_64::_mm_setcsr(std::arch::x86_64::_mm_getcsr() | 0x8040)
        };
    }
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(String::as_str).unwrap_or("rhs");
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3);
    let reps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    match what {
        "rhs" | "rhs-conventional" | "rhs-min" | "rhs-nonlinear" | "rhs-nonlinear-min" => {
            let model = match what {
                "rhs-conventional" => rhs_model(n, Formulation::Conventional),
                "rhs-nonlinear" | "rhs-nonlinear-min" => nonlinear_rhs_model(n),
                _ => rhs_model(n, Formulation::Foreshortening),
            };
            let mut ws = Workspace::new(&model);
            let y = generic_state(&model, 1);
            let controls = Controls { modal_force: vec![0.0; n], ..Controls::default() };
            let drive = Drive::free(&controls);
            let mut dydt = vec![0.0; model.state_dim()];
            let mut evaluate = || {
                rhs(&model, &mut ws, 0.0, black_box(&y), &drive, &mut dydt).unwrap();
                dydt[model.state_dim() - 1]
            };
            if what.ends_with("-min") {
                // Wall clock on a shared machine: the fastest of 200 batches of `reps`
                // evaluations (interference only ever adds time), in ns per evaluation.
                let mut best = f64::INFINITY;
                for _ in 0..200 {
                    let start = std::time::Instant::now();
                    for _ in 0..reps {
                        black_box(evaluate());
                    }
                    best = best.min(start.elapsed().as_secs_f64() * 1e9 / reps as f64);
                }
                println!("{what} n={n} {best:.1} ns per evaluation (fastest of 200 batches of {reps})");
            } else {
                let sum: f64 = (0..reps).map(|_| evaluate()).sum();
                println!("rhs n={n} reps={reps} checksum={sum:e}");
            }
        }
        "maneuver" | "maneuver-sail" => {
            let model = if what == "maneuver" { maneuver_model(n, Formulation::Foreshortening) } else { pressure_model(default_sail(n)) };
            for _ in 0..reps {
                let (sim, nfev, nsteps) = run_maneuver(&model, 1000.0);
                println!("maneuver n={n} nfev={nfev} nsteps={nsteps} z={:e}", sim.state().y[model.layout().position()][2]);
            }
        }
        "step" | "step-sail" => {
            let model = if what == "step" { maneuver_model(n, Formulation::Foreshortening) } else { pressure_model(default_sail(n)) };
            let mut sim = control_simulator(&model, 3);
            for _ in 0..reps {
                sim.step(0.1, 1).unwrap();
            }
            println!("step n={n} reps={reps} z={:e}", sim.state().y[model.layout().position()][2]);
        }
        "step-random" | "step-nonlinear" => {
            let model = if what == "step-nonlinear" { nonlinear_rhs_model(n) } else { rhs_model(n, Formulation::Foreshortening) };
            let method = match args.get(4).map(String::as_str).unwrap_or("RK45") {
                "LAWSON45" => Method::Lawson45,
                "RK45" => Method::Rk45,
                other => panic!("method {other:?}: RK45 | LAWSON45"),
            };
            let mut sim = control_simulator(&model, 3);
            sim.set_step_method(method).unwrap();
            for _ in 0..reps {
                sim.step(0.1, 1).unwrap();
            }
            println!("{what} n={n} reps={reps} {} z={:e}", method.name(), sim.state().y[model.layout().position()][2]);
        }
        "linearize" | "linearize-nonlinear" | "linearize-min" | "linearize-nonlinear-min" => {
            let model = if what.starts_with("linearize-nonlinear") { nonlinear_rhs_model(n) } else { rhs_model(n, Formulation::Foreshortening) };
            let y = generic_state(&model, 1);
            let controls = Controls { modal_force: vec![0.0; n], ..Controls::default() };
            let inputs = [Input::Torque, Input::ProbeForce("tip1".into())];
            let outputs = [Output::Attitude, Output::Omega, Output::Probe("tip1".into())];
            let (mut sum, mut best) = (0.0, f64::INFINITY);
            for _ in 0..reps {
                // each call is far shorter than a time slice: its fastest is an unloaded one
                let start = std::time::Instant::now();
                let lin = sailcore_core::linear::linearize(&model, 0.0, black_box(&y), &controls, &inputs, &outputs).unwrap();
                best = best.min(start.elapsed().as_secs_f64() * 1e6);
                sum += lin.a[(0, 0)];
            }
            if what.ends_with("-min") {
                println!("{what} n={n} {best:.1} us per linearization (fastest of {reps})");
            } else {
                println!("{what} n={n} reps={reps} checksum={sum:e}");
            }
        }
        "time-sail" => {
            // Wall-clock medians in this process (not for callgrind): the default sail's
            // maneuver with the model as built, and with a fresh copy of it.
            let built = pressure_model(default_sail(n));
            let fresh = std::sync::Arc::new((*built).clone());
            for (label, model) in [("as built", &built), ("fresh copy", &fresh), ("as built", &built)] {
                let mut times: Vec<f64> = (0..reps.max(1))
                    .map(|_| {
                        let t0 = std::time::Instant::now();
                        black_box(run_maneuver(model, 1000.0));
                        t0.elapsed().as_secs_f64()
                    })
                    .collect();
                times.sort_by(f64::total_cmp);
                println!("maneuver-sail {label}: median {:.3} ms", 1e3 * times[times.len() / 2]);
            }
        }
        "integrals" => {
            // The integral constants against the number of nodes: the skewed cross with
            // `reps` nodes per boom (4 reps + 2 nodes), n modes, built once (subtract
            // the body: run `integrals-body` with the same arguments).
            let body = sailcore_core::examples::skewed_cross(n, reps, 106.0);
            let ints = sailcore_core::ModalIntegrals::new(black_box(&body), Formulation::Foreshortening);
            println!("integrals n={n} nodes={} mass={:e}", body.n_nodes(), ints.total_mass());
        }
        "integrals-body" => {
            let body = sailcore_core::examples::skewed_cross(n, reps, 106.0);
            println!("body n={n} nodes={}", black_box(&body).n_nodes());
        }
        "cross-RK45" | "cross-DOP853" | "cross-LAWSON45" => {
            // Maneuver 1 on the issue-13 cross (in- and out-of-plane modes), by method.
            let method = sailcore_core::Method::from_name(&what["cross-".len()..]).expect("a method name");
            let model = cross_model(n);
            let mut times = Vec::new();
            for _ in 0..reps {
                let t0 = std::time::Instant::now();
                let (sim, nfev, nsteps) = run_maneuver_with(&model, 1000.0, method);
                times.push(t0.elapsed().as_secs_f64());
                println!("cross n={n} {} nfev={nfev} nsteps={nsteps} q0={:e}", method.name(), sim.state().y[model.layout().q()][0]);
            }
            times.sort_by(f64::total_cmp);
            if let Some(t) = times.get(times.len() / 2) {
                println!("median {:.3} ms (wall; not meaningful under callgrind)", 1e3 * t);
            }
        }
        other => panic!("unknown workload {other:?}: rhs | rhs-conventional | maneuver | maneuver-sail | step | step-sail | cross-RK45 | cross-DOP853 | cross-LAWSON45"),
    }
}
