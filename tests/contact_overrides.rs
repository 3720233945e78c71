//! `medium.contact`: the bed's contact law replaced for one run, the packing kept.
//!
//! * The override is checked by name and reaches the world (the summary's
//!   `medium_parameters`).
//! * A bed settled under one law is out of equilibrium under another; how far is measured
//!   here on the LAMMPS peer bed (10 108 grains, poured at k = 2e5, µpp = 0.08), over 0.1 s
//!   after the switch (`cargo test --release --test contact_overrides -- --nocapture` prints
//!   the numbers docs/dem.md quotes). For k the answer is known: with the contact network
//!   unchanged, each overlap under a fixed load scales as δ ∝ k^(−2/3) (Hertz), so the column
//!   shortens by (2^(2/3) − 1)·Σδ when k halves and lengthens by (1 − 2^(−2/3))·Σδ when it
//!   doubles: the ratio of the two surface moves is −(2^(2/3) − 1)/(1 − 2^(−2/3)) = −1.587,
//!   whatever Σδ is. The test asserts that ratio within 25 % (the surface is the mean top of
//!   81 grain columns, averaged over the last 50 ms; the elastic ringing of the column after
//!   the switch and a little slip at the contacts that yield are the error). Measured: −1.54.
//! * Friction: raising µpp keeps every contact that held (no move); lowering it lets the
//!   contacts at the old Coulomb limit slip and the bed compacts (measured −0.07 d in 0.1 s).

use sandswim::medium::dem::bed::packing;
use sandswim::medium::dem::lammps::read_lammps_bed;
use sandswim::medium::dem::{Bed, ContactOverrides};
use sandswim::scene::LoadedScene;
use std::path::Path;

fn peer_bed() -> Bed {
    read_lammps_bed(
        Path::new("tests/fixtures/bed_plastic6mm.data.gz"),
        [true, true],
    )
    .unwrap()
}

/// Surface move (m, time-averaged over the second half) and the largest mean KE per grain in
/// units of m·g·d over 0.1 s after the override.
fn relax(bed: &Bed, o: ContactOverrides) -> (f64, f64) {
    let mut cfg = bed.spec().dem_config(2);
    o.apply(&mut cfg.contact);
    cfg.dt = Some(4e-5);
    let mut w = sandswim::medium::dem::DemWorld::new(cfg, &bed.states).unwrap();
    let c = bed.spec().container;
    let (_, h0) = packing(&c, &bed.states);
    let n = bed.states.len() as f64;
    let d = bed.spec().particles.diameter;
    let m = bed.spec().particles.density * std::f64::consts::PI / 6.0 * d.powi(3);
    let (mut h_sum, mut samples, mut ke_max) = (0.0, 0, 0.0f64);
    for k in 0..100 {
        w.run(25).unwrap(); // 1 ms
        ke_max = ke_max.max(w.kinetic_energy() / n / (m * 9.81 * d));
        if k >= 50 {
            h_sum += packing(&c, &w.states()).1;
            samples += 1;
        }
    }
    (h_sum / samples as f64 - h0, ke_max)
}

#[test]
fn a_new_k_moves_the_surface_as_hertz_scaling_says_and_friction_changes_are_reported() {
    let bed = peer_bed();
    let d = bed.spec().particles.diameter;
    let none = relax(&bed, ContactOverrides::default());
    let soft = relax(
        &bed,
        ContactOverrides {
            k: Some(1e5),
            ..Default::default()
        },
    );
    let hard = relax(
        &bed,
        ContactOverrides {
            k: Some(4e5),
            ..Default::default()
        },
    );
    let mut report = vec![("none", none), ("k 1e5", soft), ("k 4e5", hard)];
    for mu in [0.04, 0.16] {
        let o = ContactOverrides {
            mu_pp: Some(mu),
            ..Default::default()
        };
        report.push((
            if mu < 0.1 { "mu_pp 0.04" } else { "mu_pp 0.16" },
            relax(&bed, o),
        ));
    }
    for (name, (dh, ke)) in &report {
        eprintln!(
            "override {name:>10}: surface moved {:+.2e} m = {:+.4} d, largest KE/(m g d) {ke:.2e}",
            dh,
            dh / d
        );
    }
    // the bed as poured stays put: its drift is the reference the others are measured from
    let (soft_dh, hard_dh) = (soft.0 - none.0, hard.0 - none.0);
    assert!(
        soft_dh < 0.0 && hard_dh > 0.0,
        "softer sinks, harder rises: {soft_dh:e} {hard_dh:e}"
    );
    let ratio = soft_dh / hard_dh;
    // Friction: every contact that held under µpp = 0.08 holds under 0.16, so a higher µpp
    // leaves the packing as it is (within 0.01 d); under 0.04 the contacts at the old limit
    // slip and the bed compacts (by more than 0.02 d: the slip needs no more than a fraction of
    // the overlaps, which are ≈ 0.005 d).
    let (lower_mu, higher_mu) = (report[3].1 .0 - none.0, report[4].1 .0 - none.0);
    assert!(
        higher_mu.abs() < 0.01 * d,
        "µpp 0.16 moved the surface {higher_mu:e} m"
    );
    assert!(
        lower_mu < -0.02 * d,
        "µpp 0.04 moved the surface {lower_mu:e} m"
    );
    let hertz = -(2f64.powf(2.0 / 3.0) - 1.0) / (1.0 - 2f64.powf(-2.0 / 3.0));
    assert!(
        (ratio / hertz - 1.0).abs() < 0.25,
        "surface moves {soft_dh:e} / {hard_dh:e} = {ratio:.3}, Hertz {hertz:.3}"
    );
}

