//! A minimal articulated-body step, for `sandswim bench aba`: Featherstone's articulated-body
//! algorithm (RBDA §7.3, floating base §9.4) on a `RobotModel`'s chain of revolute joints,
//! then a semi-implicit Euler step and the links' world states. It is the floor of what one
//! multibody step of this chain costs: O(n) in the links with fixed-size 6×6 algebra, no
//! constraint solver, no allocation. Bench only: runs use the rapier multibody (the design
//! card's robot model), whose step also solves the servo motors implicitly, enforces joint
//! limits and builds the dense mass matrix; this one takes explicit joint torques.
//!
//! Conventions (Featherstone): spatial motion [ω; v] with v the velocity of the point at the
//! frame origin, in link coordinates; link frames are the URDF link frames; `Xform` maps
//! motion vectors from a parent frame to a child frame.

use super::cpu_time::thread_cpu_s;
use crate::error::{Error, Result};
use crate::robot::{JointKind, RobotModel};
use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};
use std::time::Instant;

type V3 = Vector3<f64>;
type V6 = Vector6<f64>;
type M6 = Matrix6<f64>;

fn v3(v: crate::math::Vector) -> V3 {
    V3::new(v.x, v.y, v.z)
}

fn skew(v: &V3) -> Matrix3<f64> {
    v.cross_matrix()
}

/// Plücker transform from frame A to frame B: `e` rotates A coordinates into B's, `r` is B's
/// origin in A coordinates.
#[derive(Clone, Copy, Debug)]
struct Xform {
    e: Matrix3<f64>,
    r: V3,
}

impl Xform {
    fn motion(&self, m: &V6) -> V6 {
        let w = m.fixed_rows::<3>(0).into_owned();
        let v = m.fixed_rows::<3>(3).into_owned();
        let ew = self.e * w;
        let ev = self.e * (v - self.r.cross(&w));
        V6::new(ew.x, ew.y, ew.z, ev.x, ev.y, ev.z)
    }

    /// Xᵀ f: a force in B coordinates back in A's.
    fn force_back(&self, f: &V6) -> V6 {
        let n = f.fixed_rows::<3>(0).into_owned();
        let l = f.fixed_rows::<3>(3).into_owned();
        let etl = self.e.transpose() * l;
        let etn = self.e.transpose() * n + self.r.cross(&etl);
        V6::new(etn.x, etn.y, etn.z, etl.x, etl.y, etl.z)
    }

    fn matrix(&self) -> M6 {
        let mut x = M6::zeros();
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.e);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&self.e);
        x.fixed_view_mut::<3, 3>(3, 0)
            .copy_from(&(-self.e * skew(&self.r)));
        x
    }
}

fn cross_motion(v: &V6, m: &V6) -> V6 {
    let (w, vo) = (v.fixed_rows::<3>(0), v.fixed_rows::<3>(3));
    let (mw, mv) = (m.fixed_rows::<3>(0), m.fixed_rows::<3>(3));
    let a = w.cross(&mw);
    let b = w.cross(&mv) + vo.cross(&mw);
    V6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

fn cross_force(v: &V6, f: &V6) -> V6 {
    let (w, vo) = (v.fixed_rows::<3>(0), v.fixed_rows::<3>(3));
    let (n, l) = (f.fixed_rows::<3>(0), f.fixed_rows::<3>(3));
    let a = w.cross(&n) + vo.cross(&l);
    let b = w.cross(&l);
    V6::new(a.x, a.y, a.z, b.x, b.y, b.z)
}

/// A link's spatial inertia at its frame origin: mass `m`, centre of mass `c`, rotational
/// inertia `ic` about the centre of mass.
fn spatial_inertia(m: f64, c: &V3, ic: &Matrix3<f64>) -> M6 {
    let cx = skew(c);
    let mut i = M6::zeros();
    i.fixed_view_mut::<3, 3>(0, 0)
        .copy_from(&(ic + m * cx * cx.transpose()));
    i.fixed_view_mut::<3, 3>(0, 3).copy_from(&(m * cx));
    i.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&(m * cx.transpose()));
    i.fixed_view_mut::<3, 3>(3, 3)
        .copy_from(&(Matrix3::identity() * m));
    i
}

