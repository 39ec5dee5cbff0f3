//! Builds the FMU binary (the `sailcore-fmu` cdylib: the Rust core with the FMI 3.0 C API)
//! and hands it to the extension, which embeds it (`src/fmu.rs`), so that a pip-installed
//! sailcore writes FMUs without a Rust toolchain.  A nested `cargo build` of that one crate,
//! release profile, in its own target directory (`target/fmu-binary`: the outer build holds
//! the lock of its own), for the same target as this extension.  CI pays for it once: the
//! core and its dependencies compile a second time there (about a minute on 2 cores).
//!
//! `SAILCORE_FMU_BINARY=/path/to/libsailcore_fmu.so` embeds a binary built elsewhere instead.

use std::env;
use std::path::{Path, PathBuf};
use std::process::Command;

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    let dest = out.join("sailcore_fmu_binary");
    println!("cargo:rerun-if-env-changed=SAILCORE_FMU_BINARY");
    if let Some(prebuilt) = env::var_os("SAILCORE_FMU_BINARY") {
        println!("cargo:rerun-if-changed={}", Path::new(&prebuilt).display());
        std::fs::copy(&prebuilt, &dest).unwrap_or_else(|e| panic!("SAILCORE_FMU_BINARY={}: {e}", Path::new(&prebuilt).display()));
        return;
    }
    let manifest_dir = PathBuf::from(env::var_os("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let root = manifest_dir.parent().and_then(Path::parent).expect("rust/sailcore-py sits two levels below the workspace").to_path_buf();
    for dep in ["rust/sailcore-fmu", "rust/sailcore-core", "rust/sailcore-ode", "Cargo.toml", "Cargo.lock"] {
        println!("cargo:rerun-if-changed={}", root.join(dep).display());
    }
    // SAILCORE_FMU_TARGET_DIR, else <CARGO_TARGET_DIR or the workspace's target>/fmu-binary.
    let target_dir = env::var_os("SAILCORE_FMU_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| {
        env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| root.join("target")).join("fmu-binary")
    });
    println!("cargo:rerun-if-env-changed=SAILCORE_FMU_TARGET_DIR");
    println!("cargo:rerun-if-env-changed=CARGO_TARGET_DIR");
    let target = env::var("TARGET").expect("cargo sets TARGET");
    let host = env::var("HOST").expect("cargo sets HOST");
    let cargo = env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.arg("build").arg("--release").arg("--lib").arg("--manifest-path").arg(root.join("rust/sailcore-fmu/Cargo.toml")).arg("--target-dir").arg(&target_dir);
    if target != host {
        cmd.arg("--target").arg(&target);
    }
    // The outer build's settings for *this* package (features, flags of the extension's
    // link, its target dir) must not leak into the FMU's; the jobserver is shared.
    for (key, _) in env::vars_os() {
        let key = key.to_string_lossy().into_owned();
        let keep = matches!(key.as_str(), "CARGO_HOME" | "CARGO_MAKEFLAGS" | "CARGO_NET_OFFLINE" | "CARGO_REGISTRIES_CRATES_IO_PROTOCOL");
        if (key.starts_with("CARGO_") && !keep) || key.starts_with("PYO3_") || matches!(key.as_str(), "OUT_DIR" | "TARGET" | "HOST" | "PROFILE" | "OPT_LEVEL" | "DEBUG" | "NUM_JOBS") {
            cmd.env_remove(&key);
        }
    }
    let status = cmd.status().expect("could not run cargo to build the FMU binary (rust/sailcore-fmu)");
    assert!(status.success(), "building the FMU binary (rust/sailcore-fmu) failed: {status}");
    let dir = if target != host { target_dir.join(&target).join("release") } else { target_dir.join("release") };
    let os = env::var("CARGO_CFG_TARGET_OS").unwrap_or_default();
    let file = match os.as_str() {
        "windows" => "sailcore_fmu.dll",
        "macos" | "ios" => "libsailcore_fmu.dylib",
        _ => "libsailcore_fmu.so",
    };
    std::fs::copy(dir.join(file), &dest).unwrap_or_else(|e| panic!("the FMU binary {}: {e}", dir.join(file).display()));
}
