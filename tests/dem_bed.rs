//! Beds: a small poured and settled bed in a walled box, bed files, and the LAMMPS bed.
//!
//! Force balance: at rest the floor and walls carry the whole weight, Σ F_z(walls) = Σ m·g.
//! A bed that meets the KE criterion (mean KE < 1e-5 m g d, residual speeds ~1 mm/s) still rings
//! in its elastic modes: the instantaneous wall load oscillates by ~1 % (measured 0.998–1.012). Its time average over T = 0.1 s differs from the weight by
//! ΔP/(M·g·T) ≲ 1e-3/(9.81·0.1) = 0.1 % (ΔP the change of momentum), so 0.5 % is a real test
//! of the statics (it caught friction chatter: with an uncapped v_reg ramp the wall load was
//! 1.33× the weight; see contact.rs).

use sandswim::medium::dem::bed::{build_bed, Bed, BedSpec};
use sandswim::medium::dem::bench::reference_bed;
use sandswim::medium::dem::lammps::read_lammps_bed;
use sandswim::Error;
use std::path::Path;
use std::sync::OnceLock;

const SPEC: &str = r#"
seed = 42
[container]
size = [0.045, 0.045, 0.2]
periodic = [false, false]
[particles]
diameter = 0.006
density = 1030.0
count = 1200
distribution = { kind = "uniform", half_width = 0.05 }
"#;

fn small_bed() -> &'static Bed {
    static BED: OnceLock<Bed> = OnceLock::new();
    BED.get_or_init(|| {
        let spec = BedSpec::from_toml(SPEC, "test spec").unwrap();
        build_bed(&spec, 2, |_| {}).unwrap()
    })
}

#[test]
fn settled_bed_walls_carry_the_total_weight() {
    let bed = small_bed();
    let mut w = bed.world(2, None).unwrap();
    let n = w.len() as f64;
    let m = bed.spec().particles.density * std::f64::consts::PI / 6.0 * 0.006f64.powi(3);
    let ke_unit = n * m * 9.81 * 0.006;
    // the criterion the builder stopped on, evaluated on the saved state
    let ke_ratio = w.kinetic_energy() / ke_unit;
    let weight: f64 =
        (0..w.len()).map(|i| w.particle_mass(i as u32)).sum::<f64>() * w.config().gravity;
    let steps = (0.1 / w.dt()).round() as usize;
    let mut fz_sum = 0.0;
    let (mut lo, mut hi) = (f64::INFINITY, 0.0f64);
    for _ in 0..steps {
        w.step().unwrap();
        let f: f64 = w.wall_reactions().iter().map(|f| f.z).sum();
        lo = lo.min(f);
        hi = hi.max(f);
        fz_sum += f;
    }
    let fz = fz_sum / steps as f64;
    eprintln!(
        "instantaneous wall load / weight in [{:.4}, {:.4}]",
        lo / weight,
        hi / weight
    );
    eprintln!(
        "KE/(m g d) after 0.1 s more: {:.2e}",
        w.kinetic_energy() / ke_unit
    );
    eprintln!(
        "bed: {} particles, φ = {:.3}, surface {:.4} m, KE/(m g d) = {ke_ratio:.2e}, walls Fz / weight = {:.5}",
        bed.states.len(),
        bed.meta.packing_fraction,
        bed.meta.surface_height,
        fz / weight
    );
    assert!((fz / weight - 1.0).abs() < 5e-3);
    assert!(ke_ratio < bed.spec().settle.ke_threshold);
    // a random loose/close packing of near-monodisperse spheres in a small box: 0.55–0.64
    assert!((0.55..0.64).contains(&bed.meta.packing_fraction));
    let vol: f64 = bed
        .states
        .iter()
        .map(|s| 4.0 / 3.0 * std::f64::consts::PI * s.radius.powi(3))
        .sum();
    let h_est = vol / (0.045 * 0.045 * bed.meta.packing_fraction);
    assert!(
        (bed.meta.surface_height / h_est - 1.0).abs() < 0.15,
        "{} vs {h_est}",
        bed.meta.surface_height
    );
}

#[test]
fn bed_file_round_trip_mismatch_and_truncation() {
    let bed = small_bed();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bed.sswbed");
    bed.save(&path).unwrap();
    let back = Bed::load(&path).unwrap();
    assert!(
        back.meta == bed.meta && back.states == bed.states,
        "round trip changed the bed"
    );
    assert!(back.matches(bed.spec()).is_ok());

    let mut other = bed.spec().clone();
    other.contact.mu_pp = 0.1;
    other.seed = 7;
    let diffs = back.matches(&other).unwrap_err();
    assert_eq!(diffs.len(), 2, "{diffs:?}");
    let msg = back
        .check_matches(&other, "scene.toml")
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("contact.mu_pp: 0.08 vs 0.1") && msg.contains("seed: 42 vs 7"),
        "{msg}"
    );

    let bytes = std::fs::read(&path).unwrap();
    for cut in [0, 5, 20, 100, bytes.len() / 2, bytes.len() - 1] {
        let e = Bed::from_bytes(&bytes[..cut], "cut").unwrap_err();
        assert!(matches!(e, Error::Input(_)), "{e}");
    }
    let e = Bed::from_bytes(&bytes[..bytes.len() - 100], "cut")
        .unwrap_err()
        .to_string();
    assert!(e.contains("truncated"), "{e}");
    let mut bad = bytes.clone();
    let k = bad.len() - 50;
    bad[k] ^= 1;
    assert!(Bed::from_bytes(&bad, "flip")
        .unwrap_err()
        .to_string()
        .contains("checksum"));
}

#[test]
fn spec_rejects_unknown_fields_and_missing_count() {
    let e = BedSpec::from_toml(&SPEC.replace("seed = 42", "seed = 42\nsede = 1"), "x").unwrap_err();
    assert!(matches!(e, Error::Input(_)) && e.to_string().contains("sede"));
    let e = BedSpec::from_toml(&SPEC.replace("count = 1200", ""), "x").unwrap_err();
    assert!(e.to_string().contains("count"));
}

#[test]
fn lammps_bed_is_read_with_its_packing_and_surface() {
    // shared/peers/README.md: 10 108 spheres, surface ≈ 0.130 m, packing fraction 0.61
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/bed_plastic6mm.data.gz");
    let bed = read_lammps_bed(&path, [true, true]).unwrap();
    assert_eq!(bed.states.len(), 10108);
    assert!(
        (bed.meta.surface_height - 0.130).abs() < 0.004,
        "{}",
        bed.meta.surface_height
    );
    assert!(
        (bed.meta.packing_fraction - 0.61).abs() < 0.02,
        "{}",
        bed.meta.packing_fraction
    );
    assert_eq!(bed.states, reference_bed().unwrap().states);
    let big = bed.replicate(2, 3).unwrap();
    assert_eq!(big.states.len(), 6 * 10108);
    assert!((big.spec().container.size[1] - 3.0 * 0.1197).abs() < 1e-12);
    // the geometry alone (for an engine that replicates the grains itself) is the replicated
    // bed's to the bit: the robot is buried below the same surface by either route
    let geometry = bed.replicated_geometry(2, 3).unwrap();
    assert!(geometry.states.is_empty());
    assert_eq!(geometry.meta, big.meta);
}

#[test]
fn example_spec_parses_and_equals_the_test_spec() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/bed_plastic6mm_small.toml");
    let ex = BedSpec::load(&path).unwrap();
    assert_eq!(ex, BedSpec::from_toml(SPEC, "test spec").unwrap());
}
