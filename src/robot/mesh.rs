//! Collision meshes: resolving URDF mesh file names (`package://`, `file://`, relative) and a
//! small STL reader (ASCII and binary). Only vertices are kept: sandswim uses a mesh's convex hull.

use crate::math::Vector;
use std::path::{Path, PathBuf};

/// The candidate files a URDF `<mesh filename>` may mean, in search order.
///
/// * `package://pkg/rest`: for each ancestor `A` of the URDF's directory (nearest first): `A/rest`
///   when `A` is named `pkg` or holds a `package.xml` whose `<name>` is `pkg`, and `A/pkg/rest`;
///   then `E/pkg/rest` (and `E/rest` if `E` is named `pkg`) for each entry `E` of
///   `ROS_PACKAGE_PATH`.
/// * `file:///abs/path`: the path with the prefix stripped.
/// * anything else: relative to the URDF's directory (absolute paths are kept).
pub fn candidates(filename: &str, urdf_dir: &Path) -> Vec<PathBuf> {
    if let Some(rest) = filename.strip_prefix("package://") {
        let (pkg, rel) = rest.split_once('/').unwrap_or((rest, ""));
        let mut out = Vec::new();
        for dir in urdf_dir.ancestors() {
            let named = dir.file_name().is_some_and(|n| n == pkg);
            if named || package_xml_names(dir, pkg) {
                out.push(dir.join(rel));
            }
            let sub = dir.join(pkg);
            if sub.is_dir() {
                out.push(sub.join(rel));
            }
        }
        if let Some(paths) = std::env::var_os("ROS_PACKAGE_PATH") {
            for entry in std::env::split_paths(&paths) {
                if entry.file_name().is_some_and(|n| n == pkg) {
                    out.push(entry.join(rel));
                }
                out.push(entry.join(pkg).join(rel));
            }
        }
        out.dedup();
        out
    } else {
        let path = filename.strip_prefix("file://").unwrap_or(filename);
        vec![urdf_dir.join(path)]
    }
}

/// Whether `dir/package.xml` exists and declares `<name>pkg</name>`.
fn package_xml_names(dir: &Path, pkg: &str) -> bool {
    let Ok(text) = std::fs::read_to_string(dir.join("package.xml")) else {
        return false;
    };
    let Some(start) = text.find("<name>") else {
        return false;
    };
    let rest = &text[start + 6..];
    rest.find("</name>")
        .is_some_and(|end| rest[..end].trim() == pkg)
}

/// Reads the vertices of an STL file (ASCII or binary). Errors are plain descriptions; the
/// caller adds the file, link and path.
pub fn read_stl(bytes: &[u8]) -> std::result::Result<Vec<Vector>, String> {
    let binary_len = |n: usize| n.checked_mul(50).and_then(|v| v.checked_add(84));
    let is_binary = bytes.len() >= 84 && {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        binary_len(n) == Some(bytes.len())
    };
    let points = if is_binary {
        read_binary(bytes)
    } else if bytes.trim_ascii_start().starts_with(b"solid") {
        read_ascii(bytes)?
    } else {
        return Err(
            "not an STL file (neither ASCII 'solid …' nor a binary STL whose size \
                    matches its triangle count)"
                .into(),
        );
    };
    if points.is_empty() {
        return Err("the STL file has no triangles".into());
    }
    if let Some(p) = points.iter().find(|p| !p.is_finite()) {
        return Err(format!("the STL file has a non-finite vertex ({p})"));
    }
    Ok(points)
}

fn read_binary(bytes: &[u8]) -> Vec<Vector> {
    let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]);
    let mut out = Vec::new();
    for t in 0..(bytes.len() - 84) / 50 {
        let base = 84 + 50 * t;
        for v in 0..3 {
            let o = base + 12 + 12 * v;
            out.push(Vector::new(f(o) as f64, f(o + 4) as f64, f(o + 8) as f64));
        }
    }
    out
}

fn read_ascii(bytes: &[u8]) -> std::result::Result<Vec<Vector>, String> {
    let text = std::str::from_utf8(bytes).map_err(|_| "ASCII STL is not valid UTF-8")?;
    let mut out = Vec::new();
    for (lineno, line) in text.lines().enumerate() {
        let mut words = line.split_whitespace();
        if words.next() != Some("vertex") {
            continue;
        }
        let coords: Vec<f64> = words.filter_map(|w| w.parse().ok()).collect();
        if coords.len() != 3 {
            return Err(format!(
                "line {}: a vertex needs three numbers: '{}'",
                lineno + 1,
                line.trim()
            ));
        }
        out.push(Vector::new(coords[0], coords[1], coords[2]));
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn binary_and_ascii_agree() {
        let tri = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.5]];
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&1u32.to_le_bytes());
        bin.extend_from_slice(&[0u8; 12]);
        for v in tri {
            for c in v {
                bin.extend_from_slice(&c.to_le_bytes());
            }
        }
        bin.extend_from_slice(&[0u8; 2]);
        let ascii = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n\
                     vertex 0 1 0.5\nendloop\nendfacet\nendsolid t\n";
        let a = read_stl(ascii.as_bytes()).unwrap();
        let b = read_stl(&bin).unwrap();
        assert_eq!(a, b);
        assert_eq!(a[2], Vector::new(0.0, 1.0, 0.5));
        assert!(read_stl(b"garbage").is_err());
        assert!(read_stl(b"solid x\nvertex 1 2\n").is_err());
    }

    #[test]
    fn relative_and_file_urls() {
        let dir = Path::new("/a/b");
        assert_eq!(
            candidates("m/x.stl", dir),
            vec![PathBuf::from("/a/b/m/x.stl")]
        );
        assert_eq!(
            candidates("file:///m/x.stl", dir),
            vec![PathBuf::from("/m/x.stl")]
        );
    }
}
