//! The whole pipeline: build, pretension, pressure, prestressed modes, export; and the
//! Table 3 procedure (frequencies against the pressure load, with pseudo inertia relief).

use std::sync::Arc;
use std::time::Instant;

use sailcore_core::{Interrupt, InterruptHandle, ModalBody, PAPER_PRESSURE};

use crate::assembly::Assembly;
use crate::error::{invalid, Result};
use crate::export;
use crate::loads;
use crate::model::{Model, NodeKind};
use crate::modes::{align, prestressed_modes, ModeOptions, Modes};
use crate::params::SailParams;
use crate::sail;
use crate::statics::{Progress, Solver, StaticOptions, StaticReport};
use crate::stress::{film_stress, FilmStress};

/// Settings of one analysis.
#[derive(Clone, Debug)]
pub struct AnalysisOptions {
    /// Pressure on the film along +z, Pa.
    pub pressure: f64,
    /// Modes to compute.
    pub n_modes: usize,
    /// Apply the free sail's rigid-body acceleration as a body load (pseudo inertia relief).
    pub inertia_relief: bool,
    /// Pressure along the current film normal (follower) instead of along +z (dead).
    pub follower: bool,
    /// Which equilibrium gives the body's nodal positions r_f (the modes are always those
    /// of the loaded state).
    pub reference: ReferenceState,
    /// Solver of the pretension step.
    pub pretension: StaticOptions,
    /// Solver of the pressure step.
    pub loading: StaticOptions,
    /// Eigensolver.
    pub modes: ModeOptions,
    /// Static-correction shapes added to the modes (`reduction::correction_patterns`:
    /// "pressure", a probe name, "inertia"), as Ritz vectors of the loaded state's tangent.
    pub static_correction: Vec<String>,
}

impl Default for AnalysisOptions {
    fn default() -> Self {
        AnalysisOptions {
            pressure: PAPER_PRESSURE,
            n_modes: 10,
            inertia_relief: false,
            follower: false,
            reference: ReferenceState::Pretensioned,
            pretension: StaticOptions { increments: 1, initial_regularization: 1.0, ..Default::default() },
            loading: StaticOptions { increments: 10, initial_regularization: 1e-5, ..Default::default() },
            modes: ModeOptions::default(),
            static_correction: Vec::new(),
        }
    }
}

/// The equilibrium whose nodal positions become the body's reference configuration r_f.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ReferenceState {
    /// After the cable prestress only (flat): the paper's transient start, Table 2's sail.
    #[default]
    Pretensioned,
    /// After the pressure step (the state the modes are taken about).
    Loaded,
}

/// Wall-clock split of an analysis, s.
#[derive(Clone, Copy, Debug, Default)]
pub struct Timings {
    /// Model and pattern build.
    pub build: f64,
    /// Pretension step.
    pub pretension: f64,
    /// Pressure step.
    pub pressure: f64,
    /// Modal step.
    pub modes: f64,
    /// Export and validation of the modal body.
    pub export: f64,
}

/// Everything one analysis produces.
#[derive(Clone, Debug)]
pub struct Analysis {
    /// The FE model; its `nodes` are the flat, stress-free reference configuration.
    pub model: Model,
    /// Displacements after pretension (n_dof).
    pub u_pretension: Vec<f64>,
    /// Displacements at the final equilibrium (n_dof).
    pub u: Vec<f64>,
    /// Pretension step report.
    pub pretension: StaticReport,
    /// Pressure step report.
    pub loading: StaticReport,
    /// Film stress after pretension.
    pub stress_pretension: FilmStress,
    /// Film stress at the final state.
    pub stress_loaded: FilmStress,
    /// Largest film displacement along z, m.
    pub max_deflection: f64,
    /// Largest boom rotation, rad (the beam kinematics assume ≪ 1).
    pub max_boom_rotation: f64,
    /// Rigid-body acceleration applied as inertia relief (0 without), m/s².
    pub acceleration: f64,
    /// Modes of the loaded state on all FE dofs (aligned, mass-normalised).
    pub modes: Modes,
    /// The modal body, exported and validated once: nodes r_f at the equilibrium chosen by
    /// [`AnalysisOptions::reference`] (relative to the hub), modes, rotations and normals of
    /// the loaded state.  Its [`ModalBody::mass_properties`] are the sail's rigid-body ones.
    pub body: Arc<ModalBody>,
    /// Time split.
    pub timings: Timings,
}

fn tips(model: &Model) -> Vec<usize> {
    (1..=4).filter_map(|i| model.probe(&format!("tip{i}"))).collect()
}

/// Largest film displacement along z, m.
pub fn max_film_deflection(model: &Model, u: &[f64]) -> f64 {
    (0..model.n_nodes())
        .filter(|&n| model.node_kind[n] == NodeKind::Film)
        .map(|n| u[model.dof(n, 2)])
        .fold(0.0f64, |a, v| if v.abs() > a.abs() { v } else { a })
}

