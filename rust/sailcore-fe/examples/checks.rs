//! Figures quoted in docs/structure.md: largest boom rotation, compression carried by a
//! linear film, and the character of the first modes (energy shares, tip motion).
use sailcore_fe::model::NodeKind;
use sailcore_fe::{analyze, AnalysisOptions, FilmLaw, SailParams};

fn main() {
    let a = analyze(&SailParams::default(), &AnalysisOptions { n_modes: 6, ..Default::default() }, None).unwrap();
    let m = &a.model;
    println!("max boom rotation {:.3e} rad", a.max_boom_rotation);
    let lin = analyze(&SailParams { film_law: FilmLaw::Linear, ..Default::default() }, &AnalysisOptions { n_modes: 3, ..Default::default() }, None).unwrap();
    println!("linear film: min principal {:.2} / {:.2} Pa", lin.stress_pretension.min_principal, lin.stress_loaded.min_principal);
    let dm = m.dof_mass();
    for k in 0..a.modes.n_modes() {
        let s = a.modes.shape(k);
        let mut e = [0.0; 4]; // film, boom, mast+hub, in-plane share
        let mut inplane = 0.0;
        let mut total = 0.0;
        for n in 0..m.n_nodes() {
            for i in 0..3 {
                let v = dm[m.dof(n, i)] * s[m.dof(n, i)].powi(2);
                total += v;
                if i < 2 { inplane += v; }
                match m.node_kind[n] { NodeKind::Film => e[0] += v, NodeKind::Boom => e[1] += v, _ => e[2] += v }
            }
        }
        let t1 = m.probe("tip1").unwrap();
        println!("mode {k} f {:.6}: kinetic share film {:.2} boom {:.2} other {:.3}; in-plane {:.2}; tip1 ({:+.3},{:+.3},{:+.3})",
            a.modes.frequencies_hz()[k], e[0] / total, e[1] / total, e[2] / total, inplane / total, s[m.dof(t1, 0)], s[m.dof(t1, 1)], s[m.dof(t1, 2)]);
    }
}
