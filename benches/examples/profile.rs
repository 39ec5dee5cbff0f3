//! Deterministic workloads for `valgrind --tool=callgrind` (instruction counts are stable on a
//! shared, noisy machine where wall-clock timings are not).  See docs/performance.md.
//!
//! ```text
//! cargo build --release -p sailcore-benches --example profile
//! valgrind --tool=callgrind target/release/examples/profile rhs 3 100000
//! valgrind --tool=callgrind target/release/examples/profile maneuver 3 1
//! valgrind --tool=callgrind target/release/examples/profile step 3 100000
//! ```
//! (`maneuver-sail`, `step-sail`: the same on sailcore-fe's default sail; the FE analysis
//! is in the count, so subtract a run with 0 repetitions.)
//! Prints nothing but a checksum (so the work is not optimised away) and the counters.

use std::hint::black_box;

use sailcore_benches::{control_simulator, default_sail, generic_state, maneuver_model, pressure_model, rhs_model, run_maneuver};
use sailcore_core::dynamics::rhs;
use sailcore_core::{Controls, Formulation, Workspace};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(String::as_str).unwrap_or("rhs");
    let n: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(3);
    let reps: usize = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(10_000);
    match what {
        "rhs" | "rhs-conventional" => {
            let f = if what == "rhs" { Formulation::Foreshortening } else { Formulation::Conventional };
            let model = rhs_model(n, f);
            let mut ws = Workspace::new(&model);
            let y = generic_state(&model, 1);
            let controls = Controls { modal_force: vec![0.0; n], ..Controls::default() };
            let mut dydt = vec![0.0; model.state_dim()];
            let mut sum = 0.0;
            for _ in 0..reps {
                rhs(&model, &mut ws, 0.0, black_box(&y), &controls, &mut dydt).unwrap();
                sum += dydt[model.state_dim() - 1];
            }
            println!("rhs n={n} reps={reps} checksum={sum:e}");
        }
        "maneuver" | "maneuver-sail" => {
            let model = if what == "maneuver" { maneuver_model(n, Formulation::Foreshortening) } else { pressure_model(default_sail(n)) };
            for _ in 0..reps {
                let (sim, nfev, nsteps) = run_maneuver(&model, 1000.0);
                println!("maneuver n={n} nfev={nfev} nsteps={nsteps} z={:e}", sim.state().y[2]);
            }
        }
        "step" | "step-sail" => {
            let model = if what == "step" { maneuver_model(n, Formulation::Foreshortening) } else { pressure_model(default_sail(n)) };
            let mut sim = control_simulator(&model, 3);
            for _ in 0..reps {
                sim.step(0.1, 1).unwrap();
            }
            println!("step n={n} reps={reps} z={:e}", sim.state().y[2]);
        }
        other => panic!("unknown workload {other:?}: rhs | rhs-conventional | maneuver | maneuver-sail | step | step-sail"),
    }
}
