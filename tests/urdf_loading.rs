//! URDF loader: the shipped robots, fixed-joint merging, RPY convention, and bad input.

use sandswim::robot::describe::describe;
use sandswim::robot::urdf::{load, load_str, rpy_rotation};
use sandswim::robot::{Geometry, JointKind, RobotModel};
use sandswim::Error;
use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

type V = sandswim::math::Vector;

fn robot_file(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("robots")
        .join(name)
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

fn check_chain(m: &RobotModel, n: usize) {
    assert_eq!(m.links.len(), n);
    assert_eq!(m.joints.len(), n - 1);
    for (k, j) in m.joints.iter().enumerate() {
        assert_eq!(j.child, k + 1);
        assert!(j.parent < j.child);
        assert_eq!(j.kind, JointKind::Revolute);
        assert_eq!(j.limits, Some((-1.57, 1.57)));
        assert_eq!((j.effort, j.velocity), (2.4, 6.2));
        assert!((j.axis - V::Z).length() < 1e-15);
    }
    assert!(close(m.total_mass(), 0.7, 1e-9), "mass {}", m.total_mass());
    assert!(
        close(m.body_length(), 0.35, 1e-9),
        "length {}",
        m.body_length()
    );
    // The robot heads +x: the head (root) is the frontmost link.
    let poses = m.link_poses_at_zero();
    assert!(poses
        .windows(2)
        .all(|p| p[1].translation.x < p[0].translation.x));
}

#[test]
fn sandfish7_loads() {
    let m = load(&robot_file("sandfish7.urdf")).unwrap();
    assert_eq!(m.name, "sandfish7");
    check_chain(&m, 7);
    let l = &m.links[3];
    assert!(close(
        l.inertia.x_axis.x,
        0.1 / 12.0 * (0.025f64.powi(2) + 0.04f64.powi(2)),
        1e-15
    ));
    assert!(close(
        l.inertia.z_axis.z,
        0.1 / 12.0 * (0.05f64.powi(2) + 0.025f64.powi(2)),
        1e-15
    ));
    let text = describe(&m);
    assert!(text.contains("7 links, 6 revolute joints"), "{text}");
    assert!(text.contains("total mass 0.7000 kg"), "{text}");
    assert!(text.contains("body length 0.3500 m"), "{text}");
}

#[test]
fn variants_load() {
    let thin = load(&robot_file("sandfish13_thin.urdf")).unwrap();
    check_chain(&thin, 13);
    let wedge = load(&robot_file("sandfish7_wedge.urdf")).unwrap();
    check_chain(&wedge, 7);
    assert!(matches!(
        wedge.links[0].shapes[0].geometry,
        Geometry::ConvexMesh { .. }
    ));
    assert!(wedge
        .notes
        .iter()
        .any(|n| n.contains("seg0") && n.contains("convex hull")));
    assert!(describe(&wedge).contains("convex hull"));
}

const MERGE: &str = r#"<robot name="m">
  <link name="base_footprint"/>
  <link name="base_link">
    <inertial><mass value="2"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/></inertial>
    <collision><geometry><box size="0.2 0.1 0.1"/></geometry></collision>
    <visual><geometry><mesh filename="does/not/exist.dae"/></geometry></visual>
  </link>
  <link name="sensor">
    <inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/></inertial>
    <collision><geometry><sphere radius="0.05"/></geometry></collision>
  </link>
  <link name="arm">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.002"/></inertial>
  </link>
  <joint name="f0" type="fixed"><parent link="base_footprint"/><child link="base_link"/>
    <origin xyz="0 0 0.1"/></joint>
  <joint name="f1" type="fixed"><parent link="base_link"/><child link="sensor"/>
    <origin xyz="0.5 0 0" rpy="0 0 1.5707963267948966"/></joint>
  <joint name="arm_joint" type="continuous"><parent link="sensor"/><child link="arm"/>
    <origin xyz="0.1 0 0"/><axis xyz="0 0 2"/><limit effort="1" velocity="2"/></joint>
</robot>"#;

#[test]
fn fixed_joints_merge_with_parallel_axis() {
    let m = load_str(MERGE, Path::new("merge.urdf")).unwrap();
    assert_eq!(m.links.len(), 2);
    let base = &m.links[0];
    // The massless root merged away: the body is base_link, in base_link's frame.
    assert_eq!(base.name, "base_link");
    assert_eq!(
        base.merged,
        vec!["base_footprint".to_string(), "sensor".to_string()]
    );
    assert!(close(m.total_mass(), 3.5, 1e-12));
    assert!(close(base.mass, 3.0, 1e-12));
    // Hand computation: com = (2·0 + 1·0.5)/3 along x; the sensor is yawed 90° (its x and y
    // moments swap); parallel-axis terms m·d² on y and z.
    assert!((base.com - V::new(0.5 / 3.0, 0.0, 0.0)).length() < 1e-12);
    let (d_base, d_sensor) = (0.5 / 3.0, 0.5 - 0.5 / 3.0);
    let pa = 2.0 * d_base * d_base + 1.0 * d_sensor * d_sensor;
    let i = base.inertia;
    assert!(close(i.x_axis.x, 0.1 + 0.02, 1e-12));
    assert!(close(i.y_axis.y, 0.2 + 0.01 + pa, 1e-12));
    assert!(close(i.z_axis.z, 0.3 + 0.03 + pa, 1e-12));
    assert!(close(i.y_axis.x, 0.0, 1e-12) && close(i.z_axis.y, 0.0, 1e-12));
    // Shapes moved with their link: the sphere sits at the sensor.
    assert_eq!(base.shapes.len(), 2);
    assert!((base.shapes[1].pose.translation - V::new(0.5, 0.0, 0.0)).length() < 1e-12);
    // The joint below the merged sensor is composed: 0.1 along the sensor's x = base y.
    let j = &m.joints[0];
    assert_eq!((j.parent, j.child, j.kind), (0, 1, JointKind::Continuous));
    assert!((j.origin.translation - V::new(0.5, 0.1, 0.0)).length() < 1e-12);
    assert!((j.origin.rotation * V::X - V::Y).length() < 1e-12);
    assert!((j.axis - V::Z).length() < 1e-15, "axis normalised");
    assert_eq!(j.limits, None);
    assert!(m.notes.iter().any(|n| n.contains("base_footprint")));
    assert!(m
        .notes
        .iter()
        .any(|n| n.contains("sensor") && n.contains("merged")));
    // Whole-robot COM at q = 0 is conserved: (2·0 + 1·0.5 + 0.5·0.5)/3.5 along x, 0.5·0.2/3.5 in y
    // (the arm com is 0.1 along the arm's x = base y, from the joint at (0.5, 0.1)).
    let poses = m.link_poses_at_zero();
    let com: V = m
        .links
        .iter()
        .zip(&poses)
        .map(|(l, p)| p.transform_point(l.com) * l.mass)
        .sum::<V>()
        / m.total_mass();
    assert!((com - V::new((0.5 + 0.5 * 0.5) / 3.5, 0.5 * 0.2 / 3.5, 0.0)).length() < 1e-12);
}

#[test]
fn rpy_is_fixed_axis_zyx() {
    // R = Rz(yaw)·Ry(pitch)·Rx(roll); roll = yaw = 90° maps x→y, y→z, z→x.
    let r = rpy_rotation(FRAC_PI_2, 0.0, FRAC_PI_2);
    assert!((r * V::X - V::Y).length() < 1e-12);
    assert!((r * V::Y - V::Z).length() < 1e-12);
    assert!((r * V::Z - V::X).length() < 1e-12);
    let xml = two_links(
        r#"<joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
           <origin rpy="1.5707963267948966 0 1.5707963267948966"/>
           <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
    );
    let m = load_str(&xml, Path::new("rpy.urdf")).unwrap();
    assert!((m.joints[0].origin.rotation * V::Y - V::Z).length() < 1e-12);
}

#[test]
fn mesh_relative_path_and_scale() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::create_dir(dir.path().join("m")).unwrap();
    let stl = "solid t\n facet normal 0 0 0\n outer loop\n vertex 0 0 0\n vertex 1 0 0\n vertex 0 1 0\n \
               endloop\n endfacet\n facet normal 0 0 0\n outer loop\n vertex 0 0 0\n vertex 0 1 0\n \
               vertex 0 0 1\n endloop\n endfacet\nendsolid t\n";
    std::fs::write(dir.path().join("m/tet.stl"), stl).unwrap();
    let xml = LINK_A.replace(
        "<link name=\"a\">",
        "<link name=\"a\"><collision><geometry><mesh filename=\"m/tet.stl\" scale=\"0.1 0.2 0.3\"/></geometry></collision>",
    );
    let xml = format!("<robot name=\"r\">{xml}</robot>");
    let path = dir.path().join("r.urdf");
    std::fs::write(&path, &xml).unwrap();
    let m = load(&path).unwrap();
    let Geometry::ConvexMesh { points, .. } = &m.links[0].shapes[0].geometry else {
        panic!("not a mesh")
    };
    assert_eq!(points.len(), 4);
    assert!(points.contains(&V::new(0.0, 0.0, 0.3)));
    assert!(close(m.body_length(), 0.1, 1e-12));
}

