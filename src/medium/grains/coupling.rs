//! Robot–grain contacts: every link shape against every grain near it, through parry, over
//! any grain engine's [`GrainView`] (the native DEM's world today; LAMMPS's grains on each MPI
//! rank tomorrow), so the contact code is one for every engine.
//!
//! For each link and each of its shapes, the shape's world AABB selects candidate grains
//! ([`GrainView::for_each_near`]); `parry3d_f64::query::contact` between the shape and the
//! sphere gives the overlap δ = −dist, the normal `normal1` (out of the body, towards the
//! sphere) and the body's surface point `point1` ([`body_sphere_contact`]). Compound shapes
//! (the URDF loader's cylinders) go through parry's composite query, which returns the deepest
//! part's contact, so a sphere touching two parts at a seam gets one contact, not two.
//!
//! The law is exactly the DEM's **wall** law (`dem::container::wall_contact`): the body acts on
//! the sphere like a moving wall with friction µ_bp
//! ([`ContactParams::body_particle`](super::ContactParams::body_particle)), through
//! [`hertz_coulomb_force`](super::contact::hertz_coulomb_force) (the same clamp, regularised
//! Coulomb and LAMMPS slope cap as the particle–particle and particle–wall contacts). The
//! contact point is on the body surface (`point1`, lever arm r − δ for the sphere, as for a
//! wall), and the relative velocity is the sphere's material point minus the link's material
//! point there (ω×r on both sides) ([`contact_force`]).
//!
//! The force on the grain goes to the engine as [`GrainView::force_at`] finds it during the
//! parallel scan (the DEM: its slot and torque) and [`GrainView::apply_force`] adds it
//! afterwards; the reaction −f at the same point goes into the link's [`Wrench`] (torque about
//! the link COM). Equal, opposite and collinear, so the coupling conserves linear and angular
//! momentum exactly.
//!
//! Deterministic: links, shapes in their order; the contacts of each shape applied in grain
//! id order, whichever thread found them (each shape's box is scanned in parts, in parallel).
//!
//! Tunnelling watch: every candidate grain's speed relative to the link's material point at
//! its centre, times dt, is compared with the shape's thinnest dimension
//! ([`thinnest_dimension`]); the worst ratio, and any grain whose centre is inside a shape
//! (δ > r), go into [`CouplingStats::tunnel`], and the DEM medium stops the run when the ratio
//! exceeds the watchdog's `max_tunnel_fraction` (see `dem::watchdog`).

use super::body_contact::{body_sphere_contact, contact_force, thinnest_dimension};
use super::contact::PairParams;
use super::view::{GrainView, PendingForce};
use crate::math::{Pose, Vector};
use crate::step::{LinkShapes, LinkState, Wrench};
use parry3d_f64::shape::Shape;

/// Totals of one coupling pass (diagnostics).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CouplingStats {
    /// Sphere–shape contacts with δ > 0.
    pub contacts: usize,
    /// Largest δ / r seen.
    pub max_overlap_ratio: f64,
    /// Sum of the forces on the particles (= −sum of the link forces).
    pub force_on_particles: Vector,
    /// The worst tunnelling candidate of the pass (a centre inside a shape first, else the
    /// largest relative step / thinnest dimension).
    pub tunnel: Option<TunnelCandidate>,
}

/// A sphere near a link shape, moving fast relative to it or inside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TunnelCandidate {
    pub id: u32,
    pub pos: Vector,
    /// Index of the link.
    pub link: usize,
    /// Thinnest dimension of the shape (m).
    pub thinnest: f64,
    /// Speed of the sphere relative to the link's material point at its centre (m/s).
    pub rel_speed: f64,
    /// `rel_speed · dt / thinnest`.
    pub ratio: f64,
    /// The sphere's centre is inside the shape (δ > r).
    pub inside: bool,
}

impl TunnelCandidate {
    /// Whether this candidate stops the run: its centre is inside the shape, or it moves more
    /// than `fraction` of the shape's thinnest dimension per step (the watchdog's
    /// `max_tunnel_fraction`).
    pub fn trips(&self, fraction: f64) -> bool {
        self.inside || self.ratio > fraction
    }

    fn worse_than(&self, o: &TunnelCandidate) -> bool {
        (self.inside, self.ratio) > (o.inside, o.ratio)
    }

    /// [`worse_than`](Self::worse_than), ties to the lower particle id: within one shape's
    /// scan the pick then does not depend on the order the grid yields the candidates in.
    fn worse_or_tied_lower_id(&self, o: &TunnelCandidate) -> bool {
        self.worse_than(o) || ((self.inside, self.ratio) == (o.inside, o.ratio) && self.id < o.id)
    }
}