#[test]
fn medium_contact_is_checked_by_name_and_reaches_the_summary_parameters() {
    let scene = |contact: &str| swim_scene("dem", &format!("contact = {contact}"));
    for (bad, field) in [
        ("{ k = 0.0 }", "medium.contact.k"),
        ("{ gn = -1.0 }", "medium.contact.gn"),
        ("{ mu_pp = nan }", "medium.contact.mu_pp"),
        ("{ mu_wall = -0.1 }", "medium.contact.mu_wall"),
    ] {
        let e = LoadedScene::from_str(&scene(bad), "t", Some(".".into()), &[])
            .err()
            .unwrap_or_else(|| panic!("accepted {bad}"))
            .to_string();
        assert!(e.contains(field), "{e}");
    }
    let e = LoadedScene::from_str(&scene("{ mu_bp = 0.1 }"), "t", Some(".".into()), &[])
        .expect_err("mu_bp has its own field")
        .to_string();
    assert!(e.contains("unknown field `mu_bp`"), "{e}");
    let l = LoadedScene::from_str(
        &scene("{ mu_pp = 0.16, k = 3e5 }"),
        "t",
        Some(".".into()),
        &[],
    )
    .unwrap();
    let setup = sandswim::setup::build(&l).unwrap();
    let p: std::collections::BTreeMap<_, _> = setup.sim.medium().parameters().into_iter().collect();
    assert_eq!(p["mu_pp"], 0.16);
    assert_eq!(p["k"], 3e5);
    // the others keep the bed's values (the peer bed: LAMMPS' contact.lmp)
    assert_eq!((p["gn"], p["mu_wall"], p["mu_bp"]), (5.0, 0.27, 0.27));
}

#[test]
fn the_tangential_spring_is_refused_by_the_native_dem_and_range_checked() {
    let scene =
        |kind: &str, history: &str| swim_scene(kind, &format!("tangential_history = {history}"));
    let load = |s: String| LoadedScene::from_str(&s, "t", Some(".".into()), &[]);
    // the native DEM keeps no per-contact state: refused by name, pointing to the engine
    // that has the spring
    let refused = |s: String, what: &str| match load(s) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted: {what}"),
    };
    let e = refused(scene("dem", "{}"), "the spring in the native DEM");
    assert!(
        e.contains("medium.tangential_history") && e.contains("\"lammps\""),
        "{e}"
    );
    let e = refused(scene("lammps", "{ poisson_ratio = 0.7 }"), "ν > 0.5");
    assert!(
        e.contains("medium.tangential_history.poisson_ratio = 0.7"),
        "{e}"
    );
    let e = refused(scene("lammps", "{ stiffness = 1.0 }"), "an unknown key");
    assert!(e.contains("stiffness"), "{e}");
    // rolling resistance likewise: LAMMPS only, µ_roll ≥ 0
    let rolling =
        |kind: &str, value: &str| swim_scene(kind, &format!("rolling_resistance = {value}"));
    let e = refused(rolling("dem", "{ mu = 0.1 }"), "rolling in the native DEM");
    assert!(
        e.contains("medium.rolling_resistance") && e.contains("\"lammps\""),
        "{e}"
    );
    let e = refused(rolling("lammps", "{ mu = -0.1 }"), "µ_roll < 0");
    assert!(e.contains("medium.rolling_resistance.mu = -0.1"), "{e}");
}

/// A short wave swim in the peer bed with `medium.kind = kind` and one more medium line.
fn swim_scene(kind: &str, medium_line: &str) -> String {
    format!(
        r#"
[robot]
urdf = "builtin:sandfish7"
[controller]
kind = "wave"
frequency_hz = 1.0
joint_amplitude_rad = 0.5
[medium]
kind = "{kind}"
bed = "tests/fixtures/bed_plastic6mm.data.gz"
{medium_line}
[time]
duration_s = 0.001
dt_s = 4e-5
"#
    )
}