/// Total external load at `pressure` (n_dof) and the inertia-relief acceleration.
fn load_at(model: &Model, pressure: f64, inertia_relief: bool) -> (Vec<f64>, f64) {
    let mut f = loads::pressure(model, pressure);
    let mut a = 0.0;
    if inertia_relief {
        a = loads::rigid_acceleration(model, &f);
        for (fi, gi) in f.iter_mut().zip(loads::inertia_relief(model, a)) {
            *fi += gi;
        }
    }
    (f, a)
}

/// The two static steps of Sec. III.A with the default solver options: the cable
/// pretension, then `pressure` (Pa) as a dead load along +z on the film.  Returns the
/// displacements (n_dof) after each step.
pub fn pretension_then_pressure(model: &Model, solver: &mut Solver<'_>, pressure: f64) -> Result<(Vec<f64>, Vec<f64>)> {
    let opts = AnalysisOptions::default();
    let zero = vec![0.0; model.n_dof];
    let mut u = zero.clone();
    solver.solve_step("pretension", &mut u, &zero, &zero, 0.0, &opts.pretension, None)?;
    let u_pretension = u.clone();
    let fp = loads::pressure(model, pressure);
    solver.solve_step("pressure", &mut u, &zero, &fp, 0.0, &opts.loading, None)?;
    Ok((u_pretension, u))
}

/// Run the whole pipeline for `params`.
pub fn analyze(params: &SailParams, opts: &AnalysisOptions, progress: Progress<'_>) -> Result<Analysis> {
    analyze_interruptible(params, opts, progress, None)
}

fn check_n_modes(n_modes: usize) -> Result<()> {
    if n_modes == 0 {
        return Err(invalid("n_modes", "at least 1", 0));
    }
    if n_modes > crate::MAX_MODES {
        return Err(invalid(
            "n_modes",
            format!("at most {} (the eigensolver's dense projected problem grows as (4 n_modes)^3; more would take minutes to hours)", crate::MAX_MODES),
            n_modes,
        ));
    }
    Ok(())
}

/// [`analyze`] with a cancellation hook, polled before every Newton iteration of the
/// static steps and at every Lanczos iteration of the modal step; when it fires the
/// analysis ends with [`FeError::Interrupted`](crate::FeError::Interrupted) naming the step.
pub fn analyze_interruptible(params: &SailParams, opts: &AnalysisOptions, progress: Progress<'_>, interrupt: Option<Arc<dyn Interrupt>>) -> Result<Analysis> {
    if !(opts.pressure.is_finite() && opts.pressure >= 0.0) {
        return Err(invalid("pressure", "a finite pressure >= 0 Pa", opts.pressure));
    }
    check_n_modes(opts.n_modes)?;
    let mut timings = Timings::default();
    let t = Instant::now();
    let model = sail::build(params)?;
    let asm = Assembly::new(&model);
    let mut solver = Solver::new(&model, &asm)?;
    solver.interrupt = interrupt.map(InterruptHandle);
    timings.build = t.elapsed().as_secs_f64();
    if let Some(p) = progress {
        p(&format!("model: {} nodes, {} free dofs, {} film elements", model.n_nodes(), asm.n_free(), model.membranes.len()));
    }

    let t = Instant::now();
    let zero = vec![0.0; model.n_dof];
    let mut u = vec![0.0; model.n_dof];
    let pretension = solver.solve_step("pretension", &mut u, &zero, &zero, 0.0, &opts.pretension, progress)?;
    let u_pretension = u.clone();
    timings.pretension = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let (mut f, acceleration) = load_at(&model, opts.pressure, opts.inertia_relief);
    if opts.follower {
        // the dead pressure part is replaced by the follower pressure (inertia relief kept)
        for (fi, pi) in f.iter_mut().zip(loads::pressure(&model, opts.pressure)) {
            *fi -= pi;
        }
        solver.follower_pressure = opts.pressure;
    }
    let loading = if opts.pressure > 0.0 {
        solver.solve_step("pressure", &mut u, &zero, &f, 0.0, &opts.loading, progress)?
    } else {
        pretension.clone()
    };
    timings.pressure = t.elapsed().as_secs_f64();

    let t = Instant::now();
    let mut modes = prestressed_modes(&model, &mut solver, &u, opts.n_modes, &opts.modes).map_err(|e| e.in_step("modes of the loaded state"))?;
    align(&model, &mut modes, &tips(&model), 1e-6);
    let patterns = crate::reduction::correction_patterns(&model, &u, &opts.static_correction)?;
    let corrections = crate::reduction::add_static_corrections(&model, &mut solver, &u, &mut modes, &patterns).map_err(|e| e.in_step("static corrections"))?;
    timings.modes = t.elapsed().as_secs_f64();
    if let Some(p) = progress {
        p(&format!("modes: {:?} Hz", modes.frequencies_hz()));
        if !corrections.is_empty() {
            p(&format!("static corrections: {corrections:?}"));
        }
    }

    let t = Instant::now();
    let u_reference = match opts.reference {
        ReferenceState::Pretensioned => &u_pretension,
        ReferenceState::Loaded => &u,
    };
    let body = Arc::new(ModalBody::new(export::body_data(&model, u_reference, &u, &modes))?);
    timings.export = t.elapsed().as_secs_f64();
    let stress_pretension = film_stress(&model, &u_pretension);
    let stress_loaded = film_stress(&model, &u);
    let max_deflection = max_film_deflection(&model, &u);
    let max_boom_rotation = (0..model.n_nodes())
        .filter(|&n| model.node_kind[n] == NodeKind::Boom)
        .map(|n| (0..3).map(|i| u[model.dof(n, 3 + i)].powi(2)).sum::<f64>().sqrt())
        .fold(0.0f64, f64::max);
    if max_boom_rotation > 0.1 {
        if let Some(p) = progress {
            p(&format!("warning: boom rotation {max_boom_rotation:.3} rad; the moderate-rotation beam is accurate for rotations << 1 rad"));
        }
    }
    Ok(Analysis {
        model,
        u_pretension,
        u,
        pretension,
        loading,
        stress_pretension,
        stress_loaded,
        max_deflection,
        max_boom_rotation,
        acceleration,
        modes,
        body,
        timings,
    })
}

