//! An RFT scene's `medium` section → [`RftMedium`]: the robot's root below the free surface,
//! the coefficient file read (relative to the scene), the run checked against the range the
//! law was validated on (a warning outside it), and for the rod form every link checked for a
//! rod before the run starts.

use super::section::RftSection;
use super::validity::{unvalidated_warning, RunPoint};
use super::{link_rods, CoefficientFile, RftMedium};
use crate::error::Result;
use crate::math::Vector;
use crate::medium::build::{prefix_input, Drive, MediumPlan, SceneContext, SwimPath};
use crate::medium::Medium;
use crate::step::{LinkShapes, LinkState};
use std::path::PathBuf;

/// An RFT scene: its section, its coefficient file (read), and what the validity check needs.
pub struct RftPlan {
    pub section: RftSection,
    file: CoefficientFile,
    /// The coefficient file as the scene names it, for warnings.
    file_name: String,
    source: String,
    /// The robot's body axis through each link (the rod form's rods; empty: longest sides).
    rod_axes: Vec<Vector>,
    robot_name: String,
    drive: Drive,
}

impl RftPlan {
    /// Reads the coefficient file (relative to the scene); a bad one is refused here.
    pub fn new(section: &RftSection, ctx: &SceneContext) -> Result<RftPlan> {
        let path: PathBuf = ctx.resolve(&section.coefficients);
        let file = CoefficientFile::load(&path).map_err(|e| ctx.prefix_input(e))?;
        Ok(RftPlan {
            section: section.clone(),
            file,
            file_name: section.coefficients.clone(),
            source: ctx.source.to_string(),
            rod_axes: ctx.link_body_axes.clone(),
            robot_name: ctx.robot_name.clone(),
            drive: ctx.drive.clone(),
        })
    }
}

impl MediumPlan for RftPlan {
    /// `position_m`'s x, y at `burial_depth_m` below the free surface.
    fn root_position(&self, position_m: [f64; 3]) -> Result<[f64; 3]> {
        let s = &self.section;
        let mut p = position_m;
        p[2] = s.surface_height_m - s.burial_depth_m;
        Ok(p)
    }

    fn free_surface_height(&self) -> Option<f64> {
        Some(self.section.surface_height_m)
    }

    /// Outside the law's validated range (or without one): say so, naming the range.
    fn start_warnings(&self, _start: Vector, _path: Option<SwimPath>) -> Vec<String> {
        match &self.file.validity {
            None => vec![unvalidated_warning(&self.file_name)],
            Some(v) => v.warnings(
                &self.file_name,
                &RunPoint {
                    drive: &self.drive,
                    robot: &self.robot_name,
                    burial_depth_m: self.section.burial_depth_m,
                },
            ),
        }
    }

    fn build(
        &self,
        _links: &[LinkState],
        shapes: &[LinkShapes],
        _step: &crate::medium::build::StepChoice,
    ) -> Result<Box<dyn Medium>> {
        let s = &self.section;
        let file = &self.file;
        if file.law.rod().is_some() {
            // every link must have a rod; refused now, naming the link
            link_rods(shapes, &self.rod_axes).map_err(|e| prefix_input(&self.source, e))?;
        }
        Ok(Box::new(
            RftMedium::with_shield_gap(
                file.law,
                s.surface_height_m,
                s.element_size_m,
                s.shield_gap_m,
            )?
            .with_rod_slices(s.rod_slices)?
            .with_rod_axes(self.rod_axes.clone()),
        ))
    }
}
