//! Helpers of the URDF loader: collision geometry (primitives and STL meshes) and turning
//! `urdf-rs` parse failures into messages that name the file and the element.

use super::mesh::{candidates, read_stl};
use super::model::Geometry;
use super::urdf::Ctx;
use crate::error::{Error, Result};
use crate::math::Vector;
use std::collections::HashSet;

/// The joint types `urdf-rs` can parse (sandswim accepts the first four).
const URDF_JOINT_TYPES: [&str; 7] = [
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
];

/// Validated collision geometry of link `link`.
pub(crate) fn geometry(ctx: &mut Ctx, link: &str, g: &urdf_rs::Geometry) -> Result<Geometry> {
    use urdf_rs::Geometry as G;
    let positive = |what: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(ctx.bad(format!(
                "link '{link}': <collision> {what}=\"{v}\" must be a finite number > 0"
            )))
        }
    };
    Ok(match g {
        G::Box { size } => Geometry::Box {
            size: Vector::new(
                positive("box size x", size[0])?,
                positive("box size y", size[1])?,
                positive("box size z", size[2])?,
            ),
        },
        G::Cylinder { radius, length } => Geometry::Cylinder {
            radius: positive("cylinder radius", *radius)?,
            length: positive("cylinder length", *length)?,
        },
        G::Sphere { radius } => Geometry::Sphere {
            radius: positive("sphere radius", *radius)?,
        },
        G::Capsule { radius, length } => Geometry::Capsule {
            radius: positive("capsule radius", *radius)?,
            length: positive("capsule length", *length)?,
        },
        G::Mesh { filename, scale } => mesh(ctx, link, filename, scale.map(|s| s.0))?,
    })
}

fn mesh(ctx: &mut Ctx, link: &str, filename: &str, scale: Option<[f64; 3]>) -> Result<Geometry> {
    let scale = scale.unwrap_or([1.0; 3]);
    if !scale.iter().all(|s| s.is_finite() && *s != 0.0) {
        return Err(ctx.bad(format!(
            "link '{link}': mesh '{filename}': scale=\"{} {} {}\" must be three finite non-zero numbers",
            scale[0], scale[1], scale[2]
        )));
    }
    let tried = candidates(filename, &ctx.dir);
    let Some(path) = tried.iter().find(|p| p.is_file()).cloned() else {
        let list: Vec<String> = tried.iter().map(|p| p.display().to_string()).collect();
        return Err(ctx.bad(format!(
            "link '{link}': collision mesh '{filename}' not found (tried: {})",
            if list.is_empty() {
                "no candidate: package not found".to_string()
            } else {
                list.join(", ")
            }
        )));
    };
    let is_stl = path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("stl"));
    if !is_stl {
        return Err(ctx.bad(format!(
            "link '{link}': collision mesh '{}' is not an STL file; only STL collision meshes are \
             supported (convert it, or use a box, cylinder, sphere or capsule)",
            path.display()
        )));
    }
    let bytes = std::fs::read(&path).map_err(|e| {
        ctx.bad(format!(
            "link '{link}': cannot read collision mesh '{}': {e}",
            path.display()
        ))
    })?;
    let raw = read_stl(&bytes).map_err(|e| {
        ctx.bad(format!(
            "link '{link}': collision mesh '{}': {e}",
            path.display()
        ))
    })?;
    let s = Vector::from_array(scale);
    let mut seen = HashSet::new();
    let points: Vec<Vector> = raw
        .into_iter()
        .map(|p| p * s)
        .filter(|p| seen.insert([p.x.to_bits(), p.y.to_bits(), p.z.to_bits()]))
        .collect();
    if !has_volume(&points) {
        return Err(ctx.bad(format!(
            "link '{link}': collision mesh '{}' is flat or degenerate: its convex hull has no volume",
            path.display()
        )));
    }
    ctx.notes.push(format!(
        "link '{link}': mesh '{}' used as its convex hull ({} vertices)",
        path.display(),
        points.len()
    ));
    Ok(Geometry::ConvexMesh { points, file: path })
}

/// Whether the points span a volume (four points not in one plane), relative to their size.
fn has_volume(points: &[Vector]) -> bool {
    let Some(&p0) = points.first() else {
        return false;
    };
    let far = |f: &dyn Fn(&Vector) -> f64| {
        points
            .iter()
            .copied()
            .max_by(|a, b| f(a).total_cmp(&f(b)))
            .unwrap_or(p0)
    };
    let p1 = far(&|p| (*p - p0).length());
    let size = (p1 - p0).length();
    if size <= 0.0 || size.is_nan() {
        return false;
    }
    let d = (p1 - p0) / size;
    let p2 = far(&|p| (*p - p0).cross(d).length());
    let n = (p2 - p0).cross(d);
    if n.length() <= 1e-9 * size {
        return false;
    }
    let n = n.normalize();
    let p3 = far(&|p| (*p - p0).dot(n).abs());
    (p3 - p0).dot(n).abs() > 1e-9 * size
}

/// Rewraps an `urdf-rs` failure; an unknown joint type is named with its joint.
pub(crate) fn parse_error(file: &str, xml: &str, e: &urdf_rs::UrdfError) -> Error {
    let mut rest = xml;
    while let Some(i) = rest.find("<joint") {
        let after = &rest[i + 6..];
        rest = after;
        if !after.starts_with(|c: char| c.is_whitespace()) {
            continue;
        }
        let tag = &after[..after.find('>').unwrap_or(after.len())];
        if let Some(ty) = attribute(tag, "type") {
            if !URDF_JOINT_TYPES.contains(&ty) {
                let name = attribute(tag, "name").unwrap_or("?");
                return Error::input(format!(
                    "{file}: joint '{name}': unknown joint type '{ty}'; valid types are \
                     revolute, continuous, prismatic and fixed"
                ));
            }
        }
    }
    Error::input(format!(
        "{file}: not a valid URDF: {e} (expected <robot name=\"…\"> with <link> and <joint> \
         elements, see http://wiki.ros.org/urdf/XML)"
    ))
}

/// The value of `key="…"` (or `key='…'`) inside the text of one XML start tag.
fn attribute<'a>(tag: &'a str, key: &str) -> Option<&'a str> {
    let mut from = 0;
    while let Some(k) = tag[from..].find(key) {
        let start = from + k;
        from = start + key.len();
        if !tag[..start].ends_with(|c: char| c.is_whitespace()) {
            continue;
        }
        let rest = tag[from..].trim_start();
        let Some(rest) = rest.strip_prefix('=') else {
            continue;
        };
        let rest = rest.trim_start();
        let quote = rest.chars().next()?;
        if quote != '"' && quote != '\'' {
            continue;
        }
        let value = &rest[1..];
        return value.find(quote).map(|end| &value[..end]);
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attributes_of_a_tag() {
        let tag = r#" name="j1" type = 'foo' xtype="bar""#;
        assert_eq!(attribute(tag, "name"), Some("j1"));
        assert_eq!(attribute(tag, "type"), Some("foo"));
        assert_eq!(attribute(tag, "missing"), None);
    }

    #[test]
    fn volume_test() {
        let flat = [
            Vector::ZERO,
            Vector::X,
            Vector::Y,
            Vector::new(1.0, 1.0, 0.0),
        ];
        assert!(!has_volume(&flat));
        let tet = [Vector::ZERO, Vector::X, Vector::Y, Vector::Z];
        assert!(has_volume(&tet));
    }
}
