//! The cost of one co-simulation `fmi3DoStep` measured as an importer sees it: the FMU's
//! binary loaded with `dlopen`, instantiated on its own resources, stepped in a loop (no
//! Python anywhere); beside it, in the same process and interleaved round by round, the
//! baseline `Simulator::step_with` of the core on the model of the same resources (what
//! `Simulator.step` runs under Python), so that the ratio holds on a noisy machine.
//! docs/performance.md ("The FMU") records the figures.
//!
//!     python -c "import sailcore, sailcore.fmu; sailcore.fmu.build(sailcore.default_sail(3), 'sail.fmu')"
//!     mkdir sail && cd sail && unzip ../sail.fmu && cd ..
//!     cargo run --release -p sailcore-fmu --example dostep_cost -- sail [STEP_S] [STEPS] [both|fmu|step]
//!
//! `fmu` or `step` runs one loop only (one round), for instruction counts with
//! `valgrind --tool=callgrind`: the difference of two runs with different STEPS, divided by
//! the difference of STEPS, is the cost of one step without the set-up.

#[cfg(unix)]
fn main() {
    use std::ffi::{c_char, c_void, CString};
    use std::time::Instant;

    type Instantiate = unsafe extern "C" fn(*const c_char, *const c_char, *const c_char, bool, bool, bool, bool, *const u32, usize, *mut c_void, *const c_void, *const c_void) -> *mut c_void;
    type Enter = unsafe extern "C" fn(*mut c_void, bool, f64, f64, bool, f64) -> i32;
    type Exit = unsafe extern "C" fn(*mut c_void) -> i32;
    type DoStep = unsafe extern "C" fn(*mut c_void, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> i32;
    type SetF64 = unsafe extern "C" fn(*mut c_void, *const u32, usize, *const f64, usize) -> i32;
    type Free = unsafe extern "C" fn(*mut c_void);

    let args: Vec<String> = std::env::args().collect();
    let dir = std::path::PathBuf::from(args.get(1).expect("usage: dostep_cost UNZIPPED_FMU_DIR [STEP_S] [STEPS]"));
    let h: f64 = args.get(2).map_or(0.1, |s| s.parse().expect("STEP_S: a number"));
    let steps: usize = args.get(3).map_or(200_000, |s| s.parse().expect("STEPS: an integer"));
    let which = args.get(4).map_or("both", |s| s.as_str());
    assert!(matches!(which, "both" | "fmu" | "step"), "the fourth argument: both, fmu or step");
    let rounds = if which == "both" { 5 } else { 1 };
    let md = std::fs::read_to_string(dir.join("modelDescription.xml")).expect("modelDescription.xml");
    let attr = |name: &str| md.split(&format!("{name}=\"")).nth(1).and_then(|s| s.split('"').next()).unwrap_or_else(|| panic!("{name} in modelDescription.xml")).to_string();
    let (ident, token) = (attr("modelIdentifier"), attr("instantiationToken"));
    let platform = std::fs::read_dir(dir.join("binaries")).expect("binaries/").next().expect("a platform").unwrap().path();
    let lib = platform.join(format!("{ident}{}", std::env::consts::DLL_SUFFIX));
    unsafe {
        let path = CString::new(lib.to_str().unwrap()).unwrap();
        let handle = libc::dlopen(path.as_ptr(), libc::RTLD_NOW | libc::RTLD_LOCAL);
        assert!(!handle.is_null(), "dlopen {}", lib.display());
        let sym = |name: &str| {
            let n = CString::new(name).unwrap();
            let p = libc::dlsym(handle, n.as_ptr());
            assert!(!p.is_null(), "{name} not exported");
            p
        };
        let instantiate: Instantiate = std::mem::transmute(sym("fmi3InstantiateCoSimulation"));
        let enter: Enter = std::mem::transmute(sym("fmi3EnterInitializationMode"));
        let exit: Exit = std::mem::transmute(sym("fmi3ExitInitializationMode"));
        let do_step: DoStep = std::mem::transmute(sym("fmi3DoStep"));
        let set_f64: SetF64 = std::mem::transmute(sym("fmi3SetFloat64"));
        let free: Free = std::mem::transmute(sym("fmi3FreeInstance"));
        let (name, token) = (CString::new("bench").unwrap(), CString::new(token).unwrap());
        let resources = CString::new(format!("{}/", dir.join("resources").display())).unwrap();
        let inst = instantiate(name.as_ptr(), token.as_ptr(), resources.as_ptr(), false, false, false, false, std::ptr::null(), 0, std::ptr::null_mut(), std::ptr::null(), std::ptr::null());
        assert!(!inst.is_null(), "instantiation failed");
        assert_eq!(enter(inst, false, 0.0, 0.0, false, 0.0), 0);
        assert_eq!(exit(inst), 0);
        let torque_vr = 21u32;
        let (mut a, mut b, mut c, mut last) = (false, false, false, 0.0);
        let mut t = 0.0;
        // The baseline: the core's Simulator on the model of the FMU's own resources.
        let json = std::fs::read_to_string(dir.join("resources").join("model.json")).expect("resources/model.json");
        let resource = sailcore_fmu::Resource::from_json(&json).expect("the resource");
        let model = std::sync::Arc::new(resource.model(&resource.default_parameters().unwrap()).expect("the model"));
        let mut sim = sailcore_core::Simulator::new(model);
        let (mut best_fmu, mut best_step) = (f64::INFINITY, f64::INFINITY);
        for _round in 0..rounds {
            if which != "step" {
                let start = Instant::now();
                for k in 0..steps {
                    let tau = [0.0, 1e-3 * ((k % 7) as f64 - 3.0), 0.0];
                    set_f64(inst, &torque_vr, 1, tau.as_ptr(), 3);
                    assert_eq!(do_step(inst, t, h, true, &mut a, &mut b, &mut c, &mut last), 0);
                    t += h;
                }
                best_fmu = best_fmu.min(start.elapsed().as_secs_f64() / steps as f64);
            }
            if which != "fmu" {
                let start = Instant::now();
                for k in 0..steps {
                    let tau = [0.0, 1e-3 * ((k % 7) as f64 - 3.0), 0.0];
                    sim.step_with(h, 1, None, Some(&tau), None).expect("a step");
                }
                best_step = best_step.min(start.elapsed().as_secs_f64() / steps as f64);
            }
        }
        if which != "step" {
            println!("{ident}: fmi3SetFloat64(torque) + fmi3DoStep({h} s), best of {rounds} x {steps}: {:.3} us per step", best_fmu * 1e6);
        }
        if which != "fmu" {
            println!("{ident}: Simulator::step_with({h} s, torque) in Rust, best of {rounds} x {steps}: {:.3} us per step", best_step * 1e6);
        }
        if which == "both" {
            println!("ratio FMU doStep / Simulator::step_with: {:.3}", best_fmu / best_step);
        }
        free(inst);
    }
}

#[cfg(not(unix))]
fn main() {
    eprintln!("dostep_cost loads the FMU with dlopen (Unix only)");
}
