//! Analytic checks of the RFT medium (src/medium/rft, physics.md §6).
//!
//! Reference: the law integrated by hand. A box translating along one of its axes, fully
//! buried, has one leading face pushed head-on (ψ = 90°, σ⊥(90°)), four faces sliding along
//! themselves (ψ = 0, σ∥(0)) and a back face with no stress, each ∝ the depth of its centroid,
//! which for every face pair averages to the box centre's depth d. So
//! F = −d·s(v)·[A_front·σ⊥(90°) + A_sliding·σ∥(0)] along the motion, exactly: the law is
//! linear in depth and the centroid rule is exact for linear integrands, so the tolerance is
//! round-off (1e-9 relative). From it: F ∝ depth, ∝ area at a fixed shape, speed-independent
//! up to s(v) = v/√(v² + v₀²), zero above the surface.

use parry3d_f64::shape::SharedShape;
use sandswim::math::{Pose, Rotation, Vector};
use sandswim::medium::rft::{link_elements, RftLaw, RftMedium};
use sandswim::medium::Medium;
use sandswim::scene::LoadedScene;
use sandswim::step::{LinkShapes, LinkState, Wrench};

const LAW: RftLaw = RftLaw {
    c_s_n_m3: 1.2e4,
    c_f_n_m3: 6.0e3,
    gamma0: 1.5,
    regularisation_speed_m_s: 1e-3,
};

fn boxed(half: [f64; 3]) -> Vec<LinkShapes> {
    vec![LinkShapes {
        name: "box".into(),
        shapes: vec![(
            Pose::IDENTITY,
            SharedShape::cuboid(half[0], half[1], half[2]),
        )],
    }]
}

fn state(c: Vector, v: Vector, w: Vector, rot: Rotation) -> LinkState {
    LinkState {
        pose: Pose::from_parts(c, rot),
        com: c,
        linvel: v,
        angvel: w,
    }
}

fn wrench(half: [f64; 3], s: LinkState, element: f64) -> Wrench {
    let mut m = RftMedium::new(LAW, 0.0, element).unwrap();
    let mut out = [Wrench::ZERO];
    m.link_wrenches(0.0, &[s], &boxed(half), &mut out).unwrap();
    out[0]
}

fn reg(v: f64) -> f64 {
    v / (v * v + LAW.regularisation_speed_m_s.powi(2)).sqrt()
}

/// The hand-integrated drag of a box moving along +x at speed v, centre depth d.
fn analytic_x(half: [f64; 3], d: f64, v: f64) -> f64 {
    let [a, b, c] = half.map(|h| 2.0 * h);
    let (par0, _) = LAW.stresses(0.0);
    let (_, perp90) = LAW.stresses(1.0);
    -d * reg(v) * (b * c * perp90 + 2.0 * (a * b + a * c) * par0)
}

#[test]
fn translating_box_matches_the_hand_integral_and_scales_with_depth_area_and_not_speed() {
    let half = [0.025, 0.0125, 0.02];
    let at = |d: f64, v: f64, scale: f64, element: f64| {
        let h = half.map(|x| x * scale);
        wrench(
            h,
            state(
                Vector::new(0.3, -0.1, -d),
                Vector::X * v,
                Vector::ZERO,
                Rotation::IDENTITY,
            ),
            element,
        )
    };
    for element in [0.005, 0.02, 1.0] {
        let w = at(0.05, 0.1, 1.0, element);
        let exact = analytic_x(half, 0.05, 0.1);
        assert!(
            (w.force.x - exact).abs() < 1e-9 * exact.abs(),
            "h {element}: {} vs {exact}",
            w.force.x
        );
        assert!(w.force.y.abs() < 1e-9 * exact.abs() && w.force.z.abs() < 1e-9 * exact.abs());
    }
    let base = at(0.05, 0.1, 1.0, 0.01).force.x;
    // ∝ depth (the box stays buried: top at 0.03 − 0.02 = 0.01 m below the surface)
    let shallow = at(0.03, 0.1, 1.0, 0.01).force.x;
    assert!(
        (shallow / base - 0.6).abs() < 1e-9,
        "depth ratio {}",
        shallow / base
    );
    // ∝ area: every length doubled, same centre depth → every face area ×4
    let big = at(0.05, 0.1, 2.0, 0.01).force.x;
    assert!((big / base - 4.0).abs() < 1e-9, "area ratio {}", big / base);
    // speed: 0.01 … 1 m/s differ only by the regularisation, s(0.01)/s(1) = 0.99504
    let slow = at(0.05, 0.01, 1.0, 0.01).force.x;
    let fast = at(0.05, 1.0, 1.0, 0.01).force.x;
    assert!((slow / fast - reg(0.01) / reg(1.0)).abs() < 1e-12);
    assert!(
        (slow / fast - 1.0).abs() < 5e-3,
        "slow regime: {}",
        slow / fast
    );
    // above the surface: nothing; straddling it: less than buried, more than nothing
    assert_eq!(at(-0.03, 0.1, 1.0, 0.01).force, Vector::ZERO);
    let straddle = at(0.01, 0.1, 1.0, 0.005).force.x;
    assert!(straddle < 0.0 && straddle > at(0.02, 0.1, 1.0, 0.005).force.x);
}

