//! The FMI 3.0 C API (`fmi3Functions.h`), written directly over [`Instance`]: every
//! function of the standard is exported; those of features this FMU does not offer
//! (FMU state, clocks, scheduled execution, other variable types) return `fmi3Error` with a
//! log message.  Every call is guarded: a Rust panic becomes `fmi3Fatal`, never an unwind
//! into the importer.

#![allow(non_snake_case, non_camel_case_types, clippy::missing_safety_doc, clippy::too_many_arguments)]

use std::ffi::{c_char, c_void, CStr, CString};
use sailcore_core::catch_panic;
use std::path::PathBuf;

use crate::instance::{Instance, Interface, Mode};

pub type fmi3Status = i32;
pub const FMI3_OK: fmi3Status = 0;
pub const FMI3_WARNING: fmi3Status = 1;
pub const FMI3_DISCARD: fmi3Status = 2;
pub const FMI3_ERROR: fmi3Status = 3;
pub const FMI3_FATAL: fmi3Status = 4;

type Vr = u32;
type Str = *const c_char;
type LogMessage = Option<unsafe extern "C" fn(env: *mut c_void, status: fmi3Status, category: Str, message: Str)>;

/// What the importer handed over at instantiation, and the instance.
pub struct Handle {
    inst: Instance,
    env: *mut c_void,
    log: LogMessage,
    logging: bool,
    /// Strings returned by fmi3GetString stay valid until the next call.
    strings: Vec<CString>,
}

impl Handle {
    fn log(&self, status: fmi3Status, category: &str, message: &str) {
        if let Some(log) = self.log {
            let (c, m) = (CString::new(category).unwrap_or_default(), CString::new(message.replace('\0', " ")).unwrap_or_default());
            unsafe { log(self.env, status, c.as_ptr(), m.as_ptr()) };
        }
    }
}

/// Run `f` on the instance: `Err` → fmi3Error (logged), panic → fmi3Fatal.
unsafe fn call(instance: *mut c_void, what: &str, f: impl FnOnce(&mut Handle) -> Result<fmi3Status, String>) -> fmi3Status {
    if instance.is_null() {
        return FMI3_ERROR;
    }
    let h = &mut *(instance as *mut Handle);
    match catch_panic(|| f(h)) {
        Ok(Ok(status)) => status,
        Ok(Err(message)) => {
            h.log(FMI3_ERROR, "logStatusError", &format!("{what}: {message}"));
            FMI3_ERROR
        }
        Err(detail) => {
            h.log(FMI3_FATAL, "logStatusFatal", &format!("{what}: internal error (the Rust core panicked: {detail}); please report"));
            FMI3_FATAL
        }
    }
}

unsafe fn slice<'a, T>(p: *const T, n: usize) -> &'a [T] {
    if n == 0 || p.is_null() {
        &[]
    } else {
        std::slice::from_raw_parts(p, n)
    }
}

unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> &'a mut [T] {
    if n == 0 || p.is_null() {
        &mut []
    } else {
        std::slice::from_raw_parts_mut(p, n)
    }
}

unsafe fn text(p: Str) -> Option<String> {
    (!p.is_null()).then(|| CStr::from_ptr(p).to_string_lossy().into_owned())
}

/// The resource directory as FMI 3.0 gives it (a native path, with or without a trailing
/// separator; a `file:` URI is accepted too).
fn resource_dir(path: &str) -> PathBuf {
    let p = path.strip_prefix("file://").or_else(|| path.strip_prefix("file:")).unwrap_or(path);
    PathBuf::from(p)
}