/// What one part of a link shape's box found in a coupling pass (buffers reused between
/// passes).
struct ShapeScan<F> {
    /// The force on each touching grain (as the engine will add it) and the contact point,
    /// sorted by grain id.
    contacts: Vec<(F, Vector)>,
    max_overlap_ratio: f64,
    tunnel: Option<TunnelCandidate>,
}

impl<F> Default for ShapeScan<F> {
    fn default() -> Self {
        ShapeScan {
            contacts: Vec::new(),
            max_overlap_ratio: 0.0,
            tunnel: None,
        }
    }
}

/// Each shape's box is scanned in this many parts (blocks of grid rows), so that the seven
/// segments of a robot split evenly over the threads (7 jobs on 2 threads leave one idle an
/// eighth of the time). Any count gives the same contacts, merged and sorted by id.
const PARTS_PER_SHAPE: usize = 2;

/// Reusable buffers for [`Coupler::couple`], for an engine whose pending forces are `F`
/// ([`GrainView::Force`]).
pub struct Coupler<F> {
    /// `PARTS_PER_SHAPE` scans per shape, shape by shape.
    scans: Vec<ShapeScan<F>>,
    /// One shape's contacts from all its parts, sorted by grain id.
    merged: Vec<(F, Vector)>,
    /// Thinnest dimension of each link's shapes (filled on the first pass).
    thinnest: Vec<Vec<f64>>,
    /// AABBs of every link shape in the last pass (the DEM's active region follows them).
    pub regions: Vec<(Vector, Vector)>,
}

impl<F> Default for Coupler<F> {
    fn default() -> Self {
        Coupler {
            scans: Vec::new(),
            merged: Vec::new(),
            thinnest: Vec::new(),
            regions: Vec::new(),
        }
    }
}

impl<F: PendingForce> Coupler<F> {
    /// Finds every sphere–shape contact, adds the forces to the grains and the reactions to
    /// `out` (one wrench per link), and reports the pass.
    ///
    /// The shapes are scanned in parallel on the engine's threads, in parts (the scan only
    /// reads the grains, and finds each force as the engine will add it); the forces are then
    /// applied serially in shape order and, within a shape, in grain-id order, so the sums are
    /// bitwise the same for any thread count.
    pub fn couple<G: GrainView<Force = F>>(
        &mut self,
        world: &mut G,
        links: &[LinkState],
        shapes: &[LinkShapes],
        law: &PairParams,
        out: &mut [Wrench],
    ) -> CouplingStats {
        if self.thinnest.len() != shapes.len() {
            self.thinnest = shapes
                .iter()
                .map(|ls| {
                    let dims = ls
                        .shapes
                        .iter()
                        .map(|(_, s)| thinnest_dimension(s.as_ref()));
                    dims.collect()
                })
                .collect();
        }
        // (link, shape, pose) of every shape, in link order
        let jobs: Vec<(usize, usize, Pose)> = links
            .iter()
            .zip(shapes)
            .enumerate()
            .flat_map(|(li, (link, ls))| {
                (0..ls.shapes.len()).map(move |si| (li, si, link.pose * ls.shapes[si].0))
            })
            .collect();
        self.scans
            .resize_with(jobs.len() * PARTS_PER_SHAPE, ShapeScan::default);
        self.regions.clear();
        for &(li, si, pose) in &jobs {
            let aabb = shapes[li].shapes[si].1.compute_aabb(&pose);
            self.regions.push((aabb.mins, aabb.maxs));
        }
        let dt = world.dt();
        let thinnest = &self.thinnest;
        let regions = &self.regions;
        let w: &G = world;
        let scan = |(j, sc): (usize, &mut ShapeScan<F>)| {
            let (k, part) = (j / PARTS_PER_SHAPE, j % PARTS_PER_SHAPE);
            let (li, si, pose) = jobs[k];
            scan_shape(
                w,
                &links[li],
                li,
                &pose,
                shapes[li].shapes[si].1.as_ref(),
                thinnest[li][si],
                regions[k],
                (part, PARTS_PER_SHAPE),
                dt,
                law,
                sc,
            )
        };
        match world.pool() {
            Some(pool) => pool.install(|| {
                use rayon::prelude::*;
                self.scans.par_iter_mut().enumerate().for_each(scan)
            }),
            None => self.scans.iter_mut().enumerate().for_each(scan),
        }
        let mut stats = CouplingStats::default();
        let parts = self.scans.chunks(PARTS_PER_SHAPE);
        for (&(li, _, _), parts) in jobs.iter().zip(parts) {
            let merged = &mut self.merged;
            merged.clear();
            let mut tunnel: Option<TunnelCandidate> = None;
            for sc in parts {
                merged.extend_from_slice(&sc.contacts);
                stats.max_overlap_ratio = stats.max_overlap_ratio.max(sc.max_overlap_ratio);
                if let Some(c) = sc.tunnel {
                    if tunnel.is_none_or(|t| c.worse_or_tied_lower_id(&t)) {
                        tunnel = Some(c);
                    }
                }
            }
            // applied in id order (a particle is found once per shape), whatever the grid's
            // slot order: the parts come sorted, and a stable sort merges their runs
            merged.sort_by_key(|(t, _)| t.grain());
            for (t, point) in merged.iter() {
                world.apply_force(t);
                out[li].add_force_at(-t.force(), *point, links[li].com);
                stats.force_on_particles += t.force();
            }
            stats.contacts += merged.len();
            if let Some(c) = tunnel {
                // the first worst in shape order, as one serial pass would find it
                if stats.tunnel.is_none_or(|t| c.worse_than(&t)) {
                    stats.tunnel = Some(c);
                }
            }
        }
        stats
    }
}