/// Newton's laws on the element sums: the link wrench is Σ f and Σ (p − com) × f over the
/// elements, each f the law's traction times the area at the element's material velocity, for
/// a link rotating and translating in an arbitrary pose; the medium keeps no momentum.
#[test]
fn link_wrench_is_the_sum_of_element_forces_and_torques() {
    let half = [0.025, 0.0125, 0.02];
    let rot = Rotation::from_axis_angle(Vector::new(0.3, -0.5, 1.0).normalize(), 0.8);
    let s = state(
        Vector::new(0.1, 0.2, -0.04),
        Vector::new(0.07, -0.12, 0.03),
        Vector::new(0.5, -1.0, 4.0),
        rot,
    );
    let w = wrench(half, s, 0.01);
    let (mut f, mut t) = (Vector::ZERO, Vector::ZERO);
    for e in link_elements(&boxed(half)[0], 0.01) {
        let p = s.pose.transform_point(e.centroid);
        let fe = e.area * LAW.traction(s.pose.rotation * e.normal, s.point_velocity(p), -p.z);
        f += fe;
        t += (p - s.com).cross(fe);
    }
    assert!(
        (w.force - f).length() < 1e-12 * f.length(),
        "{:?} vs {f:?}",
        w.force
    );
    assert!(
        (w.torque - t).length() < 1e-12 * t.length(),
        "{:?} vs {t:?}",
        w.torque
    );
    // dissipative for positive coefficients: the wrench's power on the link is negative
    assert!(w.force.dot(s.linvel) + w.torque.dot(s.angvel) < 0.0);
    assert_eq!(
        RftMedium::new(LAW, 0.0, 0.01).unwrap().momentum(),
        Vector::ZERO
    );
}

/// A box spinning in place about its vertical axis: no net horizontal force (its faces pair
/// up by symmetry; round-off only), a torque against the spin.
#[test]
fn spinning_box_feels_a_torque_against_the_spin_and_no_net_force() {
    let w = wrench(
        [0.025, 0.0125, 0.02],
        state(
            Vector::new(0.0, 0.0, -0.05),
            Vector::ZERO,
            Vector::Z * 3.0,
            Rotation::IDENTITY,
        ),
        0.01,
    );
    assert!(w.torque.z < 0.0, "{:?}", w.torque);
    assert!(
        w.force.length() < 1e-9 * w.torque.z.abs() / 0.025,
        "{:?}",
        w.force
    );
}

fn scene(medium: &str) -> String {
    format!(
        "[robot]\nurdf = \"builtin:sandfish7\"\n[controller]\nkind = \"wave\"\nfrequency_hz = 1.0\n\
         joint_amplitude_rad = 0.5\n[medium]\nkind = \"rft\"\n{medium}\n[time]\nduration_s = 0.01\n\
         dt_s = 2e-5\n"
    )
}