/// The chain, its state, and the scratch of one step.
pub struct AbaChain {
    parent: Vec<usize>,
    /// Per link ≥ 1: the joint origin in the parent frame (rotation, position).
    origin_rot: Vec<UnitQuaternion<f64>>,
    origin_pos: Vec<V3>,
    /// Per link ≥ 1: the joint axis in the link frame.
    axis: Vec<V3>,
    inertia: Vec<M6>,
    mass: Vec<f64>,
    com: Vec<V3>,
    /// Base pose in the world and its spatial velocity in base coordinates.
    pub base_rot: UnitQuaternion<f64>,
    pub base_pos: V3,
    pub base_vel: V6,
    /// Joint angles and rates, per link ≥ 1 (index 0 unused).
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    // scratch
    xf: Vec<Xform>,
    v: Vec<V6>,
    c: Vec<V6>,
    ia: Vec<M6>,
    pa: Vec<V6>,
    u_vec: Vec<V6>,
    d: Vec<f64>,
    u: Vec<f64>,
    a: Vec<V6>,
    qdd: Vec<f64>,
    /// World rotation and origin of every link (forward kinematics).
    pub world_rot: Vec<UnitQuaternion<f64>>,
    pub world_pos: Vec<V3>,
}

impl AbaChain {
    /// The chain of `model` at rest, zero joint angles, base at the origin. Revolute and
    /// continuous joints only.
    pub fn new(model: &RobotModel) -> Result<AbaChain> {
        let n = model.links.len();
        let mut parent = vec![0; n];
        let mut origin_rot = vec![UnitQuaternion::identity(); n];
        let mut origin_pos = vec![V3::zeros(); n];
        let mut axis = vec![V3::zeros(); n];
        for j in &model.joints {
            if j.kind == JointKind::Prismatic {
                return Err(Error::input(format!(
                    "bench aba: joint '{}' is prismatic; the bench chain has revolute joints only",
                    j.name
                )));
            }
            parent[j.child] = j.parent;
            let r = j.origin.rotation;
            origin_rot[j.child] =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z));
            origin_pos[j.child] = v3(j.origin.translation);
            axis[j.child] = v3(j.axis).normalize();
        }
        let inertia = model
            .links
            .iter()
            .map(|l| {
                let m = l.inertia;
                let ic = Matrix3::new(
                    m.x_axis.x, m.y_axis.x, m.z_axis.x, m.x_axis.y, m.y_axis.y, m.z_axis.y,
                    m.x_axis.z, m.y_axis.z, m.z_axis.z,
                );
                spatial_inertia(l.mass, &v3(l.com), &ic)
            })
            .collect();
        Ok(AbaChain {
            parent,
            origin_rot,
            origin_pos,
            axis,
            inertia,
            mass: model.links.iter().map(|l| l.mass).collect(),
            com: model.links.iter().map(|l| v3(l.com)).collect(),
            base_rot: UnitQuaternion::identity(),
            base_pos: V3::zeros(),
            base_vel: V6::zeros(),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            xf: vec![
                Xform {
                    e: Matrix3::identity(),
                    r: V3::zeros()
                };
                n
            ],
            v: vec![V6::zeros(); n],
            c: vec![V6::zeros(); n],
            ia: vec![M6::zeros(); n],
            pa: vec![V6::zeros(); n],
            u_vec: vec![V6::zeros(); n],
            d: vec![0.0; n],
            u: vec![0.0; n],
            a: vec![V6::zeros(); n],
            qdd: vec![0.0; n],
            world_rot: vec![UnitQuaternion::identity(); n],
            world_pos: vec![V3::zeros(); n],
        })
    }

    pub fn links(&self) -> usize {
        self.parent.len()
    }

    fn s(&self, i: usize) -> V6 {
        let a = self.axis[i];
        V6::new(a.x, a.y, a.z, 0.0, 0.0, 0.0)
    }

    /// Accelerations for joint torques `tau` (per link ≥ 1) and external spatial forces
    /// `f_ext` (per link, link coordinates, about the link origin): fills `a` (spatial, link
    /// coordinates) and `qdd`.
    pub fn accelerations(&mut self, tau: &[f64], f_ext: &[V6]) {
        let n = self.links();
        self.v[0] = self.base_vel;
        self.c[0] = V6::zeros();
        for (i, f) in f_ext.iter().enumerate().take(n) {
            if i > 0 {
                let a = self.axis[i];
                let rot = self.origin_rot[i] * UnitQuaternion::from_scaled_axis(a * self.q[i]);
                self.xf[i] = Xform {
                    e: rot.to_rotation_matrix().into_inner().transpose(),
                    r: self.origin_pos[i],
                };
                let vj = self.s(i) * self.qd[i];
                self.v[i] = self.xf[i].motion(&self.v[self.parent[i]]) + vj;
                self.c[i] = cross_motion(&self.v[i], &vj);
            }
            self.ia[i] = self.inertia[i];
            self.pa[i] = cross_force(&self.v[i], &(self.inertia[i] * self.v[i])) - f;
        }
        for i in (1..n).rev() {
            let s = self.s(i);
            let ui = self.ia[i] * s;
            let di = s.dot(&ui);
            let u = tau[i] - s.dot(&self.pa[i]);
            let ia = self.ia[i] - ui * ui.transpose() / di;
            let pa = self.pa[i] + ia * self.c[i] + ui * (u / di);
            let x = self.xf[i].matrix();
            let p = self.parent[i];
            self.ia[p] += x.transpose() * ia * x;
            self.pa[p] += self.xf[i].force_back(&pa);
            (self.u_vec[i], self.d[i], self.u[i]) = (ui, di, u);
        }
        self.a[0] = -self.ia[0]
            .cholesky()
            .map_or(V6::zeros(), |ch| ch.solve(&self.pa[0]));
        for i in 1..n {
            let a = self.xf[i].motion(&self.a[self.parent[i]]) + self.c[i];
            self.qdd[i] = (self.u[i] - self.u_vec[i].dot(&a)) / self.d[i];
            self.a[i] = a + self.s(i) * self.qdd[i];
        }
    }

    /// One semi-implicit Euler step (velocities, then positions with the new velocities),
    /// then forward kinematics of the world poses.
    pub fn step(&mut self, dt: f64, tau: &[f64], f_ext: &[V6]) {
        self.accelerations(tau, f_ext);
        self.base_vel += self.a[0] * dt;
        for i in 1..self.links() {
            self.qd[i] += self.qdd[i] * dt;
            self.q[i] += self.qd[i] * dt;
        }
        let w = self.base_vel.fixed_rows::<3>(0).into_owned();
        let vo = self.base_vel.fixed_rows::<3>(3).into_owned();
        self.base_pos += self.base_rot * vo * dt;
        self.base_rot *= UnitQuaternion::from_scaled_axis(w * dt);
        self.forward_kinematics();
    }

    /// World rotation and origin of every link from the base pose and the joint angles.
    pub fn forward_kinematics(&mut self) {
        self.world_rot[0] = self.base_rot;
        self.world_pos[0] = self.base_pos;
        for i in 1..self.links() {
            let p = self.parent[i];
            self.world_pos[i] = self.world_pos[p] + self.world_rot[p] * self.origin_pos[i];
            self.world_rot[i] = self.world_rot[p]
                * self.origin_rot[i]
                * UnitQuaternion::from_scaled_axis(self.axis[i] * self.q[i]);
        }
    }

    /// Classical acceleration of each link's centre of mass in the world, from the last
    /// `accelerations` (for checks).
    pub fn com_accelerations(&self) -> Vec<V3> {
        (0..self.links())
            .map(|i| {
                let (v, a, c) = (self.v[i], self.a[i], self.com[i]);
                let (w, vo) = (v.fixed_rows::<3>(0), v.fixed_rows::<3>(3));
                let (al, ao) = (a.fixed_rows::<3>(0), a.fixed_rows::<3>(3));
                let local = ao + al.cross(&c) + w.cross(&(vo + w.cross(&c)));
                self.world_rot[i] * local
            })
            .collect()
    }

    pub fn masses(&self) -> &[f64] {
        &self.mass
    }
}

