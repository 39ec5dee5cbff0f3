//! Fit the nonlinear reduced body of the sail and print what the fit did:
//! `cargo run --release -p sailcore-fe --example fit_nonlinear [film_divisions boom_elements]`.
use nalgebra::Vector3;
use sailcore_core::{LoadSpec, NodeRef, PressureLaw, PAPER_PRESSURE};
use sailcore_fe::{nonlinear_body, NonlinearOptions, SailParams};

fn main() {
    let args: Vec<usize> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let mut params = SailParams::default();
    if let [f, b] = args[..] {
        params.film_divisions = f;
        params.boom_elements = b;
    }
    let loads = [
        LoadSpec::SolarPressure { law: PressureLaw::Constant(PAPER_PRESSURE), reference_pressure: PAPER_PRESSURE },
        LoadSpec::PointForce { node: NodeRef::Probe("tip3".into()), force: Vector3::new(0.0, 0.0, 0.01), follower: true, scale: None },
    ];
    let t = std::time::Instant::now();
    let fit = nonlinear_body(&params, &loads, &NonlinearOptions::default(), Some(&|s: &str| eprintln!("{s}")), None).unwrap();
    println!("coordinates {:?}", fit.coordinates);
    println!("samples {} timings {:?} total {:.2} s", fit.samples.len(), fit.timings, t.elapsed().as_secs_f64());
    println!("residuals: force {:.3e} expansion {:.3e}", fit.force_residual, fit.expansion_residual);
    println!("range {:?}", fit.body.nonlinear().unwrap().fitted_range());
}
