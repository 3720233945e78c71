//! A rigid horizontal floor at height `height_m`: every contact point parry finds between a
//! link's collision shape and the plane is a Hertz–Coulomb contact of the paper's form
//! (`contact_law`), with the overlap δ the point's penetration depth.

use super::build::MediumPlan;
use super::contact_law::{default_gn, default_k, default_v_reg, HertzCoulomb};
use super::Medium;
use crate::error::Result;
use crate::math::{Pose, Vector};
use crate::step::{LinkShapes, LinkState, Wrench};
use parry3d_f64::query::{
    ContactManifold, ContactManifoldsWorkspace, DefaultQueryDispatcher, PersistentQueryDispatcher,
};
use parry3d_f64::shape::HalfSpace;
use serde::{Deserialize, Serialize};

/// The scene's `medium` section for `kind = "floor"`: a rigid floor with the paper's contact
/// law. Needs no preparation, so it is its own [`MediumPlan`].
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorSection {
    #[serde(default)]
    pub height_m: f64,
    /// Body–floor friction coefficient.
    pub mu: f64,
    #[serde(default = "default_k")]
    pub k: f64,
    #[serde(default = "default_gn")]
    pub gn: f64,
    #[serde(default = "default_v_reg")]
    pub slip_regularisation_m_s: f64,
}

impl FloorSection {
    /// The floor's contact law.
    pub fn law(&self) -> HertzCoulomb {
        HertzCoulomb {
            k: self.k,
            gn: self.gn,
            mu: self.mu,
            slip_regularisation_m_s: self.slip_regularisation_m_s,
        }
    }
}

impl MediumPlan for FloorSection {
    fn build(
        &self,
        _links: &[LinkState],
        _shapes: &[LinkShapes],
        _step: &crate::medium::build::StepChoice,
    ) -> Result<Box<dyn Medium>> {
        Ok(Box::new(Floor::new(self.height_m, self.law())))
    }
}

/// Rigid floor medium.
pub struct Floor {
    pub height_m: f64,
    pub law: HertzCoulomb,
    plane: HalfSpace,
    manifolds: Vec<ContactManifold<(), ()>>,
}

impl Floor {
    pub fn new(height_m: f64, law: HertzCoulomb) -> Self {
        Floor {
            height_m,
            law,
            plane: HalfSpace::new(Vector::Z),
            manifolds: Vec::new(),
        }
    }
}

impl Medium for Floor {
    fn kind(&self) -> &'static str {
        "floor"
    }

    fn link_wrenches(
        &mut self,
        _time: f64,
        links: &[LinkState],
        shapes: &[LinkShapes],
        out: &mut [Wrench],
    ) -> Result<()> {
        let plane_pose = Pose::translation(0.0, 0.0, self.height_m);
        for ((link, shape), wrench) in links.iter().zip(shapes).zip(out.iter_mut()) {
            for (local, s) in &shape.shapes {
                let world = link.pose * *local;
                // Quick reject: the shape's lowest point is above the floor.
                if s.compute_aabb(&world).mins.z > self.height_m {
                    continue;
                }
                let pos12 = plane_pose.inv_mul(&world);
                self.manifolds.clear();
                // A fresh workspace per pair: parry's is per shape pair, not per medium.
                let mut workspace: Option<ContactManifoldsWorkspace> = None;
                if DefaultQueryDispatcher
                    .contact_manifolds(
                        &pos12,
                        &self.plane,
                        s.as_ref(),
                        0.0,
                        &mut self.manifolds,
                        &mut workspace,
                    )
                    .is_err()
                {
                    continue;
                }
                for m in &self.manifolds {
                    for c in &m.points {
                        if c.dist >= 0.0 {
                            continue;
                        }
                        // Contact point on the shape, in the world.
                        let p = world.transform_point(c.local_p2);
                        let v = link.point_velocity(p);
                        let f = self.law.force(-c.dist, Vector::Z, v);
                        wrench.add_force_at(f, p, link.com);
                    }
                }
            }
        }
        Ok(())
    }
}