/// One row of the frequency table.
#[derive(Clone, Debug)]
pub struct TableRow {
    /// Load as a multiple of the base pressure.
    pub load: f64,
    /// Frequencies, Hz (n_modes).
    pub frequencies_hz: Vec<f64>,
    /// Largest film deflection, m.
    pub max_deflection: f64,
    /// Residual of the equilibrium, N.
    pub residual_norm: f64,
}

/// The Table 3 procedure: for each load factor (ascending, ≥ 0), the equilibrium under
/// `load × pressure` (plus, with `inertia_relief`, the body force `−m a` of the free sail's
/// rigid-body acceleration), then the prestressed modes.  Each load continues from the
/// previous equilibrium.
pub fn frequency_table(
    params: &SailParams,
    loads_: &[f64],
    pressure: f64,
    n_modes: usize,
    inertia_relief: bool,
    progress: Progress<'_>,
) -> Result<Vec<TableRow>> {
    frequency_table_interruptible(params, loads_, pressure, n_modes, inertia_relief, progress, None)
}

/// [`frequency_table`] with a cancellation hook (polled as by [`analyze_interruptible`]).
pub fn frequency_table_interruptible(
    params: &SailParams,
    loads_: &[f64],
    pressure: f64,
    n_modes: usize,
    inertia_relief: bool,
    progress: Progress<'_>,
    interrupt: Option<Arc<dyn Interrupt>>,
) -> Result<Vec<TableRow>> {
    check_n_modes(n_modes)?;
    if loads_.iter().any(|l| !(l.is_finite() && *l >= 0.0)) || loads_.windows(2).any(|w| w[1] < w[0]) {
        return Err(invalid("loads", "finite, non-negative, ascending load factors", format!("{loads_:?}")));
    }
    let opts = AnalysisOptions::default();
    let model = sail::build(params)?;
    let asm = Assembly::new(&model);
    let mut solver = Solver::new(&model, &asm)?;
    solver.interrupt = interrupt.map(InterruptHandle);
    let zero = vec![0.0; model.n_dof];
    let mut u = vec![0.0; model.n_dof];
    let pre = solver.solve_step("pretension", &mut u, &zero, &zero, 0.0, &opts.pretension, progress)?;
    let mut f_prev = zero.clone();
    let mut rows = Vec::with_capacity(loads_.len());
    for &load in loads_ {
        let (f, _) = load_at(&model, load * pressure, inertia_relief);
        let residual_norm = if f.iter().zip(&f_prev).any(|(a, b)| a != b) {
            let df: Vec<f64> = f.iter().zip(&f_prev).map(|(a, b)| a - b).collect();
            let r = solver.solve_step(&format!("load {load}"), &mut u, &f_prev, &df, 0.0, &opts.loading, progress)?;
            r.residual_norm
        } else {
            pre.residual_norm
        };
        f_prev = f;
        let mut modes = prestressed_modes(&model, &mut solver, &u, n_modes, &opts.modes).map_err(|e| e.in_step(&format!("modes at load {load}")))?;
        align(&model, &mut modes, &tips(&model), 1e-6);
        if let Some(p) = progress {
            p(&format!("load {load}: {:?} Hz", modes.frequencies_hz()));
        }
        rows.push(TableRow { load, frequencies_hz: modes.frequencies_hz(), max_deflection: max_film_deflection(&model, &u), residual_norm });
    }
    Ok(rows)
}
