//! Without the `lammps` feature a scene with `medium.kind = "lammps"` is refused as bad input
//! (exit 2), naming the feature and the command that builds it, before any bed is read.
#![cfg(not(feature = "lammps"))]

use std::process::Command;

#[test]
fn a_lammps_scene_without_the_feature_names_the_build_command() {
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("s.toml");
    std::fs::write(
        &scene,
        r#"
robot = { urdf = "builtin:sandfish7" }
controller = { kind = "wave", frequency_hz = 1.0, amplitude_over_wavelength = 0.2 }
medium = { kind = "lammps", bed = "no-such-bed.data" }
time = { duration_s = 0.01, dt_s = 4e-5 }
"#,
    )
    .unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_sandswim"))
        .args(["run", scene.to_str().unwrap(), "--out"])
        .arg(tmp.path().join("o"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("--features lammps"), "{err}");
    assert!(
        !err.contains("no-such-bed"),
        "refused before the bed is read: {err}"
    );
}
