//! The sail as a CalculiX input deck (`.inp`), for the same analysis as [`crate::analyze`]:
//! the cable pretension, the pressure step, both geometrically nonlinear, then the modes of
//! the loaded, prestressed state (a perturbation frequency step).
//!
//! One representation: the deck is written from the very [`Model`] the sailcore analysis
//! builds (`sail::build`), so the nodes, elements, sections, materials and lumped-mass parts
//! are the same numbers.  How each part maps onto CalculiX (documented in
//! `docs/formats.md`):
//! - node `i` of the model is CalculiX node `i + 1`; element numbers run booms, mast, hub
//!   cables, tip cables, film, point masses;
//! - booms and mast: `B32R` beams (CalculiX takes a PIPE section on B32R only), their
//!   midside nodes numbered after the model's nodes; `*BEAM SECTION, SECTION=PIPE` (outer
//!   radius, wall);
//! - cables: `B31` beams of a square section of the cable's area πr² (CalculiX expands
//!   `T3D2` trusses to solids whose rotation about their own axis is free: the static
//!   stiffness matrix is singular); their bending stiffness E a⁴/12 is negligible (its
//!   12 EI/L³ is below 0.2 % of the geometric stiffness N/L of the pretensioned cables);
//! - film: `S6` shells of the film thickness on the same triangles, with a midside node per
//!   edge (numbered after the beams' midside nodes).  CalculiX expands shells to solids: the
//!   linear `S3` becomes one wedge through the thickness that locks in bending (a simply
//!   supported 1 m plate of 1 mm rings at 48 Hz instead of 1.2 Hz, at any thickness), `S6`
//!   does not (1.4 Hz on 5 × 5 elements).  CalculiX has no tension-field membrane: compare
//!   with sailcore's `film_law="linear"`; the real 2.5 µm film is refused by the expansion,
//!   a film of the same E·t and ρ·t 400 times thicker runs (its bending stiffness
//!   E t³/12 stays far below the prestress's geometric stiffness at the film's wavelengths);
//! - point masses: `MASS` elements;
//! - the hub: `*BOUNDARY` on all six dofs; the probes: `NSET=PROBES`, whose displacements
//!   the static steps print to the `.dat` file;
//! - the cable initial stress S0 (sailcore's `S = S0 + E E_GL`, `elements/truss.rs`): an
//!   equivalent thermal strain, `α ΔT = −S0/E` with ΔT = −1 on every node and
//!   `*EXPANSION` α = S0/E only on the cable materials (one material per cable stress);
//! - the pressure: sailcore's dead load `p A0/3` along +z per film node (`loads::pressure`) as
//!   `*CLOAD` nodal forces, not a (follower) `*DLOAD`.

use std::fmt::Write;

use crate::error::{invalid, Result};
use crate::loads;
use crate::model::{BeamKind, CableKind, Model};
use crate::params::SailParams;
use crate::sail;

/// What the deck asks CalculiX for.
#[derive(Clone, Copy, Debug)]
pub struct DeckOptions {
    /// Pressure of the second static step, Pa, along +z (dead).
    pub pressure: f64,
    /// Number of eigenmodes of the frequency step.
    pub n_modes: usize,
}

/// A number as CalculiX reads it: a field of at most 20 characters (13 significant digits,
/// relative rounding 5e-14), a point always, no negative zero.
fn num(v: f64) -> String {
    format!("{:.12e}", v + 0.0)
}

/// Write the CalculiX deck of the sail `params` (see the module documentation).
pub fn calculix_deck(params: &SailParams, opts: &DeckOptions) -> Result<String> {
    if !(opts.pressure.is_finite() && opts.pressure >= 0.0) {
        return Err(invalid("pressure", "a finite pressure >= 0 Pa", opts.pressure));
    }
    if opts.n_modes == 0 || opts.n_modes > crate::MAX_MODES {
        return Err(invalid("n_modes", format!("1 to {}", crate::MAX_MODES), opts.n_modes));
    }
    let model = sail::build(params)?;
    Ok(write_deck(&model, params, opts))
}

fn write_deck(model: &Model, p: &SailParams, opts: &DeckOptions) -> String {
    let mut s = String::new();
    write_heading(&mut s, model, opts);
    let (beam_nodes, film_nodes) = write_nodes(&mut s, model);
    let mass_sets = write_elements(&mut s, model, p, &beam_nodes, film_nodes);
    write_materials_and_sections(&mut s, p, &mass_sets);
    write_sets_and_boundary(&mut s, model);
    write_steps(&mut s, model, opts);
    s
}

