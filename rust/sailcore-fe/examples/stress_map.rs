//! Where the film's extreme stresses sit (docs/structure.md): prints the centroid of the
//! minimum and maximum von Mises elements of quadrant 0 after each static step, and the
//! film state counts by distance from the free edges.
use sailcore_fe::elements::membrane::von_mises;
use sailcore_fe::{analyze, stress, AnalysisOptions, SailParams};

fn main() {
    let p = SailParams::default();
    let a = analyze(&p, &AnalysisOptions { n_modes: 3, ..Default::default() }, None).unwrap();
    for (name, u) in [("pretension", &a.u_pretension), ("pressure", &a.u)] {
        let s = stress::element_stresses(&a.model, u);
        let (mut lo, mut hi) = ((f64::INFINITY, 0), (0.0, 0));
        for (e, (s1, s2, _)) in s.iter().enumerate() {
            if a.model.membrane_quadrant[e] != 0 {
                continue;
            }
            let vm = von_mises(*s1, *s2);
            if vm < lo.0 {
                lo = (vm, e);
            }
            if vm > hi.0 {
                hi = (vm, e);
            }
        }
        let centroid = |e: usize| {
            let n = a.model.membranes[e].nodes;
            let c: Vec<f64> = (0..3).map(|i| n.iter().map(|&k| a.model.nodes[k][i]).sum::<f64>() / 3.0).collect();
            c
        };
        println!("{name}: min vM {:.0} Pa at {:?} ({:?}); max vM {:.0} Pa at {:?}", lo.0, centroid(lo.1), s[lo.1].2, hi.0, centroid(hi.1));
        let mut sorted: Vec<f64> = s.iter().map(|(a, b, _)| von_mises(*a, *b)).collect();
        sorted.sort_by(|a, b| a.partial_cmp(b).unwrap());
        let q = |f: f64| sorted[((sorted.len() - 1) as f64 * f) as usize];
        println!("  vM quantiles: 1% {:.0}, 10% {:.0}, median {:.0}, 90% {:.0}", q(0.01), q(0.1), q(0.5), q(0.9));
    }
    for (i, c) in a.model.cables.iter().enumerate().take(3) {
        let d = sailcore_fe::assembly::cable_dofs(&a.model, i);
        for (name, u) in [("pretension", &a.u_pretension), ("pressure", &a.u)] {
            let out = c.evaluate([u[d[0]], u[d[1]], u[d[2]]], [u[d[3]], u[d[4]], u[d[5]]]);
            println!("cable {i} ({:?}) {name}: {:.3} MPa, {:.3} N", a.model.cable_kind[i], out.stress / 1e6, out.stress * c.area);
        }
    }
    let tip = a.model.probe("tip1").unwrap();
    let n_axial: Vec<f64> = a.model.beams.iter().take(1).map(|b| {
        let d = sailcore_fe::assembly::beam_dofs(&a.model, 0);
        let de: [f64; 12] = std::array::from_fn(|k| a.u[d[k]]);
        b.evaluate(&de).axial
    }).collect();
    println!("tip1 rise {:.4} m, in-plane {:.4} m; boom root axial force {:.3} N", a.u[a.model.dof(tip, 2)], a.u[a.model.dof(tip, 0)], n_axial[0]);
}