unsafe fn instantiate(interface: Interface, name: Str, token: Str, resources: Str, logging: bool, env: *mut c_void, log: LogMessage) -> *mut c_void {
    let report = |message: &str| {
        if let Some(log) = log {
            let (c, m) = (CString::new("logStatusError").unwrap(), CString::new(message.replace('\0', " ")).unwrap_or_default());
            log(env, FMI3_ERROR, c.as_ptr(), m.as_ptr());
        }
    };
    let result = catch_panic(|| -> Result<Instance, String> {
        let _name = text(name);
        let dir = text(resources).ok_or("no resourcePath given: the FMU needs resources/model.json")?;
        let file = resource_dir(&dir).join("model.json");
        let json = std::fs::read_to_string(&file).map_err(|e| format!("cannot read {}: {e}", file.display()))?;
        Instance::new(interface, &json, text(token).as_deref())
    });
    match result {
        Ok(Ok(inst)) => Box::into_raw(Box::new(Handle { inst, env, log, logging, strings: Vec::new() })) as *mut c_void,
        Ok(Err(message)) => {
            report(&format!("fmi3Instantiate: {message}"));
            std::ptr::null_mut()
        }
        Err(detail) => {
            report(&format!("fmi3Instantiate: internal error (the Rust core panicked: {detail}); please report"));
            std::ptr::null_mut()
        }
    }
}

