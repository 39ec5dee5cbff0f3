//! Limits and interruption of the FE pipeline: too many modes are refused with a message
//! (never a panic inside faer), and the cancellation hook stops Newton and Lanczos.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;

use sailcore_core::Interrupt;
use sailcore_fe::assembly::Assembly;
use sailcore_fe::modes::{prestressed_modes, ModeOptions};
use sailcore_fe::statics::Solver;
use sailcore_fe::{analyze, analyze_interruptible, frequency_table, frequency_table_interruptible, sail, AnalysisOptions, FeError, SailParams, MAX_MODES};

/// Fires once it has been polled more than `k` times.
struct AfterPolls {
    k: usize,
    polls: AtomicUsize,
}

impl Interrupt for AfterPolls {
    fn interrupted(&self) -> bool {
        self.polls.fetch_add(1, Ordering::Relaxed) >= self.k
    }
}

fn small() -> SailParams {
    SailParams { film_divisions: 2, boom_elements: 4, ..Default::default() }
}

#[test]
fn too_many_modes_are_refused_before_and_inside_the_eigensolver() {
    // Beyond the practical cap: refused before anything is built.
    let t = std::time::Instant::now();
    let err = analyze(&SailParams::default(), &AnalysisOptions { n_modes: 2000, ..Default::default() }, None).unwrap_err();
    assert!(t.elapsed().as_secs_f64() < 1.0);
    assert!(matches!(&err, FeError::InvalidParameter { field, .. } if field == "n_modes"), "{err}");
    assert!(err.to_string().contains(&MAX_MODES.to_string()), "{err}");
    let err = frequency_table(&SailParams::default(), &[0.0], 1e-5, 2000, false, None).unwrap_err();
    assert!(matches!(&err, FeError::InvalidParameter { field, .. } if field == "n_modes"), "{err}");
    // Within the cap but beyond what a tiny model's Krylov space allows (faer would panic).
    let p = SailParams { film_divisions: 1, boom_elements: 1, ..Default::default() };
    let model = sail::build(&p).unwrap();
    let asm = Assembly::new(&model);
    let mut solver = Solver::new(&model, &asm).unwrap();
    let u = vec![0.0; model.n_dof];
    let n_free = asm.n_free();
    assert!(n_free < MAX_MODES, "{n_free} free dofs");
    for n_modes in [n_free - 8, n_free - 1, n_free + 10] {
        let err = prestressed_modes(&model, &mut solver, &u, n_modes, &ModeOptions::default()).unwrap_err();
        assert!(matches!(&err, FeError::InvalidParameter { field, .. } if field == "n_modes"), "{n_modes}: {err}");
        if n_modes <= MAX_MODES {
            assert!(err.to_string().contains("free dofs") || err.to_string().contains("with mass"), "{err}");
        }
    }
}

#[test]
fn an_interrupt_stops_the_static_steps() {
    let hook = Arc::new(AfterPolls { k: 2, polls: AtomicUsize::new(0) });
    let err = analyze_interruptible(&small(), &AnalysisOptions::default(), None, Some(hook.clone())).unwrap_err();
    assert!(matches!(&err, FeError::Interrupted { step } if step.starts_with("pretension") || step.starts_with("pressure")), "{err}");
    assert_eq!(hook.polls.load(Ordering::Relaxed), 3);
    let hook = Arc::new(AfterPolls { k: 0, polls: AtomicUsize::new(0) });
    let err = frequency_table_interruptible(&small(), &[0.0, 1.0], 1e-5, 3, false, None, Some(hook)).unwrap_err();
    assert!(matches!(&err, FeError::Interrupted { .. }), "{err}");
}

#[test]
fn an_interrupt_stops_the_eigensolver() {
    let p = small();
    let model = sail::build(&p).unwrap();
    let asm = Assembly::new(&model);
    let mut solver = Solver::new(&model, &asm).unwrap();
    let u = vec![0.0; model.n_dof];
    // Unhooked: works.
    let modes = prestressed_modes(&model, &mut solver, &u, 3, &ModeOptions::default()).unwrap();
    assert_eq!(modes.n_modes(), 3);
    // Fires at the 10th Lanczos iteration.
    let hook = Arc::new(AfterPolls { k: 10, polls: AtomicUsize::new(0) });
    solver.interrupt = Some(sailcore_core::InterruptHandle(hook.clone()));
    let err = prestressed_modes(&model, &mut solver, &u, 3, &ModeOptions::default()).unwrap_err();
    assert!(matches!(&err, FeError::Interrupted { step } if step == "the eigensolver"), "{err}");
    assert!(hook.polls.load(Ordering::Relaxed) >= 11);
    // A whole analysis whose hook fires late enough for the statics reports the modal step.
    let total = {
        let count = Arc::new(AfterPolls { k: usize::MAX, polls: AtomicUsize::new(0) });
        analyze_interruptible(&p, &AnalysisOptions::default(), None, Some(count.clone())).unwrap();
        count.polls.load(Ordering::Relaxed)
    };
    let hook = Arc::new(AfterPolls { k: total - 5, polls: AtomicUsize::new(0) });
    let err = analyze_interruptible(&p, &AnalysisOptions::default(), None, Some(hook)).unwrap_err();
    assert!(matches!(&err, FeError::Interrupted { step } if step.starts_with("modes of the loaded state")), "{err}");
}