/// The comment lines (the node numbering, the probes) and `*HEADING`.
fn write_heading(w: &mut String, model: &Model, opts: &DeckOptions) {
    let _ = writeln!(w, "** sailcore: the five-point connected square sail (Li, Ma & Wang 2011, Sec. III), SI units");
    let _ = writeln!(w, "** written by sailcore_fe::calculix; node i + 1 is sailcore node i; probes:");
    for (name, n) in &model.probes {
        let _ = writeln!(w, "**   probe {name} = node {}", n + 1);
    }
    let _ = writeln!(w, "*HEADING\nsailcore square sail: pretension, pressure {} Pa, {} prestressed modes", num(opts.pressure), opts.n_modes);
}

/// `*NODE`: the model's nodes, then a midside node per beam and one per film edge; returns
/// the (0-based) nodes of each quadratic beam (end, middle, end) and of each quadratic film
/// triangle (corners, then the midside nodes of edges ab, bc, ca).
fn write_nodes(w: &mut String, model: &Model) -> (Vec<Vec<usize>>, Vec<Vec<usize>>) {
    let _ = writeln!(w, "*NODE, NSET=NALL");
    for (i, x) in model.nodes.iter().enumerate() {
        let _ = writeln!(w, "{}, {}, {}, {}", i + 1, num(x[0]), num(x[1]), num(x[2]));
    }
    // midside nodes of the quadratic beams, numbered after the model's nodes
    let mut beam_nodes = Vec::with_capacity(model.beams.len());
    for (k, b) in model.beams.iter().enumerate() {
        let [a, c] = b.nodes;
        let mid = model.n_nodes() + k;
        let x: Vec<f64> = (0..3).map(|i| 0.5 * (model.nodes[a][i] + model.nodes[c][i])).collect();
        let _ = writeln!(w, "{}, {}, {}, {}", mid + 1, num(x[0]), num(x[1]), num(x[2]));
        beam_nodes.push(vec![a, mid, c]);
    }
    // midside nodes of the quadratic film triangles, one per edge
    let mut edge_node: std::collections::HashMap<[usize; 2], usize> = std::collections::HashMap::new();
    let mut film_nodes = Vec::with_capacity(model.membranes.len());
    let mut next_node = model.n_nodes() + model.beams.len();
    for m in &model.membranes {
        let [a, b, c] = m.nodes;
        let mut conn = vec![a, b, c];
        for (i, j) in [(a, b), (b, c), (c, a)] {
            let key = [i.min(j), i.max(j)];
            let id = *edge_node.entry(key).or_insert_with(|| {
                let x: Vec<f64> = (0..3).map(|k| 0.5 * (model.nodes[i][k] + model.nodes[j][k])).collect();
                let _ = writeln!(w, "{}, {}, {}, {}", next_node + 1, num(x[0]), num(x[1]), num(x[2]));
                next_node += 1;
                next_node - 1
            });
            conn.push(id);
        }
        film_nodes.push(conn);
    }
    (beam_nodes, film_nodes)
}

/// `*ELEMENT` blocks, numbered from 1 in this order: booms, mast, hub cables, tip cables,
/// film, point masses; returns the point masses' element sets with their mass, kg.
fn write_elements(w: &mut String, model: &Model, p: &SailParams, beam_nodes: &[Vec<usize>], film_nodes: Vec<Vec<usize>>) -> Vec<(String, f64)> {
    let mut next = 1usize;
    let mut element_block = |w: &mut String, kind: &str, set: &str, conn: &mut dyn Iterator<Item = Vec<usize>>| {
        let mut first = true;
        for nodes in conn {
            if first {
                let _ = writeln!(w, "*ELEMENT, TYPE={kind}, ELSET={set}");
                first = false;
            }
            let list: Vec<String> = nodes.iter().map(|n| (n + 1).to_string()).collect();
            let _ = writeln!(w, "{next}, {}", list.join(", "));
            next += 1;
        }
        !first
    };
    let beams_of = |kind: fn(&BeamKind) -> bool| -> Vec<Vec<usize>> {
        beam_nodes.iter().zip(&model.beam_kind).filter(|(_, k)| kind(k)).map(|(b, _)| b.clone()).collect()
    };
    let cables_of = |kind: CableKind| -> Vec<Vec<usize>> {
        model.cables.iter().zip(&model.cable_kind).filter(|(_, k)| **k == kind).map(|(c, _)| c.nodes.to_vec()).collect()
    };
    element_block(w, "B32R", "BOOMS", &mut beams_of(|k| matches!(k, BeamKind::Boom(_))).into_iter());
    element_block(w, "B32R", "MAST", &mut beams_of(|k| matches!(k, BeamKind::Mast)).into_iter());
    element_block(w, "B31", "HUBCABLES", &mut cables_of(CableKind::Hub).into_iter());
    element_block(w, "B31", "TIPCABLES", &mut cables_of(CableKind::Tip).into_iter());
    element_block(w, "S6", "FILM", &mut film_nodes.into_iter());
    let masses = [("hub", p.hub_mass), ("mast", p.payload_mass), ("tip1", p.tip_mass), ("tip2", p.tip_mass), ("tip3", p.tip_mass), ("tip4", p.tip_mass)];
    let mut mass_sets = Vec::new();
    for (name, m) in masses {
        if m > 0.0 {
            if let Some(n) = model.probe(name) {
                let set = format!("PM_{}", name.to_uppercase());
                element_block(w, "MASS", &set, &mut std::iter::once(vec![n]));
                mass_sets.push((set, m));
            }
        }
    }
    mass_sets
}

