//! The LAMMPS input that sets up the grains: the bed's box and atoms (`read_data`), the
//! paper's law mapped onto `pair granular` exactly as the peers' `contact.lmp` maps it (and
//! as `configs/lammps/rod_drag.lmp` runs it), with `limit_damping`, the native law's Fn ≥ 0
//! clamp, on every contact, gravity, velocity-Verlet with rotation (`nve/sphere`), and the
//! `fix external` through which sandswim's coupling pushes the grains.
//!
//! The one difference from the native law: LAMMPS's `linear_nohistory` friction ramp is
//! capped only by x_γt·Gn·√δ·|vt|, without the native law's slip-speed scale v_reg (1e-4
//! m/s), which lowers the ramp at the lightest contacts (docs/lammps.md "Beyond one
//! machine").
//!
//! With `medium.tangential_history` the friction is `tangential mindlin kt x µ` instead, on
//! grains and walls alike: LAMMPS keeps each contact's tangential displacement ξ (carried
//! across neighbour-list rebuilds and ranks) and applies `−kt·a·ξ − x·Gn·√δ·vt` capped at
//! µ·Fn, with a = √(R_eff·δ) and kt the Hertz–Mindlin stiffness of the paper's k
//! ([`TangentialHistory::stiffness_over_kn`] times kn).

use super::engine::LammpsBed;
use crate::medium::grains::{ContactParams, RollingResistance, TangentialHistory};
use std::f64::consts::PI;

/// The id of the `fix external` that carries the robot's forces.
pub const FIX_ID: &str = "sandswim_robot";

