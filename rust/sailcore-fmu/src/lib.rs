//! sailcore as an FMI 3.0 FMU: model exchange and co-simulation in one binary, which is this
//! crate built as a `cdylib` (the Rust core itself; no Python at run time).
//!
//! - [`resource`]: `resources/model.json`, everything the model is built from;
//! - [`variables`]: the one table of variables and the `modelDescription.xml` written from it;
//! - [`instance`]: one FMU instance in safe Rust (parameters, state, inputs, the model);
//! - [`ffi`]: the FMI 3.0 C functions over it, written directly.
//!
//! Why the C API by hand and not rust-fmi's `fmi-export`: its `FmuModel` derive fixes the
//! variables at compile time from a struct's fields, while an FMU of sailcore has variables
//! that depend on the model it is built from (the number of modes sizes `q`, `qdot`,
//! `modal_force`, `damping`; the body's probes name outputs), and one compiled binary must
//! serve every model, reading the model from its resources.  The C surface is small and
//! stable (the standard's header), and writing it here keeps the dependencies at serde.
//!
//! [`archive`] gives the files of an FMU for a model; the Python package zips them with the
//! binary (`sailcore.fmu.build`, docs/integration.md).

pub mod ffi;
pub mod instance;
pub mod resource;
pub mod variables;

use sailcore_core::{CoreError, Model};

pub use instance::{Instance, Interface, Mode};
pub use resource::{Parameters, Resource};

/// The text files of an FMU of a model, and where its binary goes.
#[derive(Clone, Debug)]
pub struct Archive {
    /// `modelDescription.xml`.
    pub model_description: String,
    /// `resources/model.json`.
    pub resource: String,
    /// Path of the binary inside the archive: `binaries/<platform>/<identifier><suffix>`.
    pub binary_path: String,
}

/// The files of an FMU of `model` whose binary is named `model_identifier` (a C identifier:
/// letters, digits and `_`, not starting with a digit).
pub fn archive(model: &Model, model_identifier: &str, model_name: &str) -> Result<Archive, CoreError> {
    let valid = model_identifier.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_') && model_identifier.chars().all(|c| c.is_ascii_alphanumeric() || c == '_');
    if !valid {
        return Err(CoreError::InvalidInput {
            field: "model_identifier".into(),
            expected: "a C identifier (letters, digits, _; not starting with a digit)".into(),
            got: format!("{model_identifier:?}"),
        });
    }
    let res = Resource::from_model(model);
    let resource = res.to_json();
    let token = variables::instantiation_token(&resource);
    let model_description = variables::model_description(&res, model_identifier, model_name, &token)?;
    let binary_path = format!("binaries/{}/{model_identifier}{}", variables::platform_tuple(), variables::library_suffix());
    Ok(Archive { model_description, resource, binary_path })
}
