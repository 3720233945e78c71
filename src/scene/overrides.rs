//! `--set key.path=value` overrides applied to the scene's TOML table before it is checked.
//! The value is read as a TOML value (number, bool, array, inline table, quoted string); if it
//! is not valid TOML it is taken as a bare string, so `--set robot.urdf=robots/x.urdf` works.

use crate::error::{Error, Result};

/// Applies one `key.path=value` override.
pub fn apply(table: &mut toml::Table, assignment: &str) -> Result<()> {
    let (key, raw) = assignment.split_once('=').ok_or_else(|| {
        Error::input(format!(
            "--set '{assignment}': expected key.path=value, e.g. controller.frequency_hz=2"
        ))
    })?;
    let key = key.trim();
    let parts: Vec<&str> = key.split('.').collect();
    if key.is_empty() || parts.iter().any(|p| p.is_empty()) {
        return Err(Error::input(format!(
            "--set '{assignment}': '{key}' is not a key path (use dots between keys)"
        )));
    }
    let value = parse_value(raw.trim());
    let mut node = table;
    for (depth, part) in parts[..parts.len() - 1].iter().enumerate() {
        let entry = node
            .entry(part.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()));
        node = entry.as_table_mut().ok_or_else(|| {
            Error::input(format!(
                "--set '{assignment}': '{}' is a value, not a table",
                parts[..=depth].join(".")
            ))
        })?;
    }
    node.insert(parts[parts.len() - 1].to_string(), value);
    Ok(())
}

fn parse_value(raw: &str) -> toml::Value {
    let doc = format!("v = {raw}");
    match toml::from_str::<toml::Table>(&doc) {
        Ok(mut t) => t.remove("v").unwrap_or(toml::Value::String(raw.into())),
        Err(_) => toml::Value::String(raw.into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sets_nested_numbers_and_strings() {
        let mut t: toml::Table = toml::from_str("[a]\nb = 1\n").unwrap();
        apply(&mut t, "a.b=2.5").unwrap();
        apply(&mut t, "a.c=robots/x.urdf").unwrap();
        apply(&mut t, "d.e=true").unwrap();
        assert_eq!(t["a"]["b"].as_float(), Some(2.5));
        assert_eq!(t["a"]["c"].as_str(), Some("robots/x.urdf"));
        assert_eq!(t["d"]["e"].as_bool(), Some(true));
    }

    #[test]
    fn rejects_malformed_assignments() {
        let mut t: toml::Table = toml::from_str("a = 1\n").unwrap();
        assert!(apply(&mut t, "novalue").is_err());
        assert!(apply(&mut t, "a.b=1").is_err());
        assert!(apply(&mut t, ".x=1").is_err());
    }
}