/// One command per line.
#[allow(clippy::too_many_arguments)]
pub fn input(
    data: &str,
    bed: &LammpsBed,
    c: &ContactParams,
    history: Option<&TangentialHistory>,
    rolling: Option<&RollingResistance>,
    d: f64,
    rho: f64,
    gravity: f64,
    dt: f64,
    skin: f64,
) -> String {
    let (r, m) = (0.5 * d, rho * PI / 6.0 * d.powi(3));
    // grain–grain: Reff = d/4, meff = m/2; grain–wall: Reff = r, meff = m (contact.lmp)
    let (reff, meff) = (0.25 * d, 0.5 * m);
    let kn = c.k / reff.sqrt();
    let etan = c.gn / (meff * reff.sqrt());
    let knw = c.k / r.sqrt();
    let etaw = c.gn / (m * r.sqrt());
    let law = |kn: f64, eta: f64, mu: f64| {
        let tangential = match history {
            None => format!("linear_nohistory {:.17e} {mu:.17e}", c.x_gt),
            // mindlin multiplies kt by the contact radius a; its damping is x times the
            // normal dashpot (viscoelastic: η·m_eff·a = Gn·√δ with the η above)
            Some(h) => format!(
                "mindlin {:.17e} {:.17e} {mu:.17e}",
                h.stiffness_over_kn() * kn,
                h.damping
            ),
        };
        let rolling = match rolling {
            None => String::new(),
            Some(r) => format!(
                " rolling sds {:.17e} {:.17e} {:.17e}",
                r.stiffness(c),
                r.damping(c),
                r.mu
            ),
        };
        format!(
            "hertz {kn:.17e} {eta:.17e} tangential {tangential}{rolling} damping viscoelastic \
             limit_damping"
        )
    };
    let side = |p: bool| if p { "p" } else { "f" };
    let mut s = String::new();
    let mut line = |l: String| {
        s.push_str(&l);
        s.push('\n');
    };
    line("units si".into());
    line("atom_style sphere".into());
    // the top grows with the grains (m): nothing is lost upwards
    line(format!(
        "boundary {} {} fm",
        side(bed.periodic[0]),
        side(bed.periodic[1])
    ));
    line("comm_modify vel yes".into());
    line(format!("read_data {data}"));
    // the copies, made by LAMMPS (each rank builds only its own part of them): before any fix
    // that keeps per-atom state, which `replicate` refuses
    if bed.copies != [1, 1] {
        line(format!("replicate {} {} 1", bed.copies[0], bed.copies[1]));
    }
    line("pair_style granular".into());
    line(format!("pair_coeff * * {}", law(kn, etan, c.mu_pp)));
    let wall = law(knw, etaw, c.mu_wall);
    line(format!(
        "fix floor all wall/gran granular {wall} zplane 0.0 NULL"
    ));
    for (a, name) in [(0, "x"), (1, "y")] {
        if !bed.periodic[a] {
            line(format!(
                "fix wall{name} all wall/gran granular {wall} {name}plane 0.0 {:.17e}",
                bed.size[a]
            ));
        }
    }
    line(format!("neighbor {:.17e} bin", skin * d));
    line("neigh_modify delay 0 every 1 check yes".into());
    line(format!("timestep {dt:.17e}"));
    line("fix integrate all nve/sphere".into());
    if gravity != 0.0 {
        line(format!(
            "fix gravity all gravity {gravity:.17e} vector 0 0 -1"
        ));
    }
    line(format!("fix {FIX_ID} all external pf/callback 1 1"));
    line("thermo_style custom step".into());
    line("thermo 0".into());
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn coeff(script: &str, prefix: &str) -> Vec<String> {
        let line = script
            .lines()
            .find(|l| l.starts_with(prefix))
            .unwrap_or_else(|| panic!("no `{prefix}` in\n{script}"));
        line.split_whitespace().map(String::from).collect()
    }

    /// The number after `word` in a LAMMPS command.
    fn after(words: &[String], word: &str, k: usize) -> f64 {
        let i = words.iter().position(|w| w == word).unwrap();
        words[i + k].parse().unwrap()
    }

    #[test]
    fn the_spring_is_mindlin_with_the_hertz_stiffness_of_the_papers_k() {
        let bed = LammpsBed {
            states: Vec::new(),
            size: [0.12, 0.12, 0.2],
            periodic: [true, false],
            copies: [3, 1],
        };
        let c = ContactParams::default();
        let (d, rho) = (0.006, 1030.0);
        let sliding = input("b.data", &bed, &c, None, None, d, rho, 9.81, 4e-5, 0.1);
        let h = TangentialHistory::default();
        let spring = input("b.data", &bed, &c, Some(&h), None, d, rho, 9.81, 4e-5, 0.1);
        // LAMMPS makes the copies, right after reading the bed
        let lines: Vec<&str> = sliding.lines().collect();
        let read = lines
            .iter()
            .position(|l| l.starts_with("read_data"))
            .unwrap();
        assert_eq!(lines[read + 1], "replicate 3 1 1");
        // without it, the peers' friction ramp, unchanged
        let pair = coeff(&sliding, "pair_coeff");
        assert_eq!(after(&pair, "linear_nohistory", 1), c.x_gt);
        assert_eq!(after(&pair, "linear_nohistory", 2), c.mu_pp);
        // with it, on grains and on each wall: kt = 3(1 − ν)/(2 − ν)·kn, kn the Hertz prefactor
        for (prefix, mu) in [
            ("pair_coeff", c.mu_pp),
            ("fix floor", c.mu_wall),
            ("fix wally", c.mu_wall),
        ] {
            let w = coeff(&spring, prefix);
            let kn = after(&w, "hertz", 1);
            let kt = after(&w, "mindlin", 1);
            let nu = h.poisson_ratio;
            let want = 3.0 * (1.0 - nu) / (2.0 - nu);
            assert!((kt / kn - want).abs() < 1e-12, "{prefix}: {kt} / {kn}");
            assert_eq!(after(&w, "mindlin", 2), h.damping);
            assert_eq!(after(&w, "mindlin", 3), mu);
            assert!(!w.iter().any(|x| x == "linear_nohistory"), "{prefix}");
        }
        // rolling resistance: the sds spring and dashpot of a bed contact at δ = 10 µm
        // (1.5·k·√δ, Gn·√δ) and the scene's µ_roll, on grains and walls
        let r = RollingResistance { mu: 0.1 };
        let rolling = input("b.data", &bed, &c, None, Some(&r), d, rho, 9.81, 4e-5, 0.1);
        for prefix in ["pair_coeff", "fix floor", "fix wally"] {
            let w = coeff(&rolling, prefix);
            let kr = after(&w, "sds", 1);
            assert!(
                (kr - 1.5 * 2e5 * 1e-5f64.sqrt()).abs() < 1e-9,
                "{prefix}: {kr}"
            );
            assert!((after(&w, "sds", 2) - 5.0 * 1e-5f64.sqrt()).abs() < 1e-15);
            assert_eq!(after(&w, "sds", 3), 0.1);
            assert_eq!(
                after(&w, "linear_nohistory", 2),
                if prefix == "pair_coeff" {
                    c.mu_pp
                } else {
                    c.mu_wall
                }
            );
        }
    }
}