// ---------------------------------------------------------------------------------------------
// Bad input: each gives Error::Input naming the file and the offending element.

const LINK_A: &str = r#"<link name="a"><inertial><mass value="1"/>
  <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#;
const LINK_B: &str = r#"<link name="b"><inertial><mass value="1"/>
  <inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial></link>"#;
const REV: &str = r#"<joint name="j1" type="revolute"><parent link="a"/><child link="b"/>
  <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#;

fn two_links(joint: &str) -> String {
    format!("<robot name=\"r\">{LINK_A}{LINK_B}{joint}</robot>")
}

fn expect_input(xml: &str, needles: &[&str]) {
    match load_str(xml, Path::new("bad.urdf")) {
        Err(Error::Input(msg)) => {
            assert!(msg.starts_with("bad.urdf: "), "{msg}");
            for n in needles {
                assert!(msg.contains(n), "message lacks {n:?}: {msg}");
            }
        }
        Err(e) => panic!("wrong error kind: {e}"),
        Ok(_) => panic!("accepted: {xml}"),
    }
}

#[test]
fn good_two_links_loads() {
    let m = load_str(&two_links(REV), Path::new("ok.urdf")).unwrap();
    assert_eq!(m.links.len(), 2);
}

#[test]
fn bad_topology() {
    expect_input(
        &two_links(&REV.replace("link=\"b\"", "link=\"ghost\"")),
        &["'j1'", "'ghost'"],
    );
    expect_input(
        &two_links(&REV.replace("<parent link=\"a\"", "<parent link=\"nobody\"")),
        &["'j1'", "parent", "'nobody'"],
    );
    // Two roots.
    let c = LINK_B.replace("\"b\"", "\"c\"");
    expect_input(
        &format!("<robot name=\"r\">{LINK_A}{LINK_B}{c}{REV}</robot>"),
        &["root", "'a'", "'c'"],
    );
    // A loop a→b→c→a (no root at all).
    let j = |n: &str, p: &str, ch: &str| {
        REV.replace("j1", n)
            .replace("link=\"a\"", &format!("link=\"{p}\""))
            .replace("<child link=\"b\"", &format!("<child link=\"{ch}\""))
    };
    let body = format!(
        "{LINK_A}{LINK_B}{c}{}{}{}",
        j("j1", "a", "b"),
        j("j2", "b", "c"),
        j("j3", "c", "a")
    );
    expect_input(
        &format!("<robot name=\"r\">{body}</robot>"),
        &["'j3'", "loop"],
    );
    // A link that is child twice.
    let body = format!(
        "{LINK_A}{LINK_B}{c}{}{}{}",
        j("j1", "a", "b"),
        j("j2", "a", "c"),
        j("j3", "b", "c")
    );
    expect_input(
        &format!("<robot name=\"r\">{body}</robot>"),
        &["'j3'", "'c'", "'j2'"],
    );
    // A loop hanging off a proper tree: d→e→d beside the root a.
    let (d, e) = (
        LINK_B.replace("\"b\"", "\"d\""),
        LINK_B.replace("\"b\"", "\"e\""),
    );
    let body = format!(
        "{LINK_A}{LINK_B}{d}{e}{}{}{}",
        j("j1", "a", "b"),
        j("j2", "d", "e"),
        j("j3", "e", "d")
    );
    expect_input(&format!("<robot name=\"r\">{body}</robot>"), &["loop"]);
    // Self-parent.
    expect_input(
        &two_links(&REV.replace("<child link=\"b\"", "<child link=\"a\"")),
        &["'j1'", "own parent"],
    );
    // Duplicates.
    expect_input(
        &format!("<robot name=\"r\">{LINK_A}{LINK_B}{LINK_B}{REV}</robot>"),
        &["link 'b'", "twice"],
    );
    let rev2 = REV.replace("<child link=\"b\"", "<child link=\"c\"");
    expect_input(
        &format!("<robot name=\"r\">{LINK_A}{LINK_B}{c}{REV}{rev2}</robot>"),
        &["joint 'j1'", "twice"],
    );
    expect_input("<robot name=\"r\"></robot>", &["no <link>"]);
}

