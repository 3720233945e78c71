//! The RFT medium: every surface element of every link below the free surface gets the
//! traction of [`RftLaw`]; the element forces are summed into the link's wrench (force at the
//! element's centroid, torque about the link's centre of mass). Stateless: the medium has no
//! matter of its own (its momentum is zero), so the robot's momentum changes by exactly the
//! sum of the element forces (`Wrench::add_force_at`).

use super::elements::{link_elements, SurfaceElement};
use super::law::RftLaw;
use crate::error::{Error, Result};
use crate::medium::{LinkShapes, LinkState, Medium, Wrench};

/// Default largest element edge (m): 2.5 elements along the paper robot's 5 cm segment. The
/// stress is linear in depth, so the centroid rule is exact on any buried translating flat
/// element; smaller elements only resolve the velocity's variation along a rotating link and
/// the free surface crossing a link (the paper scene's η changes by < 1 % from 0.02 to 0.01 m).
pub const DEFAULT_ELEMENT_SIZE: f64 = 0.02;

/// Resistive force theory medium with a horizontal free surface.
pub struct RftMedium {
    pub law: RftLaw,
    /// Height of the free surface (m); elements above it feel nothing.
    pub surface_height_m: f64,
    /// Largest element edge (m).
    pub element_size_m: f64,
    /// Surface elements per link (body frame), built from the shapes on the first call.
    elements: Vec<Vec<SurfaceElement>>,
}

impl RftMedium {
    pub fn new(law: RftLaw, surface_height_m: f64, element_size_m: f64) -> Result<RftMedium> {
        if !(element_size_m.is_finite() && element_size_m > 0.0) {
            return Err(Error::input(format!(
                "rft medium: element_size_m = {element_size_m}: must be a finite number > 0"
            )));
        }
        Ok(RftMedium {
            law,
            surface_height_m,
            element_size_m,
            elements: Vec::new(),
        })
    }

    /// Number of surface elements (0 before the first `link_wrenches`).
    pub fn element_count(&self) -> usize {
        self.elements.iter().map(Vec::len).sum()
    }

    /// The wrench on one link from its elements.
    fn link_wrench(&self, link: &LinkState, elements: &[SurfaceElement]) -> Wrench {
        let mut w = Wrench::ZERO;
        for e in elements {
            let p = link.pose.transform_point(e.centroid);
            let depth = self.surface_height_m - p.z;
            if depth <= 0.0 {
                continue;
            }
            let n = link.pose.rotation * e.normal;
            let f = e.area * self.law.traction(n, link.point_velocity(p), depth);
            w.add_force_at(f, p, link.com);
        }
        w
    }
}

impl Medium for RftMedium {
    fn kind(&self) -> &'static str {
        "rft"
    }

    fn link_wrenches(
        &mut self,
        _time: f64,
        links: &[LinkState],
        shapes: &[LinkShapes],
        out: &mut [Wrench],
    ) -> Result<()> {
        if self.elements.len() != shapes.len() {
            self.elements = shapes
                .iter()
                .map(|s| link_elements(s, self.element_size_m))
                .collect();
        }
        for ((link, elements), wrench) in links.iter().zip(&self.elements).zip(out.iter_mut()) {
            let w = self.link_wrench(link, elements);
            wrench.force += w.force;
            wrench.torque += w.torque;
        }
        Ok(())
    }
}