/// One shape's part of [`Coupler::couple`], for part `part` of its box (see
/// [`GrainView::for_each_near`]): its candidates (in the engine's order), their contacts and
/// forces (sorted by grain id), its worst tunnelling candidate (ties to the lower id).
#[allow(clippy::too_many_arguments)]
fn scan_shape<G: GrainView>(
    world: &G,
    link: &LinkState,
    li: usize,
    pose: &Pose,
    shape: &dyn Shape,
    thinnest: f64,
    (lo, hi): (Vector, Vector),
    part: (usize, usize),
    dt: f64,
    law: &PairParams,
    sc: &mut ShapeScan<G::Force>,
) {
    sc.contacts.clear();
    sc.max_overlap_ratio = 0.0;
    sc.tunnel = None;
    // Most candidates of the world-frame AABB are clear of the shape; a sphere clear of the
    // shape's local AABB (by more than 1 nm, against rounding) is clear of the shape, and the
    // exact query is skipped for it. (Each candidate is handled as the query yields it.)
    let local = shape.compute_local_aabb();
    world.for_each_near(lo, hi, part, |p| {
        let p = &p;
        let rel_speed = (p.vel - link.point_velocity(p.pos)).length();
        let x = pose.inverse_transform_point(p.pos);
        let clear =
            crate::math::box_distance2(x, local.mins, local.maxs) > (p.radius + 1e-9).powi(2);
        let contact = if clear {
            None
        } else {
            body_sphere_contact(pose, shape, p.pos, p.radius)
        };
        let cand = TunnelCandidate {
            id: p.id,
            pos: p.pos,
            link: li,
            thinnest,
            rel_speed,
            ratio: rel_speed * dt / thinnest,
            inside: contact.is_some_and(|c| c.delta > p.radius),
        };
        if sc.tunnel.is_none_or(|t| cand.worse_or_tied_lower_id(&t)) {
            sc.tunnel = Some(cand);
        }
        let Some(c) = contact else {
            return;
        };
        let f = contact_force(&c, p, link, law);
        sc.contacts
            .push((world.force_at(p.id, f, c.point), c.point));
        sc.max_overlap_ratio = sc.max_overlap_ratio.max(c.delta / p.radius);
    });
    sc.contacts.sort_unstable_by_key(|(t, _)| t.grain());
}

/// Ids of the grains of `world` that overlap any link shape (sorted, no duplicates).
pub fn overlapping_particles(
    world: &impl GrainView,
    links: &[LinkState],
    shapes: &[LinkShapes],
) -> Vec<u32> {
    let mut ids = Vec::new();
    for (link, ls) in links.iter().zip(shapes) {
        for (local, shape) in &ls.shapes {
            let pose = link.pose * *local;
            let aabb = shape.compute_aabb(&pose);
            world.for_each_near(aabb.mins, aabb.maxs, (0, 1), |p| {
                if body_sphere_contact(&pose, shape.as_ref(), p.pos, p.radius).is_some() {
                    ids.push(p.id);
                }
            });
        }
    }
    ids.sort_unstable();
    ids.dedup();
    ids
}
