//! Sensitivity of the results to the open modelling choices and to the mesh
//! (docs/structure.md, "Open choices" and "Mesh convergence").  Prints one line per variant.
use sailcore_fe::{analyze, AnalysisOptions, CornerPlacement, FilmLaw, FilmTiling, SailParams, WrinkleTangent};

fn line(name: &str, p: &SailParams) {
    line_with(name, p, AnalysisOptions { n_modes: 6, ..Default::default() })
}

fn line_with(name: &str, p: &SailParams, opts: AnalysisOptions) {
    let t = std::time::Instant::now();
    match analyze(p, &opts, None) {
        Ok(a) => {
            let f = a.modes.frequencies_hz();
            let mass = a.body.mass_properties();
            println!(
                "{name:<28} f1 {:.6} f2 {:.6} f3 {:.6} f4 {:.6} | defl {:.4} | vM min {:.0}/{:.0} | wrinkled {}/{} slack {}/{} | M {:.3} Izz {:.0} | {:.2}s",
                f[0], f[1], f[2], f[3], a.max_deflection, a.stress_pretension.min_von_mises, a.stress_loaded.min_von_mises,
                a.stress_pretension.states[1], a.stress_loaded.states[1], a.stress_pretension.states[2], a.stress_loaded.states[2],
                mass.total_mass, mass.inertia[(2, 2)], t.elapsed().as_secs_f64()
            );
        }
        Err(e) => println!("{name:<28} failed: {e}"),
    }
}

fn main() {
    let base = SailParams::default();
    let args: Vec<String> = std::env::args().collect();
    let what = args.get(1).map(String::as_str).unwrap_or("all");
    if what == "all" || what == "choices" {
        line("default (centroid, kites 12)", &base);
        line("bisector corners", &SailParams { corner_placement: CornerPlacement::Bisector, ..base.clone() });
        line("uniform tiling d=29 (841)", &SailParams { film_tiling: FilmTiling::Uniform, film_divisions: 29, ..base.clone() });
        line("projection tangent", &SailParams { wrinkle_tangent: WrinkleTangent::Projection, ..base.clone() });
        line("eta 1e-4", &SailParams { residual_stiffness: 1e-4, ..base.clone() });
        line("eta 1e-8", &SailParams { residual_stiffness: 1e-8, ..base.clone() });
        line("linear film (compression)", &SailParams { film_law: FilmLaw::Linear, ..base.clone() });
        line_with("follower pressure", &base, AnalysisOptions { n_modes: 6, follower: true, ..Default::default() });
        line("boom elements 48", &SailParams { boom_elements: 48, ..base.clone() });
    }
    if what == "all" || what == "mesh" {
        for d in [4, 6, 8, 12, 16, 20, 24] {
            line(&format!("kites d={d} ({} per quadrant)", 6 * d * d), &SailParams { film_divisions: d, ..base.clone() });
        }
    }
}