#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> Str {
    c"3.0".as_ptr()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(instance: *mut c_void, logging_on: bool, _n: usize, _categories: *const Str) -> fmi3Status {
    call(instance, "fmi3SetDebugLogging", |h| {
        h.logging = logging_on;
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(name: Str, token: Str, resources: Str, _visible: bool, logging: bool, env: *mut c_void, log: LogMessage) -> *mut c_void {
    instantiate(Interface::ModelExchange, name, token, resources, logging, env, log)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    name: Str,
    token: Str,
    resources: Str,
    _visible: bool,
    logging: bool,
    _event_mode_used: bool,
    _early_return_allowed: bool,
    _required: *const Vr,
    _n_required: usize,
    env: *mut c_void,
    log: LogMessage,
    _intermediate_update: *const c_void,
) -> *mut c_void {
    instantiate(Interface::CoSimulation, name, token, resources, logging, env, log)
}

#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _name: Str,
    _token: Str,
    _resources: Str,
    _visible: bool,
    _logging: bool,
    env: *mut c_void,
    log: LogMessage,
    _clock_update: *const c_void,
    _lock: *const c_void,
    _unlock: *const c_void,
) -> *mut c_void {
    if let Some(log) = log {
        log(env, FMI3_ERROR, c"logStatusError".as_ptr(), c"this FMU offers model exchange and co-simulation, not scheduled execution".as_ptr());
    }
    std::ptr::null_mut()
}

#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: *mut c_void) {
    if !instance.is_null() {
        drop(Box::from_raw(instance as *mut Handle));
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(instance: *mut c_void, _tolerance_defined: bool, _tolerance: f64, start_time: f64, _stop_defined: bool, _stop_time: f64) -> fmi3Status {
    call(instance, "fmi3EnterInitializationMode", |h| h.inst.enter_initialization(start_time).map(|_| FMI3_OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: *mut c_void) -> fmi3Status {
    call(instance, "fmi3ExitInitializationMode", |h| h.inst.exit_initialization().map(|_| FMI3_OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(instance: *mut c_void) -> fmi3Status {
    call(instance, "fmi3EnterEventMode", |h| h.inst.set_mode(Mode::Event).map(|_| FMI3_OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: *mut c_void) -> fmi3Status {
    call(instance, "fmi3Terminate", |h| h.inst.set_mode(Mode::Terminated).map(|_| FMI3_OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: *mut c_void) -> fmi3Status {
    call(instance, "fmi3Reset", |h| {
        h.inst.reset();
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(instance: *mut c_void, vrs: *const Vr, n_vrs: usize, values: *mut f64, n_values: usize) -> fmi3Status {
    call(instance, "fmi3GetFloat64", |h| h.inst.get_f64(slice(vrs, n_vrs), slice_mut(values, n_values)).map(|_| FMI3_OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(instance: *mut c_void, vrs: *const Vr, n_vrs: usize, values: *const f64, n_values: usize) -> fmi3Status {
    call(instance, "fmi3SetFloat64", |h| h.inst.set_f64(slice(vrs, n_vrs), slice(values, n_values)).map(|_| FMI3_OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetString(instance: *mut c_void, vrs: *const Vr, n_vrs: usize, values: *mut Str, n_values: usize) -> fmi3Status {
    call(instance, "fmi3GetString", |h| {
        let (vrs, out) = (slice(vrs, n_vrs), slice_mut(values, n_values));
        if vrs.len() != out.len() {
            return Err(format!("{} values for {} variables", out.len(), vrs.len()));
        }
        h.strings.clear();
        for &vr in vrs {
            h.strings.push(CString::new(h.inst.formulation(vr)?).expect("no NUL in a formulation name"));
        }
        for (o, s) in out.iter_mut().zip(&h.strings) {
            *o = s.as_ptr();
        }
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetString(instance: *mut c_void, vrs: *const Vr, n_vrs: usize, values: *const Str, n_values: usize) -> fmi3Status {
    call(instance, "fmi3SetString", |h| {
        let (vrs, vals) = (slice(vrs, n_vrs), slice(values, n_values));
        if vrs.len() != vals.len() {
            return Err(format!("{} values for {} variables", vals.len(), vrs.len()));
        }
        for (&vr, &v) in vrs.iter().zip(vals) {
            h.inst.set_formulation(vr, &text(v).unwrap_or_default())?;
        }
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetUInt32(instance: *mut c_void, vrs: *const Vr, n_vrs: usize, values: *mut u32, n_values: usize) -> fmi3Status {
    call(instance, "fmi3GetUInt32", |h| {
        let (vrs, out) = (slice(vrs, n_vrs), slice_mut(values, n_values));
        if vrs.len() != out.len() {
            return Err(format!("{} values for {} variables", out.len(), vrs.len()));
        }
        for (o, &vr) in out.iter_mut().zip(vrs) {
            *o = h.inst.substeps(vr)?;
        }
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetUInt32(instance: *mut c_void, vrs: *const Vr, n_vrs: usize, values: *const u32, n_values: usize) -> fmi3Status {
    call(instance, "fmi3SetUInt32", |h| {
        let (vrs, vals) = (slice(vrs, n_vrs), slice(values, n_values));
        if vrs.len() != vals.len() {
            return Err(format!("{} values for {} variables", vals.len(), vrs.len()));
        }
        for (&vr, &v) in vrs.iter().zip(vals) {
            h.inst.set_substeps(vr, v)?;
        }
        Ok(FMI3_OK)
    })
}

/// Get/Set of variable types this FMU has no variables of.
macro_rules! no_variables_of_type {
    ($($get:ident, $set:ident, $t:ty;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $get(instance: *mut c_void, vrs: *const Vr, n_vrs: usize, _values: *mut $t, _n_values: usize) -> fmi3Status {
            call(instance, stringify!($get), |_| if n_vrs == 0 || vrs.is_null() { Ok(FMI3_OK) } else { Err("this FMU has no variables of this type".into()) })
        }
        #[no_mangle]
        pub unsafe extern "C" fn $set(instance: *mut c_void, vrs: *const Vr, n_vrs: usize, _values: *const $t, _n_values: usize) -> fmi3Status {
            call(instance, stringify!($set), |_| if n_vrs == 0 || vrs.is_null() { Ok(FMI3_OK) } else { Err("this FMU has no variables of this type".into()) })
        }
    )*};
}

no_variables_of_type! {
    fmi3GetFloat32, fmi3SetFloat32, f32;
    fmi3GetInt8, fmi3SetInt8, i8;
    fmi3GetUInt8, fmi3SetUInt8, u8;
    fmi3GetInt16, fmi3SetInt16, i16;
    fmi3GetUInt16, fmi3SetUInt16, u16;
    fmi3GetInt32, fmi3SetInt32, i32;
    fmi3GetInt64, fmi3SetInt64, i64;
    fmi3GetUInt64, fmi3SetUInt64, u64;
    fmi3GetBoolean, fmi3SetBoolean, bool;
}

/// Functions of features this FMU does not offer: fmi3Error with a message.
macro_rules! not_offered {
    ($($name:ident($($arg:ident: $t:ty),*) => $what:literal;)*) => {$(
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: *mut c_void $(, $arg: $t)*) -> fmi3Status {
            $(let _ = $arg;)*
            call(instance, stringify!($name), |_| Err(concat!("this FMU does not offer ", $what).into()))
        }
    )*};
}

not_offered! {
    fmi3GetBinary(vrs: *const Vr, n: usize, sizes: *mut usize, values: *mut *const u8, nv: usize) => "Binary variables";
    fmi3SetBinary(vrs: *const Vr, n: usize, sizes: *const usize, values: *const *const u8, nv: usize) => "Binary variables";
    fmi3GetClock(vrs: *const Vr, n: usize, values: *mut bool) => "clocks";
    fmi3SetClock(vrs: *const Vr, n: usize, values: *const bool) => "clocks";
    fmi3GetNumberOfVariableDependencies(vr: Vr, n: *mut usize) => "variable dependencies (every unknown depends on every known)";
    fmi3GetVariableDependencies(dep: Vr, e: *mut usize, ind: *mut Vr, ei: *mut usize, kinds: *mut i32, n: usize) => "variable dependencies (every unknown depends on every known)";
    fmi3GetFMUState(state: *mut *mut c_void) => "getting and setting the FMU state";
    fmi3SetFMUState(state: *mut c_void) => "getting and setting the FMU state";
    fmi3FreeFMUState(state: *mut *mut c_void) => "getting and setting the FMU state";
    fmi3SerializedFMUStateSize(state: *mut c_void, size: *mut usize) => "serializing the FMU state";
    fmi3SerializeFMUState(state: *mut c_void, bytes: *mut u8, size: usize) => "serializing the FMU state";
    fmi3DeserializeFMUState(bytes: *const u8, size: usize, state: *mut *mut c_void) => "serializing the FMU state";
    fmi3GetAdjointDerivative(u: *const Vr, nu: usize, k: *const Vr, nk: usize, seed: *const f64, ns: usize, sens: *mut f64, nsens: usize) => "adjoint derivatives (directional derivatives only)";
    fmi3EnterConfigurationMode() => "structural parameters";
    fmi3ExitConfigurationMode() => "structural parameters";
    fmi3GetIntervalDecimal(vrs: *const Vr, n: usize, intervals: *mut f64, q: *mut i32) => "clocks";
    fmi3GetIntervalFraction(vrs: *const Vr, n: usize, c: *mut u64, r: *mut u64, q: *mut i32) => "clocks";
    fmi3GetShiftDecimal(vrs: *const Vr, n: usize, shifts: *mut f64) => "clocks";
    fmi3GetShiftFraction(vrs: *const Vr, n: usize, c: *mut u64, r: *mut u64) => "clocks";
    fmi3SetIntervalDecimal(vrs: *const Vr, n: usize, intervals: *const f64) => "clocks";
    fmi3SetIntervalFraction(vrs: *const Vr, n: usize, c: *const u64, r: *const u64) => "clocks";
    fmi3SetShiftDecimal(vrs: *const Vr, n: usize, shifts: *const f64) => "clocks";
    fmi3SetShiftFraction(vrs: *const Vr, n: usize, c: *const u64, r: *const u64) => "clocks";
    fmi3GetOutputDerivatives(vrs: *const Vr, n: usize, orders: *const i32, values: *mut f64, nv: usize) => "output derivatives";
    fmi3ActivateModelPartition(clock: Vr, t: f64) => "scheduled execution";
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    instance: *mut c_void,
    unknowns: *const Vr,
    n_unknowns: usize,
    knowns: *const Vr,
    n_knowns: usize,
    seed: *const f64,
    n_seed: usize,
    sensitivity: *mut f64,
    n_sensitivity: usize,
) -> fmi3Status {
    call(instance, "fmi3GetDirectionalDerivative", |h| {
        h.inst
            .directional_derivative(slice(unknowns, n_unknowns), slice(knowns, n_knowns), slice(seed, n_seed), slice_mut(sensitivity, n_sensitivity))
            .map(|_| FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(instance: *mut c_void) -> fmi3Status {
    call(instance, "fmi3EvaluateDiscreteStates", |_| Ok(FMI3_OK))
}

unsafe fn put<T>(p: *mut T, v: T) {
    if !p.is_null() {
        *p = v;
    }
}

#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: *mut c_void,
    discrete_states_need_update: *mut bool,
    terminate: *mut bool,
    nominals_changed: *mut bool,
    values_changed: *mut bool,
    next_event_time_defined: *mut bool,
    next_event_time: *mut f64,
) -> fmi3Status {
    // No discrete states and no events: nothing ever changes here.
    call(instance, "fmi3UpdateDiscreteStates", |_| {
        put(discrete_states_need_update, false);
        put(terminate, false);
        put(nominals_changed, false);
        put(values_changed, false);
        put(next_event_time_defined, false);
        put(next_event_time, 0.0);
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: *mut c_void) -> fmi3Status {
    call(instance, "fmi3EnterContinuousTimeMode", |h| h.inst.set_mode(Mode::ContinuousTime).map(|_| FMI3_OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3CompletedIntegratorStep(instance: *mut c_void, _no_set_state_prior: bool, enter_event_mode: *mut bool, terminate: *mut bool) -> fmi3Status {
    call(instance, "fmi3CompletedIntegratorStep", |_| {
        put(enter_event_mode, false);
        put(terminate, false);
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetTime(instance: *mut c_void, time: f64) -> fmi3Status {
    call(instance, "fmi3SetTime", |h| h.inst.set_time(time).map(|_| FMI3_OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetContinuousStates(instance: *mut c_void, x: *const f64, nx: usize) -> fmi3Status {
    call(instance, "fmi3SetContinuousStates", |h| h.inst.set_continuous_states(slice(x, nx)).map(|_| FMI3_OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(instance: *mut c_void, dx: *mut f64, nx: usize) -> fmi3Status {
    call(instance, "fmi3GetContinuousStateDerivatives", |h| {
        let out = slice_mut(dx, nx);
        let d = h.inst.derivatives()?;
        if out.len() != d.len() {
            return Err(format!("{} derivatives asked for, the model has {} states", out.len(), d.len()));
        }
        out.copy_from_slice(d);
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetEventIndicators(instance: *mut c_void, _z: *mut f64, nz: usize) -> fmi3Status {
    call(instance, "fmi3GetEventIndicators", |_| if nz == 0 { Ok(FMI3_OK) } else { Err(format!("the FMU has no event indicators, {nz} asked for")) })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetContinuousStates(instance: *mut c_void, x: *mut f64, nx: usize) -> fmi3Status {
    call(instance, "fmi3GetContinuousStates", |h| {
        let out = slice_mut(x, nx);
        let y = h.inst.continuous_states();
        if out.len() != y.len() {
            return Err(format!("{} states asked for, the model has {}", out.len(), y.len()));
        }
        out.copy_from_slice(y);
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(instance: *mut c_void, x: *mut f64, nx: usize) -> fmi3Status {
    call(instance, "fmi3GetNominalsOfContinuousStates", |h| {
        if nx != h.inst.n_states() {
            return Err(format!("{nx} nominals asked for, the model has {} states", h.inst.n_states()));
        }
        slice_mut(x, nx).fill(1.0);
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(instance: *mut c_void, n: *mut usize) -> fmi3Status {
    call(instance, "fmi3GetNumberOfEventIndicators", |_| {
        put(n, 0);
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(instance: *mut c_void, n: *mut usize) -> fmi3Status {
    call(instance, "fmi3GetNumberOfContinuousStates", |h| {
        put(n, h.inst.n_states());
        Ok(FMI3_OK)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: *mut c_void) -> fmi3Status {
    call(instance, "fmi3EnterStepMode", |h| h.inst.set_mode(Mode::Step).map(|_| FMI3_OK))
}

#[no_mangle]
pub unsafe extern "C" fn fmi3DoStep(
    instance: *mut c_void,
    _current_communication_point: f64,
    step: f64,
    _no_set_state_prior: bool,
    event_handling_needed: *mut bool,
    terminate: *mut bool,
    early_return: *mut bool,
    last_successful_time: *mut f64,
) -> fmi3Status {
    call(instance, "fmi3DoStep", |h| {
        put(event_handling_needed, false);
        put(terminate, false);
        put(early_return, false);
        let result = h.inst.do_step(step);
        let mut t = [0.0];
        h.inst.get_f64(&[crate::variables::VR_TIME], &mut t)?;
        put(last_successful_time, t[0]);
        result.map(|_| FMI3_OK)
    })
}

/// Unused statuses, named for completeness of the C enum.
const _: [fmi3Status; 2] = [FMI3_WARNING, FMI3_DISCARD];
