//! Build script: only the `lammps` feature needs one. It compiles `src/medium/lammps/shim.c`
//! (MPI calls and `lammps_open`, whose MPI types stay in C) with the machine's `mpicc` into a
//! static library, and links it with liblammps and MPI (`apt install liblammps-dev
//! libopenmpi-dev`; `LAMMPS_INCLUDE` / `LAMMPS_LIB` point elsewhere, `MPICC` names another
//! compiler wrapper).

use std::env;
use std::path::PathBuf;
use std::process::Command;

fn main() {
    println!("cargo:rerun-if-changed=build.rs");
    if env::var_os("CARGO_FEATURE_LAMMPS").is_none() {
        return;
    }
    println!("cargo:rerun-if-changed=src/medium/lammps/shim.c");
    for v in ["MPICC", "LAMMPS_INCLUDE", "LAMMPS_LIB"] {
        println!("cargo:rerun-if-env-changed={v}");
    }
    let out = PathBuf::from(env::var("OUT_DIR").unwrap());
    let mpicc = env::var("MPICC").unwrap_or_else(|_| "mpicc".into());
    let include = env::var("LAMMPS_INCLUDE").unwrap_or_else(|_| "/usr/include/lammps".into());
    let obj = out.join("shim.o");
    let status = Command::new(&mpicc)
        .args([
            "-O2",
            "-fPIC",
            "-c",
            "src/medium/lammps/shim.c",
            "-DLAMMPS_LIB_MPI",
        ])
        .arg(format!("-I{include}"))
        .arg("-o")
        .arg(&obj)
        .status()
        .unwrap_or_else(|e| {
            panic!(
                "feature \"lammps\": cannot run {mpicc} ({e}); install the MPI compiler \
                 wrapper (apt install libopenmpi-dev) or set MPICC"
            )
        });
    assert!(
        status.success(),
        "feature \"lammps\": {mpicc} failed on src/medium/lammps/shim.c; is liblammps-dev \
         installed (library.h in {include}; set LAMMPS_INCLUDE)?"
    );
    let lib = out.join("libsandswim_shim.a");
    let _ = std::fs::remove_file(&lib);
    let status = Command::new("ar")
        .arg("crs")
        .arg(&lib)
        .arg(&obj)
        .status()
        .expect("feature \"lammps\": cannot run ar");
    assert!(status.success(), "feature \"lammps\": ar failed");
    println!("cargo:rustc-link-search=native={}", out.display());
    println!("cargo:rustc-link-lib=static=sandswim_shim");
    // MPI's link flags as its wrapper gives them (-L… -lmpi)
    let link = Command::new(&mpicc)
        .arg("--showme:link")
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
        .unwrap_or_else(|| "-lmpi".into());
    for flag in link.split_whitespace() {
        if let Some(dir) = flag.strip_prefix("-L") {
            println!("cargo:rustc-link-search=native={dir}");
        } else if let Some(l) = flag.strip_prefix("-l") {
            println!("cargo:rustc-link-lib={l}");
        }
    }
    if let Ok(dir) = env::var("LAMMPS_LIB") {
        println!("cargo:rustc-link-search=native={dir}");
    }
    println!("cargo:rustc-link-lib=lammps");
}
