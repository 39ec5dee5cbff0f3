//! Run the paper's pipeline and the Table 3 procedure, printing the figures.
use sailcore_fe::{analyze, frequency_table, AnalysisOptions, SailParams, PAPER_PRESSURE};

fn main() {
    let p = SailParams::default();
    let say = |s: &str| eprintln!("  {s}");
    let t = std::time::Instant::now();
    let a = analyze(&p, &AnalysisOptions::default(), Some(&say)).unwrap();
    println!("total {:?} split {:?}", t.elapsed(), a.timings);
    let mass = a.body.mass_properties();
    println!("mass {:.4} kg, centre {:?} m, inertia {:?} kg m²", mass.total_mass, mass.center_of_mass.as_slice(), mass.inertia.as_slice());
    println!("residuals {:.3e} {:.3e} N; states {:?} {:?}", a.pretension.residual_norm, a.loading.residual_norm, a.stress_pretension.states, a.stress_loaded.states);
    println!("min vM {:.1} / {:.1} Pa, max vM {:.0} / {:.0}", a.stress_pretension.min_von_mises, a.stress_loaded.min_von_mises, a.stress_pretension.max_von_mises, a.stress_loaded.max_von_mises);
    println!("max deflection {:.4} m", a.max_deflection);
    println!("f {:?}", a.modes.frequencies_hz());
    if std::env::args().any(|x| x == "--table") {
        let loads = [0.0, 0.2, 0.4, 0.6, 0.8, 1.0];
        for ir in [true, false] {
            let rows = frequency_table(&p, &loads, PAPER_PRESSURE, 3, ir, None).unwrap();
            for r in rows {
                println!("IR {ir} load {:.1}: f {:?} defl {:.4}", r.load, r.frequencies_hz, r.max_deflection);
            }
        }
    }
}
