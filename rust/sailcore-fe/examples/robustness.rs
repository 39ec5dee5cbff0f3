//! The pipeline on sails other than the paper's (a user changing sizes, films, prestress).
use sailcore_fe::{analyze, AnalysisOptions, SailParams, PAPER_PRESSURE};

fn main() {
    let b = SailParams::default();
    let variants: Vec<(&str, SailParams, f64)> = vec![
        ("20 m booms", SailParams { boom_length: 20.0, boom_radius: 0.05, ..b.clone() }, PAPER_PRESSURE),
        ("50 m booms", SailParams { boom_length: 50.0, ..b.clone() }, PAPER_PRESSURE),
        ("200 m booms", SailParams { boom_length: 200.0, ..b.clone() }, PAPER_PRESSURE),
        ("film 7.5 um", SailParams { film_thickness: 7.5e-6, ..b.clone() }, PAPER_PRESSURE),
        ("prestress x0.25", SailParams { hub_cable_stress: 0.0475e9, tip_cable_stress: 0.03e9, ..b.clone() }, PAPER_PRESSURE),
        ("prestress x4", SailParams { hub_cable_stress: 0.76e9, tip_cable_stress: 0.48e9, ..b.clone() }, PAPER_PRESSURE),
        ("pressure x10", b.clone(), 10.0 * PAPER_PRESSURE),
        ("pressure x0.1", b.clone(), 0.1 * PAPER_PRESSURE),
        ("mesh d=5", SailParams { film_divisions: 5, ..b.clone() }, PAPER_PRESSURE),
        ("booms 10 el", SailParams { boom_elements: 10, ..b.clone() }, PAPER_PRESSURE),
        ("stiff booms (t x10)", SailParams { boom_thickness: 7.5e-5, ..b.clone() }, PAPER_PRESSURE),
    ];
    for (name, p, pr) in variants {
        let t = std::time::Instant::now();
        match analyze(&p, &AnalysisOptions { pressure: pr, n_modes: 3, ..Default::default() }, None) {
            Ok(a) => println!("{name:<22} ok: f {:?} defl {:.4} res {:.1e}/{:.1e} slack {} {:.2}s", a.modes.frequencies_hz().iter().map(|f| format!("{f:.5}")).collect::<Vec<_>>(), a.max_deflection, a.pretension.residual_norm, a.loading.residual_norm, a.stress_loaded.states[2], t.elapsed().as_secs_f64()),
            Err(e) => println!("{name:<22} FAILED: {e} ({:.2}s)", t.elapsed().as_secs_f64()),
        }
    }
}
