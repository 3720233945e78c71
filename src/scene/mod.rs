//! Scenes: loading a TOML file (or the built-in default), `--set` overrides, path resolution
//! and validation with errors that name the file and the field.

// The built-in files sit below the scene (the DEM's bed loading reads them too); re-exported
// here where scenes name them.
pub use crate::builtin;
pub mod overrides;
pub mod schema;
pub mod time_step;
mod validate;

pub use time_step::TimeStep;

pub use schema::*;

use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// A parsed, validated scene with what is needed to resolve its relative paths.
#[derive(Clone, Debug)]
pub struct LoadedScene {
    pub scene: Scene,
    /// Where it came from: a file path, or `builtin:default`.
    pub source: String,
    /// Directory relative paths resolve against (None for the built-in scene).
    pub base_dir: Option<PathBuf>,
    /// The scene text as read, before overrides (for the summary's hash).
    pub text: String,
    /// The overrides applied, in order.
    pub overrides: Vec<String>,
}

impl LoadedScene {
    /// Loads a scene file and applies `--set key.path=value` overrides.
    pub fn from_file(path: &Path, overrides: &[String]) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let base = path
            .parent()
            .map(|p| {
                if p.as_os_str().is_empty() {
                    PathBuf::from(".")
                } else {
                    p.to_path_buf()
                }
            })
            .unwrap_or_else(|| PathBuf::from("."));
        Self::from_str(&text, &path.display().to_string(), Some(base), overrides)
    }

    /// The built-in default scene (configs/default.toml compiled into the binary).
    pub fn builtin_default(overrides: &[String]) -> Result<Self> {
        Self::from_str(builtin::DEFAULT_SCENE, "builtin:default", None, overrides)
    }

    /// Parses scene text. `source` names it in error messages.
    pub fn from_str(
        text: &str,
        source: &str,
        base_dir: Option<PathBuf>,
        overrides: &[String],
    ) -> Result<Self> {
        let scene: Scene = if overrides.is_empty() {
            toml::from_str(text).map_err(|e| Error::input(format!("scene {source}: {e}")))?
        } else {
            let mut table: toml::Table =
                toml::from_str(text).map_err(|e| Error::input(format!("scene {source}: {e}")))?;
            for o in overrides {
                overrides::apply(&mut table, o)?;
            }
            Scene::deserialize_table(table)
                .map_err(|e| Error::input(format!("scene {source} (after --set): {e}")))?
        };
        validate::validate(&scene, source)?;
        Ok(LoadedScene {
            scene,
            source: source.to_string(),
            base_dir,
            text: text.to_string(),
            overrides: overrides.to_vec(),
        })
    }

    /// Resolves a path given in the scene against the scene's directory.
    pub fn resolve(&self, p: &str) -> PathBuf {
        let path = PathBuf::from(p);
        match (&self.base_dir, path.is_absolute()) {
            (Some(base), false) => base.join(path),
            _ => path,
        }
    }

    /// A name for outputs: the scene's `name`, else the file stem.
    pub fn name(&self) -> String {
        if let Some(n) = &self.scene.name {
            return n.clone();
        }
        Path::new(&self.source)
            .file_stem()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "scene".into())
    }

    /// FNV-1a hash of the scene text and overrides, hex: identifies what was run.
    pub fn hash(&self) -> String {
        let mut h: u64 = 0xcbf29ce484222325;
        for b in self
            .text
            .bytes()
            .chain(self.overrides.iter().flat_map(|o| o.bytes().chain([0u8])))
        {
            h ^= b as u64;
            h = h.wrapping_mul(0x100000001b3);
        }
        format!("{h:016x}")
    }
}

impl Scene {
    fn deserialize_table(table: toml::Table) -> std::result::Result<Scene, toml::de::Error> {
        toml::Value::Table(table).try_into()
    }
}
