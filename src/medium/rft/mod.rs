//! Resistive force theory (RFT): the granular medium as a continuum of per-area drag laws
//! (physics.md §6). A link's collision shapes become flat surface elements (`elements`); each
//! element below the free surface gets the traction of the sand-swimming law (`law`), ∝ depth,
//! or, in the per-length rod form (`rod`), each link is a rod cut into slices along its axis;
//! both speed-independent in the slow regime; the medium sums them per link (`medium`). The law's
//! coefficients come from a TOML file (`coefficients`) that `sandswim calibrate-rft` fits to
//! DEM rod drags.

pub mod build;
pub mod coefficients;
pub mod elements;
pub mod law;
pub mod medium;
pub mod rod;
pub mod section;
pub mod validity;

pub use build::RftPlan;
pub use coefficients::{CoefficientFile, LawUncertainty, RodUncertainty, Uncertainty};
pub use elements::{link_elements, SurfaceElement};
pub use law::{Law, RftLaw, DEFAULT_REGULARISATION_SPEED};
pub use medium::{RftMedium, DEFAULT_ELEMENT_SIZE, DEFAULT_SHIELD_GAP};
pub use rod::{link_rod, link_rod_along, link_rods, LinkRod, RodLaw, DEFAULT_ROD_SLICES};
pub use section::RftSection;
pub use validity::Validity;
