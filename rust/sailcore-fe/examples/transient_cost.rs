//! CPU cost of the full-order transient on the default mesh: `cargo run --release -p
//! sailcore-fe --example transient_cost -- [t_end] [mass_scaling_step]`.  Prints the stable
//! step, the steps and the seconds per 100 s of simulated time (docs/performance.md).

use sailcore_core::{LoadSpec, NodeRef, PressureLaw};
use sailcore_fe::{FreeSail, SailParams, TransientOptions, PAPER_PRESSURE};

/// CPU seconds of this process (user + system, from /proc/self/stat; 100 ticks per second).
fn cpu_seconds() -> f64 {
    let stat = std::fs::read_to_string("/proc/self/stat").unwrap_or_default();
    let rest = stat.rsplit(')').next().unwrap_or("");
    let f: Vec<f64> = rest.split_whitespace().map(|v| v.parse().unwrap_or(0.0)).collect();
    if f.len() > 13 { (f[11] + f[12]) / 100.0 } else { f64::NAN }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let t_end: f64 = args.get(1).map(|s| s.parse().expect("t_end")).unwrap_or(10.0);
    let mass_scaling: Option<f64> = args.get(2).map(|s| s.parse().expect("mass scaling step"));
    let opts = TransientOptions { mass_scaling, ..Default::default() };
    let t0 = std::time::Instant::now();
    let sail = FreeSail::new(&SailParams::default(), &opts, None, None).expect("set-up");
    let setup = t0.elapsed().as_secs_f64();
    let loads = [
        LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE },
        LoadSpec::PointForce { node: NodeRef::Probe("tip3".into()), force: [0.0, 0.0, 0.01].into(), follower: true, scale: None },
    ];
    let cpu0 = cpu_seconds();
    let run = sail.run(&loads, t_end, Some(&[0.0, t_end]), &opts, None, None).expect("run");
    let cpu = cpu_seconds() - cpu0;
    let r = &run.report;
    println!(
        "nodes {} stable step {:.4e} s, dt {:.4e} s, added mass {:.4e} kg of {:.3} kg, set-up {setup:.2} s, {} steps in {:.2} s: {:.1} s per 100 s, {:.1} us per step; CPU {cpu:.2} s: {:.1} CPU s per 100 s",
        sail.model.n_nodes(),
        r.stable_step,
        r.dt,
        r.added_mass,
        r.total_mass,
        r.steps,
        r.seconds,
        r.seconds * 100.0 / t_end,
        r.seconds / r.steps as f64 * 1e6,
        cpu * 100.0 / t_end
    );
}
