//! The scene's `medium` section for `kind = "dem"` (TOML schema): which bed, how it is
//! replicated, the body–particle friction, the contact law for this run, threads, burial,
//! neighbour-list skin, pair precision and the active region. `build` turns it into the
//! medium.

use super::{ActivityParams, ContactOverrides, PairPrecision, DEFAULT_SKIN};
use crate::medium::grains::{ContactParams, RollingResistance, TangentialHistory};
use serde::{Deserialize, Serialize};

/// A DEM bed of spheres coupled to the robot (`medium::grains::coupling`,
/// `medium::dem::DemMedium`).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemSection {
    /// A bed file, relative to the scene: a saved `.bed`, or a LAMMPS `write_data` file
    /// (`.data`, `.data.gz`; read as periodic in x and y). With `bed_spec` too, it is where
    /// the built bed is kept, and a bed there that does not match the spec is refused.
    #[serde(default)]
    pub bed: Option<String>,
    /// A bed spec (TOML), relative to the scene: built once and cached (at `bed`, else next
    /// to the spec as `<spec stem>.bed`), reused while it matches the spec.
    #[serde(default)]
    pub bed_spec: Option<String>,
    /// Copies of the bed in x and y (periodic sides only), e.g. [5, 2]; or "auto": the
    /// fewest copies that keep the robot's path and lateral envelope
    /// `BED_MARGIN_DIAMETERS` grains from its periodic images (`dem::margins`).
    #[serde(default = "one_by_one")]
    pub bed_replicate: Replicate,
    /// Body–particle friction µ_bp (paper: 0.27); replaces the bed's `contact.mu_bp`.
    #[serde(default = "paper_mu_bp")]
    pub mu_body_particle: f64,
    /// Contact parameters for this run in place of the bed's (k, gn, mu_pp, mu_wall; each
    /// absent field keeps the bed's value), the packing held fixed: for sensitivity
    /// studies without re-pouring (docs/dem.md "Contact parameters for one run").
    #[serde(default)]
    pub contact: ContactOverrides,
    /// A tangential spring with history on the grain contacts (Hertz–Mindlin; see
    /// [`TangentialHistory`]). Absent = the paper's sliding law; `{}` = on with the defaults.
    /// Only `kind = "lammps"` has it (the native DEM keeps no per-contact state).
    #[serde(default)]
    pub tangential_history: Option<TangentialHistory>,
    /// Rolling resistance on the grain contacts ([`RollingResistance`], e.g. `{ mu = 0.1 }`).
    /// Absent = none (the paper's law). Only `kind = "lammps"` has it.
    #[serde(default)]
    pub rolling_resistance: Option<RollingResistance>,
    /// DEM worker threads.
    #[serde(default = "one_thread")]
    pub threads: usize,
    /// Depth of the robot's root frame (its mid-plane) below the bed surface (m).
    #[serde(default = "default_burial")]
    pub burial_depth_m: f64,
    /// Verlet skin as a fraction of the largest grain diameter: the neighbour lists hold
    /// the pairs within it and are rebuilt when a grain has moved half of it. Larger means
    /// rarer rebuilds and longer lists; it changes no physics, only the summation order
    /// (so the last bits). Default 0.1 (LAMMPS's bench value).
    #[serde(default = "default_verlet_skin")]
    pub verlet_skin: f64,
    /// Arithmetic of the grain–grain law: "f64" (default) or "f32" (relative quantities
    /// formed in f64, the law in f32, eight pairs per AVX2 instruction; docs/dem.md "DEM").
    #[serde(default, deserialize_with = "pair_precision")]
    pub pair_precision: PairPrecision,
    /// The active region: particles far from the robot and at rest are frozen (docs/dem.md
    /// "Active region"). Absent = off; `{}` = on with the defaults.
    #[serde(default)]
    pub active_region: Option<ActiveRegionSection>,
}

impl DemSection {
    /// The contact law a run uses, for either grain engine: the bed's `bed_law` with this
    /// section's `contact` overrides and its µ_bp.
    pub fn run_contact(&self, bed_law: ContactParams) -> ContactParams {
        let mut c = bed_law;
        self.contact.apply(&mut c);
        c.mu_bp = self.mu_body_particle;
        c
    }
}

/// Thresholds of the DEM active region; each absent field takes its default
/// (`ActivityParams::for_grain`: wake distance 10 grain diameters, moving when displaced by
/// 0.02 diameters, frozen after 20 ms at rest, updated every 100 steps).
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ActiveRegionSection {
    /// `false` turns the region off (every grain moves), e.g. `--set
    /// medium.active_region.enabled=false` on a scene that has one.
    #[serde(default = "yes")]
    pub enabled: bool,
    pub wake_distance_m: Option<f64>,
    pub sleep_displacement_m: Option<f64>,
    pub sleep_time_s: Option<f64>,
    pub update_every_steps: Option<u32>,
}

impl ActiveRegionSection {
    /// The thresholds for grains of mean diameter `d` (m).
    pub fn resolve(&self, d: f64) -> ActivityParams {
        let def = ActivityParams::for_grain(d);
        ActivityParams {
            wake_distance_m: self.wake_distance_m.unwrap_or(def.wake_distance_m),
            sleep_displacement_m: self
                .sleep_displacement_m
                .unwrap_or(def.sleep_displacement_m),
            sleep_time_s: self.sleep_time_s.unwrap_or(def.sleep_time_s),
            update_every_steps: self.update_every_steps.unwrap_or(def.update_every_steps),
        }
    }
}

/// `medium.bed_replicate`: copies in x and y, or the word "auto".
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Replicate {
    Counts([usize; 2]),
    Auto(String),
}

fn yes() -> bool {
    true
}
fn one_by_one() -> Replicate {
    Replicate::Counts([1, 1])
}
fn paper_mu_bp() -> f64 {
    0.27
}
fn one_thread() -> usize {
    1
}
fn default_burial() -> f64 {
    0.05
}
fn default_verlet_skin() -> f64 {
    DEFAULT_SKIN
}

/// `medium.pair_precision`, with the field named in the error (inside the internally tagged
/// medium section serde's own message would name neither the field nor its line).
fn pair_precision<'de, D: serde::Deserializer<'de>>(d: D) -> Result<PairPrecision, D::Error> {
    let v = toml::Value::deserialize(d)?;
    let all = PairPrecision::ALL;
    all.into_iter()
        .find(|p| v.as_str() == Some(p.name()))
        .ok_or_else(|| {
            let names: Vec<String> = all.iter().map(|p| format!("\"{}\"", p.name())).collect();
            serde::de::Error::custom(format!(
                "medium.pair_precision = {v}: must be {}",
                names.join(" or ")
            ))
        })
}