/// Result of `bench aba`.
#[derive(Clone, Debug, serde::Serialize)]
pub struct AbaBenchReport {
    pub links: usize,
    pub dofs: usize,
    pub dt_s: f64,
    pub steps: u64,
    pub wall_s: f64,
    pub cpu_s: Option<f64>,
    pub us_per_step: f64,
    pub cpu_us_per_step: Option<f64>,
}

/// Times `steps` steps of the built-in 7-link robot's chain at `dt` under joint torques of a
/// soft PD law tracking a 1 Hz travelling wave and a linear drag on every link (the cost does
/// not depend on the forces' values; soft gains keep an explicit step stable).
pub fn bench_aba(steps: u64, dt: f64) -> Result<AbaBenchReport> {
    let xml = crate::builtin::robot("sandfish7")?;
    let model = crate::robot::urdf::load_str(xml, std::path::Path::new("builtin:sandfish7"))?;
    let mut chain = AbaChain::new(&model)?;
    chain.forward_kinematics();
    let n = chain.links();
    let mut tau = vec![0.0; n];
    let mut f_ext = vec![V6::zeros(); n];
    let (cpu0, start) = (thread_cpu_s(), Instant::now());
    for k in 0..steps {
        let t = k as f64 * dt;
        for (i, tq) in tau.iter_mut().enumerate().skip(1) {
            let phase = std::f64::consts::TAU * (t - 0.15 * i as f64);
            let target = 0.5 * phase.sin();
            *tq = 0.05 * (target - chain.q[i]) - 0.005 * chain.qd[i];
        }
        // a linear drag on every link, as a medium would push back (bounded for any run;
        // weak enough on the angular part, 1e-4 N·m·s, for an explicit step at dt ≤ 0.1 s)
        for (f, v) in f_ext.iter_mut().zip(&chain.v) {
            *f = V6::new(
                -1e-4 * v[0],
                -1e-4 * v[1],
                -1e-4 * v[2],
                -0.1 * v[3],
                -0.1 * v[4],
                -0.1 * v[5],
            );
        }
        chain.step(dt, &tau, &f_ext);
    }
    let wall = start.elapsed().as_secs_f64();
    let cpu = thread_cpu_s().zip(cpu0).map(|(b, a)| b - a);
    if !(chain.base_pos.iter().all(|x| x.is_finite()) && chain.q.iter().all(|x| x.is_finite())) {
        return Err(Error::run("bench aba: the chain's state became non-finite"));
    }
    Ok(AbaBenchReport {
        links: n,
        dofs: 6 + model.joints.len(),
        dt_s: dt,
        steps,
        wall_s: wall,
        cpu_s: cpu,
        us_per_step: wall / steps.max(1) as f64 * 1e6,
        cpu_us_per_step: cpu.map(|c| c / steps.max(1) as f64 * 1e6),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sandfish() -> AbaChain {
        let xml = crate::builtin::robot("sandfish7").unwrap();
        let model =
            crate::robot::urdf::load_str(xml, std::path::Path::new("builtin:sandfish7")).unwrap();
        AbaChain::new(&model).unwrap()
    }

    /// Internal joint torques cannot move the centre of mass: Σ mᵢ a_com,i = 0 exactly
    /// (to rounding, 1e-9 of the largest term), for any state. This checks the articulated
    /// inertias and bias forces passed down the tree, the base solve and the outward pass.
    #[test]
    fn internal_torques_leave_the_centre_of_mass_unaccelerated() {
        let mut c = sandfish();
        let n = c.links();
        for i in 1..n {
            c.q[i] = 0.3 * (i as f64).sin();
            c.qd[i] = 2.0 * (i as f64 * 0.7).cos();
        }
        c.base_vel = V6::new(0.4, -0.2, 1.1, 0.05, 0.02, -0.01);
        c.base_rot = UnitQuaternion::from_scaled_axis(V3::new(0.1, -0.2, 0.3));
        c.forward_kinematics();
        let tau: Vec<f64> = (0..n).map(|i| 0.2 * (i as f64 - 3.0)).collect();
        c.accelerations(&tau, &vec![V6::zeros(); n]);
        let acc = c.com_accelerations();
        let total: V3 = acc.iter().zip(c.masses()).map(|(a, m)| a * *m).sum();
        let scale = acc
            .iter()
            .zip(c.masses())
            .map(|(a, m)| a.norm() * m)
            .fold(0.0, f64::max);
        assert!(scale > 1e-3, "the test state must accelerate the links");
        assert!(
            total.norm() < 1e-9 * scale,
            "Σ m a = {total:?}, scale {scale}"
        );
    }

    /// An external force F through every link's centre of mass and no joint torque: the
    /// chain at rest translates as one body, every centre of mass at F_total / M.
    #[test]
    fn a_force_through_every_centre_of_mass_translates_the_chain() {
        let mut c = sandfish();
        let n = c.links();
        c.forward_kinematics();
        let f = V3::new(0.3, -0.1, 0.2);
        // force f·mᵢ at the com, in link coordinates, about the link origin: n = c × f
        let f_ext: Vec<V6> = (0..n)
            .map(|i| {
                let fl = c.world_rot[i].inverse() * (f * c.masses()[i]);
                let nl = c.com[i].cross(&fl);
                V6::new(nl.x, nl.y, nl.z, fl.x, fl.y, fl.z)
            })
            .collect();
        c.accelerations(&vec![0.0; n], &f_ext);
        for (i, a) in c.com_accelerations().iter().enumerate() {
            assert!((a - f).norm() < 1e-9, "link {i}: {a:?} against {f:?}");
        }
    }
}