/// Scene fields are checked by name; the coefficient file's problems name the file and field.
#[test]
fn rft_scene_fields_and_coefficient_file_are_validated_by_name() {
    let err = |m: &str| match LoadedScene::from_str(&scene(m), "t", None, &[]) {
        Ok(_) => panic!("accepted: {m}"),
        Err(e) => e.to_string(),
    };
    assert!(err("").contains("coefficients"));
    assert!(
        err("coefficients = \"c.toml\"\nelement_size_m = 0").contains("medium.element_size_m = 0")
    );
    assert!(err("coefficients = \"c.toml\"\nsurface_height_m = inf")
        .contains("medium.surface_height_m"));
    assert!(err("coefficients = \"c.toml\"\nfriction = 1").contains("friction"));
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(
        dir.path().join("c.toml"),
        "[law]\nc_s_n_m3 = 1e4\nc_f_n_m3 = 5e3\ngamma0 = -2\nregularisation_speed_m_s = 1e-3\n",
    )
    .unwrap();
    let l = LoadedScene::from_str(
        &scene("coefficients = \"c.toml\""),
        "t",
        Some(dir.path().into()),
        &[],
    )
    .unwrap();
    let e = sandswim::setup::build(&l)
        .err()
        .expect("bad gamma0 accepted")
        .to_string();
    assert!(e.contains("c.toml") && e.contains("law.gamma0 = -2"), "{e}");
    // the shipped paper scene builds, with the robot's root 5 cm below the surface
    let paper =
        LoadedScene::from_file(std::path::Path::new("configs/paper-rft.toml"), &[]).unwrap();
    let s = sandswim::setup::build(&paper).unwrap();
    assert_eq!(s.sim.medium().kind(), "rft");
    let z = s.sim.links()[0].pose.translation.z;
    assert!((z + 0.05).abs() < 0.02, "root link at z = {z}");
}

/// Shielding: two half-length boxes flush end to end are, to the grains, one box — their
/// touching end faces feel nothing — so in translation along or across the axis they get
/// exactly the single box's force (the centroid rule is exact for each face; round-off only).
/// Without shielding the hidden faces would count: an axial drag larger by two head-on faces.
#[test]
fn touching_faces_are_shielded_so_two_flush_halves_drag_like_one_box() {
    let half = [0.0125, 0.0125, 0.02];
    let one = |c: Vector, h: [f64; 3]| LinkShapes {
        name: "b".into(),
        shapes: vec![(
            Pose::translation(c.x, c.y, c.z),
            SharedShape::cuboid(h[0], h[1], h[2]),
        )],
    };
    for v in [
        Vector::X * 0.1,
        Vector::Y * 0.1,
        Vector::new(0.06, -0.08, 0.0),
    ] {
        let at = |x: f64| {
            state(
                Vector::new(x, 0.0, -0.05),
                v,
                Vector::ZERO,
                Rotation::IDENTITY,
            )
        };
        let pair_force = |gap: f64| {
            let mut m = RftMedium::with_shield_gap(LAW, 0.0, 0.01, gap).unwrap();
            let mut out = [Wrench::ZERO; 2];
            let shapes = [one(Vector::ZERO, half), one(Vector::ZERO, half)];
            m.link_wrenches(0.0, &[at(-0.0125), at(0.0125)], &shapes, &mut out)
                .unwrap();
            out[0].force + out[1].force
        };
        let whole = wrench([0.025, 0.0125, 0.02], at(0.0), 0.01).force;
        let shielded = pair_force(0.006);
        assert!(
            (shielded - whole).length() < 1e-9 * whole.length(),
            "v {v:?}: {shielded:?} vs {whole:?}"
        );
        if v.x != 0.0 {
            let exposed = pair_force(0.0);
            assert!(
                exposed.x < whole.x * 1.05,
                "v {v:?}: no shielding {exposed:?} vs {whole:?}"
            );
        }
    }
}

/// The committed coefficients (fitted with C_S < 0, see docs/rft.md) still describe a passive
/// medium: over all directions of motion relative to an element, the traction never does
/// positive work (F·v ≤ 0), i.e. σ∥ ≥ 0 and σ⊥ ≥ 0 for ψ in 0 … 90°.
#[test]
fn committed_coefficients_are_dissipative() {
    let f = sandswim::medium::rft::CoefficientFile::load(std::path::Path::new(
        "configs/rft-plastic6mm.toml",
    ))
    .unwrap();
    for k in 0..=900 {
        let s = (k as f64 * 0.1).to_radians().sin();
        let (par, perp) = f.law.area().unwrap().stresses(s);
        assert!(
            par >= 0.0 && perp >= 0.0,
            "ψ = {}°: σ∥ {par}, σ⊥ {perp}",
            k as f64 * 0.1
        );
    }
}
