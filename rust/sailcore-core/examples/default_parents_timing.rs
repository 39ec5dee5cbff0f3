//! Times `body::default_parents` (the default foreshortening path tree) on flat square
//! sails of 1e5 and 1e6 nodes: `cargo run --release -p sailcore-core --example default_parents_timing`.

use nalgebra::Vector3;
use sailcore_core::body::default_parents;

fn main() {
    for n_side in [317usize, 1000] {
        // A square membrane of n_side² nodes, 100 m across, with a little jitter in z.
        let nodes: Vec<Vector3<f64>> = (0..n_side * n_side)
            .map(|k| {
                let (i, j) = (k % n_side, k / n_side);
                let s = 100.0 / (n_side - 1) as f64;
                Vector3::new(i as f64 * s - 50.0, j as f64 * s - 50.0, 1e-3 * ((k * 2_654_435_761) % 1000) as f64 / 1000.0)
            })
            .collect();
        let t0 = std::time::Instant::now();
        let parents = default_parents(&nodes, None);
        let dt = t0.elapsed().as_secs_f64();
        let roots = parents.iter().filter(|p| p.is_none()).count();
        println!("{} nodes: {dt:.3} s ({roots} roots)", nodes.len());
    }
}
