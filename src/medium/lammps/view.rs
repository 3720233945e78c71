//! One rank's own LAMMPS grains behind the coupling's [`GrainView`], for the duration of one
//! `fix external` callback: the local atoms near the robot copied out once (candidates, sorted
//! by id), queried per link shape with their periodic images, and the forces written back into
//! LAMMPS's per-atom arrays (`fexternal` for the force, `torque` for the torque about the
//! grain's centre).

use crate::math::Vector;
use crate::medium::grains::{Grain, GrainView, PendingForce};

/// A body force on one local atom, found during the scan.
#[derive(Clone, Copy, Debug)]
pub struct LammpsForce {
    id: u32,
    local: u32,
    force: Vector,
    torque: Vector,
}

impl PendingForce for LammpsForce {
    fn grain(&self) -> u32 {
        self.id
    }
    fn force(&self) -> Vector {
        self.force
    }
}

/// A local atom that may touch the robot, as read at the callback.
#[derive(Clone, Copy, Debug)]
pub struct Candidate {
    pub local: u32,
    pub grain: Grain,
}

/// The local grains near the robot and the arrays their forces go to.
pub struct LocalGrains {
    /// Sorted by grain id.
    pub candidates: Vec<Candidate>,
    /// Periods of x and y (`None`: walls).
    pub period: [Option<f64>; 2],
    pub dt: f64,
    /// LAMMPS's `fexternal` (nlocal × 3, zeroed for this call) and `torque` arrays.
    pub fext: *mut *mut f64,
    pub torque: *mut *mut f64,
}

// SAFETY: the coupling runs serially over this view (`pool` is `None`); the raw arrays are
// LAMMPS's and outlive the callback that builds the view.
unsafe impl Sync for LocalGrains {}

impl LocalGrains {
    /// `d` wrapped to the nearest periodic image.
    fn nearest(&self, mut d: Vector) -> Vector {
        if let Some(l) = self.period[0] {
            d.x -= l * (d.x / l).round();
        }
        if let Some(l) = self.period[1] {
            d.y -= l * (d.y / l).round();
        }
        d
    }

    fn shifts(&self, axis: usize) -> &'static [f64] {
        if self.period[axis].is_some() {
            &[0.0, -1.0, 1.0]
        } else {
            &[0.0]
        }
    }
}

impl GrainView for LocalGrains {
    type Force = LammpsForce;

    fn dt(&self) -> f64 {
        self.dt
    }

    fn pool(&self) -> Option<&rayon::ThreadPool> {
        None
    }

    fn for_each_near(
        &self,
        lo: Vector,
        hi: Vector,
        part: (usize, usize),
        mut f: impl FnMut(Grain),
    ) {
        let (k, parts) = part;
        let n = self.candidates.len();
        let (a, b) = (n * k / parts, n * (k + 1) / parts);
        let (lx, ly) = (self.period[0].unwrap_or(0.0), self.period[1].unwrap_or(0.0));
        for c in &self.candidates[a..b] {
            let g = c.grain;
            let r = g.radius;
            for &sx in self.shifts(0) {
                for &sy in self.shifts(1) {
                    let p = g.pos + Vector::new(sx * lx, sy * ly, 0.0);
                    let near = p.x >= lo.x - r
                        && p.x <= hi.x + r
                        && p.y >= lo.y - r
                        && p.y <= hi.y + r
                        && p.z >= lo.z - r
                        && p.z <= hi.z + r;
                    if near {
                        f(Grain { pos: p, ..g });
                    }
                }
            }
        }
    }

    fn force_at(&self, id: u32, f: Vector, at: Vector) -> LammpsForce {
        let i = self
            .candidates
            .binary_search_by_key(&id, |c| c.grain.id)
            .expect("the coupling asks only for grains this view yielded");
        let c = &self.candidates[i];
        let lever = self.nearest(at - c.grain.pos);
        LammpsForce {
            id,
            local: c.local,
            force: f,
            torque: lever.cross(f),
        }
    }

    fn apply_force(&mut self, f: &LammpsForce) {
        let i = f.local as usize;
        // SAFETY: `local` < nlocal, and both arrays hold nlocal rows of 3 doubles.
        unsafe {
            let fe = *self.fext.add(i);
            let t = *self.torque.add(i);
            *fe.add(0) += f.force.x;
            *fe.add(1) += f.force.y;
            *fe.add(2) += f.force.z;
            *t.add(0) += f.torque.x;
            *t.add(1) += f.torque.y;
            *t.add(2) += f.torque.z;
        }
    }
}