/// `*MATERIAL` (the cables' prestress as a thermal expansion), `*BEAM SECTION`,
/// `*SHELL SECTION` and `*MASS`.
fn write_materials_and_sections(w: &mut String, p: &SailParams, mass_sets: &[(String, f64)]) {
    let material = |w: &mut String, name: &str, m: &crate::params::Material, expansion: Option<f64>| {
        let _ = writeln!(w, "*MATERIAL, NAME={name}\n*ELASTIC\n{}, {}\n*DENSITY\n{}", num(m.young), num(m.poisson), num(m.density));
        if let Some(a) = expansion {
            let _ = writeln!(w, "*EXPANSION\n{}", num(a));
        }
    };
    material(w, "BOOM", &p.boom_material, None);
    material(w, "MAST", &p.mast_material, None);
    // S = S0 + E E_GL = E (E_GL − α ΔT) with α = S0/E, ΔT = −1.
    material(w, "HUBCABLE", &p.cable_material, Some(p.hub_cable_stress / p.cable_material.young));
    material(w, "TIPCABLE", &p.cable_material, Some(p.tip_cable_stress / p.cable_material.young));
    material(w, "FILM", &p.film_material, None);
    let _ = writeln!(w, "*BEAM SECTION, ELSET=BOOMS, MATERIAL=BOOM, SECTION=PIPE\n{}, {}\n0., 0., 1.", num(p.boom_radius), num(p.boom_thickness));
    let _ = writeln!(w, "*BEAM SECTION, ELSET=MAST, MATERIAL=MAST, SECTION=PIPE\n{}, {}\n1., 0., 0.", num(p.mast_radius), num(p.mast_thickness));
    // a square of the cable's area; axis 1 normal to the (in-plane) cables
    let side = std::f64::consts::PI.sqrt() * p.cable_radius;
    for set in ["HUBCABLES", "TIPCABLES"] {
        let mat = &set[..set.len() - 1];
        let _ = writeln!(w, "*BEAM SECTION, ELSET={set}, MATERIAL={mat}, SECTION=RECT\n{}, {}\n0., 0., 1.", num(side), num(side));
    }
    let _ = writeln!(w, "*SHELL SECTION, ELSET=FILM, MATERIAL=FILM\n{}", num(p.film_thickness));
    for (set, m) in mass_sets {
        let _ = writeln!(w, "*MASS, ELSET={set}\n{}", num(*m));
    }
}

/// The probes' node set, the hub held on all six dofs, the initial temperature.
fn write_sets_and_boundary(w: &mut String, model: &Model) {
    let probes: Vec<String> = model.probes.iter().map(|(_, n)| (n + 1).to_string()).collect();
    let _ = writeln!(w, "*NSET, NSET=PROBES\n{}", probes.join(", "));
    let _ = writeln!(w, "*BOUNDARY\n{}, 1, 6", model.hub + 1);
    let _ = writeln!(w, "*INITIAL CONDITIONS, TYPE=TEMPERATURE\nNALL, 0.");
}