#[test]
fn bad_joints() {
    expect_input(
        &two_links(&REV.replace("0 0 1", "0 0 0")),
        &["'j1'", "axis"],
    );
    expect_input(
        &two_links(&REV.replace("revolute", "wobbly")),
        &["'j1'", "wobbly", "revolute, continuous"],
    );
    expect_input(
        &two_links(&REV.replace("revolute", "floating")),
        &["'j1'", "unsupported joint type", "fixed"],
    );
    expect_input(
        &two_links(&REV.replace("revolute", "planar")),
        &["'j1'", "unsupported"],
    );
    let no_limit = REV.replace(
        r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
        "",
    );
    expect_input(&two_links(&no_limit), &["'j1'", "<limit>", "continuous"]);
    expect_input(
        &two_links(&no_limit.replace("revolute", "prismatic")),
        &["'j1'", "<limit>"],
    );
    expect_input(
        &two_links(&REV.replace("effort=\"1\"", "effort=\"0\"")),
        &["'j1'", "effort"],
    );
    expect_input(
        &two_links(&REV.replace("velocity=\"1\"", "velocity=\"-2\"")),
        &["'j1'", "velocity"],
    );
    let cont = REV
        .replace("revolute", "continuous")
        .replace("effort=\"1\"", "");
    expect_input(&two_links(&cont), &["'j1'", "effort"]);
    expect_input(
        &two_links(&REV.replace("lower=\"-1\"", "lower=\"2\"")),
        &["'j1'", "lower"],
    );
    expect_input(
        &two_links(&REV.replace("lower=\"-1\"", "lower=\"-inf\"")),
        &["'j1'", "finite"],
    );
    let org = REV.replace("<axis", "<origin xyz=\"0 nan 0\"/><axis");
    expect_input(&two_links(&org), &["'j1'", "non-finite"]);
    let dynm = REV.replace("<axis", "<dynamics damping=\"-1\"/><axis");
    expect_input(&two_links(&dynm), &["'j1'", "damping"]);
    // Limits missing their velocity: urdf-rs rejects it; we rewrap without panicking.
    expect_input(
        &two_links(&REV.replace("velocity=\"1\"", "")),
        &["not a valid URDF"],
    );
    expect_input(
        "<robot name=\"r\"><link name=\"a\"></robot>",
        &["not a valid URDF"],
    );
}

