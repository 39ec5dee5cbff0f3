//! Scaling of the maneuver with the number of modes (docs/performance.md, issue 13 item 4):
//! maneuver 1 (1000 s, rtol 1e-8, atol 1e-10, output at the end) for RK45, DOP853 and
//! LAWSON45: evaluations, steps and the wall-clock median of `REPS` runs (RK45 and DOP853
//! skipped above `MAX_EXPLICIT` modes).  Bodies: `cross` = the four-boom cross with in- and
//! out-of-plane modes, `n_elements = max(6, ⌈n/8⌉)` per boom (the issue's body; valid to
//! about 40 modes: at n = 100 with 13 elements the truncated mass matrix of its 21 Hz modes
//! loses definiteness at t = 3.5 s under any integrator); `random` = the benches'
//! `random_body` (seeded 3-D modes at 0.05 (k + 1) rad/s, any n).
//!
//! ```text
//! cargo run --release -p sailcore-benches --example scaling -- cross 3 6 10 20 40
//! cargo run --release -p sailcore-benches --example scaling -- random 3 10 20 50 100
//! ```

use std::sync::Arc;
use std::time::Instant;

use sailcore_benches::{pressure_model, random_body, run_maneuver_with};
use sailcore_core::examples::{boom_cross, BoomCross};
use sailcore_core::Method;

fn main() {
    let which = std::env::args().nth(1).unwrap_or_else(|| "cross".into());
    let args: Vec<usize> = std::env::args().skip(2).filter_map(|a| a.parse().ok()).collect();
    let modes = if args.is_empty() { vec![3, 6, 10, 20, 50, 100] } else { args };
    let reps: usize = std::env::var("REPS").ok().and_then(|s| s.parse().ok()).unwrap_or(3);
    let max_explicit: usize = std::env::var("MAX_EXPLICIT").ok().and_then(|s| s.parse().ok()).unwrap_or(100);
    for n in modes {
        let n_elements = 6usize.max(n.div_ceil(8));
        let body = match which.as_str() {
            "cross" => Arc::new(boom_cross(&BoomCross { n_modes: n, in_plane: true, n_elements, ..Default::default() }).expect("valid cross")),
            "random" => random_body(n, 7),
            other => panic!("unknown body {other:?}: cross | random"),
        };
        let top_hz = body.omega().iter().fold(0.0f64, |m, w| m.max(*w)) / (2.0 * std::f64::consts::PI);
        let model = pressure_model(body);
        for method in [Method::Rk45, Method::Dop853, Method::Lawson45] {
            if method != Method::Lawson45 && n > max_explicit {
                continue;
            }
            let mut times = Vec::new();
            let (mut nfev, mut nsteps) = (0, 0);
            for _ in 0..reps {
                let t0 = Instant::now();
                (_, nfev, nsteps) = run_maneuver_with(&model, 1000.0, method);
                times.push(t0.elapsed().as_secs_f64());
            }
            times.sort_by(f64::total_cmp);
            let t = times[times.len() / 2];
            println!(
                "{which} n {n:3} ne {n_elements:2} top {top_hz:7.3} Hz  {:8}  nfev {nfev:8}  nsteps {nsteps:7}  {:10.3} ms  {:7.3} us/eval",
                method.name(),
                1e3 * t,
                1e6 * t / nfev as f64
            );
        }
    }
}