/// The three steps: the cable pretension, the pressure as dead nodal loads, the modes.
fn write_steps(w: &mut String, model: &Model, opts: &DeckOptions) {
    let _ = writeln!(w, "** step 1: the cable pretension (sailcore's \"pretension\" step)");
    let _ = writeln!(w, "*STEP, NLGEOM, INC=1000\n*STATIC\n0.1, 1.\n*TEMPERATURE\nNALL, -1.\n*NODE FILE, FREQUENCY=0\nU\n*NODE PRINT, NSET=PROBES\nU\n*END STEP");
    let _ = writeln!(w, "** step 2: the pressure as sailcore's dead nodal loads p A0/3 along +z (\"pressure\" step)");
    // increments of at most 5 % (the loaded film is strongly nonlinear; CalculiX's default
    // first increment of the whole step fails on the light-film variant)
    let _ = writeln!(w, "*STEP, NLGEOM, INC=1000\n*STATIC\n0.01, 1., 1e-9, 0.05");
    let f = loads::pressure(model, opts.pressure);
    let mut any = false;
    for n in 0..model.n_nodes() {
        let fz = f[model.dof(n, 2)];
        if fz != 0.0 && n != model.hub {
            if !any {
                let _ = writeln!(w, "*CLOAD");
                any = true;
            }
            let _ = writeln!(w, "{}, 3, {}", n + 1, num(fz));
        }
    }
    let _ = writeln!(w, "*NODE FILE, FREQUENCY=0\nU\n*NODE PRINT, NSET=PROBES\nU\n*END STEP");
    let _ = writeln!(w, "** step 3: the modes of the loaded, prestressed state");
    let _ = writeln!(w, "*STEP, PERTURBATION\n*FREQUENCY\n{}\n*NODE FILE\nU\n*END STEP", opts.n_modes);
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coarse() -> SailParams {
        SailParams { film_divisions: 1, boom_elements: 2, ..Default::default() }
    }

    #[test]
    fn the_deck_holds_every_node_element_and_step() {
        let p = coarse();
        let model = sail::build(&p).unwrap();
        let deck = calculix_deck(&p, &DeckOptions { pressure: 9.12e-6, n_modes: 4 }).unwrap();
        let count = |kw: &str| deck.lines().filter(|l| l.starts_with(kw)).count();
        assert_eq!(count("*STEP"), 3);
        assert_eq!(count("*END STEP"), 3);
        assert!(deck.contains("*FREQUENCY\n4\n"));
        assert!(deck.contains(&format!("*BOUNDARY\n{}, 1, 6", model.hub + 1)));
        // every node once, numbered from 1
        let nodes = deck.split("*NODE, NSET=NALL\n").nth(1).unwrap().lines().take_while(|l| !l.starts_with('*')).count();
        let film_edges = model.edges().len() - model.beams.len() - model.cables.len();
        assert_eq!(nodes, model.n_nodes() + model.beams.len() + film_edges, "the nodes and the midside nodes of beams and film");
        // elements: beams + cables + film + six point masses
        let elements = deck.split("*ELEMENT").skip(1).map(|b| b.lines().skip(1).take_while(|l| !l.starts_with('*')).count()).sum::<usize>();
        assert_eq!(elements, model.beams.len() + model.cables.len() + model.membranes.len() + 6);
        // the nodal pressure loads add up to p times the film area
        let fz: f64 = deck.split("*CLOAD\n").nth(1).unwrap().lines().take_while(|l| !l.starts_with('*')).map(|l| l.split(", ").nth(2).unwrap().parse::<f64>().unwrap()).sum();
        let area: f64 = model.membranes.iter().map(|m| m.area).sum();
        assert!((fz - 9.12e-6 * area).abs() < 1e-12 * fz, "{fz}");
        // the thermal strain gives the cable prestress: α E = S0 (with ΔT = −1)
        let alpha: f64 = deck.split("*MATERIAL, NAME=HUBCABLE\n").nth(1).unwrap().split("*EXPANSION\n").nth(1).unwrap().lines().next().unwrap().parse().unwrap();
        assert!((alpha * p.cable_material.young - p.hub_cable_stress).abs() < 1e-6 * p.hub_cable_stress);
    }

    #[test]
    fn bad_options_are_refused_by_name() {
        let e = calculix_deck(&coarse(), &DeckOptions { pressure: -1.0, n_modes: 4 }).unwrap_err().to_string();
        assert!(e.contains("pressure"), "{e}");
        let e = calculix_deck(&coarse(), &DeckOptions { pressure: 0.0, n_modes: 0 }).unwrap_err().to_string();
        assert!(e.contains("n_modes"), "{e}");
    }
}