#[test]
fn bad_links() {
    let neg = LINK_B.replace("<mass value=\"1\"/>", "<mass value=\"-1\"/>");
    expect_input(
        &format!("<robot name=\"r\">{LINK_A}{neg}{REV}</robot>"),
        &["link 'b'", "negative"],
    );
    let massless = "<link name=\"b\"/>";
    expect_input(
        &format!("<robot name=\"r\">{LINK_A}{massless}{REV}</robot>"),
        &["link 'b'", "mass"],
    );
    let not_pd = LINK_B.replace("ixx=\"1\"", "ixx=\"-1\"");
    expect_input(
        &format!("<robot name=\"r\">{LINK_A}{not_pd}{REV}</robot>"),
        &["link 'b'", "positive definite", "ixx=-1"],
    );
    let tri = LINK_B.replace("izz=\"1\"", "izz=\"3\"");
    expect_input(
        &format!("<robot name=\"r\">{LINK_A}{tri}{REV}</robot>"),
        &["link 'b'", "triangle", "izz=3"],
    );
    let nan = LINK_B.replace("<mass value=\"1\"/>", "<mass value=\"NaN\"/>");
    expect_input(
        &format!("<robot name=\"r\">{LINK_A}{nan}{REV}</robot>"),
        &["link 'b'", "non-finite"],
    );
    let geom = |g: &str| {
        LINK_B.replace(
            "</link>",
            &format!("<collision><geometry>{g}</geometry></collision></link>"),
        )
    };
    for (g, what) in [
        ("<box size=\"1 0 1\"/>", "box size y"),
        ("<sphere radius=\"-1\"/>", "sphere radius"),
        ("<cylinder radius=\"1\" length=\"inf\"/>", "cylinder length"),
        ("<mesh filename=\"meshes/nope.stl\"/>", "nope.stl"),
        (
            "<mesh filename=\"package://no_such_pkg/nope.stl\"/>",
            "no_such_pkg",
        ),
        ("<mesh filename=\"x.stl\" scale=\"1 0 1\"/>", "scale"),
    ] {
        expect_input(
            &format!("<robot name=\"r\">{LINK_A}{}{REV}</robot>", geom(g)),
            &["link 'b'", what],
        );
    }
}

#[test]
fn missing_mesh_fixture_and_missing_file() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/missing_mesh.urdf");
    match load(&path) {
        Err(Error::Input(msg)) => {
            assert!(
                msg.contains("link 'head'") && msg.contains("no_such_mesh.stl"),
                "{msg}"
            );
            assert!(msg.contains("missing_mesh.urdf"), "{msg}");
        }
        other => panic!("expected an input error, got {other:?}"),
    }
    assert!(matches!(
        load(Path::new("/no/such/robot.urdf")),
        Err(Error::Io { .. })
    ));
}
