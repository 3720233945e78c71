//! RFT calibrated from the DEM reproduces the DEM's rod forces at an angle and a depth that
//! were not used in the fit (issue 5: "Must show").
//!
//! The committed coefficients (configs/rft-plastic6mm.toml) were fitted by
//! `sandswim calibrate-rft configs/calibrate-rft.toml` to drags at ψ = 0, 15, 45, 60, 90° and
//! depths 4 and 7 cm. Here the same rod (one robot segment, 50 × 25 × 40 mm) is dragged with
//! the spec's own settings (bed, speed, travel, transient, blocks, dt, µ_bp) at ψ = 30° and
//! 5.5 cm — both held out — and F∥, F⊥ are compared with the RFT prediction.
//!
//! Tolerance, per component: 2·√(r² + se²), r the fit's residual rms on the points it was
//! fitted to (the coefficient file's `calibration.residual_rms_n`, 0.164 N) and se the held-out
//! drag's own standard error. The law cannot be exact for this medium — the DEM's head-on force
//! grows more slowly than ∝ depth (F⊥(90°) ×1.29 from 4 to 7 cm where ∝ depth gives ×1.75) —
//! so r is the model's error plus the DEM's noise; a held-out point inside the fitted ranges
//! should miss by about that, and 2× allows a ≈ 2σ deviation. The bound is loose (0.33 N on
//! forces of ≈ 1 N) because the fit is; it still fails for a law without the depth scaling or
//! with the coefficients off by 30 %.
//! Measured (1 run, deterministic): DEM F∥ = 1.203 ± 0.028 N, F⊥ = 0.927 ± 0.027 N; RFT
//! F∥ = 1.196 N (−0.6 %), F⊥ = 0.661 N (−29 %).

use sandswim::medium::rft::CoefficientFile;
use sandswim::study::rft_calibrate::drag::{dem_drag, rft_force, RodDrag};
use sandswim::study::rft_calibrate::{check_clearance, LoadedSpec};
use std::path::Path;

#[test]
fn rft_reproduces_dem_rod_forces_at_a_held_out_angle_and_depth() {
    let spec = LoadedSpec::load(Path::new("configs/calibrate-rft.toml")).unwrap();
    let coeffs = CoefficientFile::load(Path::new("configs/rft-plastic6mm.toml")).unwrap();
    let (angle, depth) = (30.0, 0.055);
    assert!(!spec.spec.drag.angles_deg.contains(&angle));
    assert!(!spec.spec.drag.depths_m.contains(&depth));
    let residual = coeffs.calibration.as_ref().unwrap()["residual_rms_n"]
        .as_float()
        .unwrap();
    let rod = RodDrag {
        angle_deg: angle,
        depth_m: depth,
        ..spec.rods()[0]
    };
    let bed = spec.load_bed().unwrap();
    let settings = spec.drag_settings();
    check_clearance(&bed, &rod, settings.travel_m, "held-out drag").unwrap();
    let dem = dem_drag(&bed, &rod, &settings).unwrap();
    let rft = rft_force(coeffs.law, spec.spec.rft.element_size_m, &rod).unwrap();
    let tol = |se: f64| 2.0 * (residual * residual + se * se).sqrt();
    eprintln!(
        "held out ψ = {angle}°, depth {depth} m: DEM F∥ = {:.4} ± {:.4} N, F⊥ = {:.4} ± {:.4} N; \
         RFT F∥ = {:.4} N, F⊥ = {:.4} N; fit residual {residual:.4} N; {} particles, {:.0} s",
        dem.mean.parallel,
        dem.std_error.parallel,
        dem.mean.perpendicular,
        dem.std_error.perpendicular,
        rft.parallel,
        rft.perpendicular,
        dem.particles,
        dem.wall_s
    );
    let d_par = (rft.parallel - dem.mean.parallel).abs();
    let d_perp = (rft.perpendicular - dem.mean.perpendicular).abs();
    assert!(
        d_par <= tol(dem.std_error.parallel),
        "F∥ off by {d_par:.4} N"
    );
    assert!(
        d_perp <= tol(dem.std_error.perpendicular),
        "F⊥ off by {d_perp:.4} N"
    );
}

/// Bad calibration specs are refused naming the file, the field and the valid range; a rod
/// too close to the floor is refused before any drag, naming the margin.
#[test]
fn calibration_spec_errors_name_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let base = std::fs::read_to_string("configs/calibrate-rft.toml")
        .unwrap()
        .replace(
            "../tests/fixtures",
            &format!("{}/tests/fixtures", env!("CARGO_MANIFEST_DIR")),
        );
    let err = |from: &str, to: &str| {
        let p = dir.path().join("spec.toml");
        std::fs::write(&p, base.replace(from, to)).unwrap();
        match LoadedSpec::load(&p) {
            Ok(_) => panic!("accepted {to}"),
            Err(e) => e.to_string(),
        }
    };
    assert!(err("90.0]", "120.0]").contains("drag.angles_deg = 120"));
    assert!(err("transient_m = 0.01", "transient_m = 0.05").contains("drag.transient_m = 0.05"));
    assert!(err("blocks = 8", "blocks = 1").contains("drag.blocks = 1"));
    assert!(err("size_m = [0.05", "size_m = [-0.05").contains("rod.size_m[0]"));
    assert!(err("speed_m_s", "sped_m_s").contains("sped_m_s"));
    let p = dir.path().join("ok.toml");
    std::fs::write(&p, &base).unwrap();
    let spec = LoadedSpec::load(&p).unwrap();
    let bed = spec.load_bed().unwrap();
    let deep = RodDrag {
        depth_m: 0.1,
        ..spec.rods()[0]
    };
    let e = check_clearance(&bed, &deep, 0.03, "spec")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("above the floor") && e.contains("grain diameters"),
        "{e}"
    );
    let long = RodDrag {
        angle_deg: 0.0,
        ..spec.rods()[0]
    };
    let e = check_clearance(&bed, &long, 0.06, "spec")
        .unwrap_err()
        .to_string();
    assert!(e.contains("travel"), "{e}");
}
