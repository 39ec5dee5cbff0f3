//! Development probe: run the two static steps of the default sail and print diagnostics.
use sailcore_fe::assembly::Assembly;
use sailcore_fe::statics::{Solver, StaticOptions};
use sailcore_fe::{loads, sail, stress, SailParams};

fn main() {
    let p = SailParams::default();
    let t0 = std::time::Instant::now();
    let model = sail::build(&p).unwrap();
    let asm = Assembly::new(&model);
    println!("nodes {} dofs {} free {} nnz {}", model.n_nodes(), model.n_dof, asm.n_free(), asm.nnz());
    let mut solver = Solver::new(&model, &asm).unwrap();
    let mut u = vec![0.0; model.n_dof];
    let zero = vec![0.0; model.n_dof];
    let say = |s: &str| println!("  {s}");
    let mut opts = StaticOptions::default();
    opts.increments = 1;
    let r1 = solver.solve_step("pretension", &mut u, &zero, &zero, 0.0, &opts, Some(&say)).unwrap();
    println!("{:?} t={:?}", r1, t0.elapsed());
    println!("stress {:?}", stress::film_stress(&model, &u));
    for (i, c) in model.cables.iter().enumerate() {
        let d = sailcore_fe::assembly::cable_dofs(&model, i);
        let out = c.evaluate([u[d[0]], u[d[1]], u[d[2]]], [u[d[3]], u[d[4]], u[d[5]]]);
        print!("{:.3e} ", out.stress);
    }
    println!();
    let fp = loads::pressure(&model, 9.12e-6);
    opts.increments = 10;
    opts.initial_regularization = 1e-5;
    let r2 = solver.solve_step("pressure", &mut u, &zero, &fp, 0.0, &opts, Some(&say)).unwrap();
    println!("{:?} t={:?}", r2, t0.elapsed());
    println!("stress {:?}", stress::film_stress(&model, &u));
    let zmax = (0..model.n_nodes()).map(|n| u[model.dof(n, 2)]).fold(0.0f64, f64::max);
    let tip = model.probe("tip1").unwrap();
    let t1 = std::time::Instant::now();
    let mut modes = sailcore_fe::modes::prestressed_modes(&model, &mut solver, &u, 10, &Default::default()).unwrap();
    let tips: Vec<usize> = (1..=4).map(|i| model.probe(&format!("tip{i}")).unwrap()).collect();
    sailcore_fe::modes::align(&model, &mut modes, &tips, 1e-6);
    println!("modes in {:?}: {:?}", t1.elapsed(), modes.frequencies_hz());
    for k in 0..modes.n_modes() {
        let s = modes.shape(k);
        let tz: Vec<String> = tips.iter().map(|&t| format!("{:+.3}", s[model.dof(t, 2)])).collect();
        let tx: Vec<String> = tips.iter().map(|&t| format!("{:+.3}/{:+.3}", s[model.dof(t, 0)], s[model.dof(t, 1)])).collect();
        println!("  mode {k}: tips z {tz:?} xy {tx:?}");
    }
    println!("max uz {zmax} tip1 uz {} ux {}", u[model.dof(tip, 2)], u[model.dof(tip, 0)]);
}

