//! `peb-sampling`: seed 002 §6 — analog against sampled PEB control.
//!
//! The paper tests, on its hardware, (i) master–slave tracking in free motion under the
//! operator's hand for increasing proportional gains, digital at `T = 1` ms (stable up to a gain
//! of 20 in its units) and analog (up to 80, limited by op-amp saturation) — Figs 8, 9; (ii) the
//! tracking error when a hanging weight pushes the slave against a rigid wall at the largest
//! stable gain of each — Fig. 11: 0.02 (analog) against 0.18 (digital); (iii) 10 ms sampling in
//! the user study (§7). Its plant, gain units and wall are not published (docs/seed-notes.md).
//!
//! Here, on [`crate::robot_loop`]: the plant of `examples/robot_peb_sampled.toml`
//! (`m_m = 0.2` kg, `b_m = 0.5` N·s/m, `m_s = 1` kg, `b_s = 5` N·s/m; arm `m_h = 0.1` kg,
//! `b_h = 2` N·s/m, `k_h = 50` N/m), proportional control on `x_m − x_s` (`k_v = 0`, as the
//! paper's "proportional controller gains") with equal master and slave gains `k_p`; the
//! operator's active force a random-phase multisine of 1 N RMS between 0.05 and 1 Hz (seed 7);
//! for contact a 0.1 kg weight (0.98 N) and a wall 5 mm ahead of the slave, 5000 N/m and
//! 10 N·s/m, without the arm (the weight replaces the operator). Base step 0.1 ms.
//!
//! **Stability.** A gain is unstable for a set-up when, released from a 1 mm offset with no
//! input, the slave's velocity does not decay: its peak over the last 20 % of an 8 s run is at
//! least 90 % of its peak over 30–50 % (an unbounded or a persistent oscillation — seed 002's
//! criterion "positions become unbounded or oscillate indefinitely"). The simulated limit is the
//! bisection of that test; the analysed limit is
//! [`teleop_model::sampled::max_stable_gain`] of the linear sampled loop (the contact loop with
//! the wall's stiffness as `Z_e`), and condition (9)'s gain `2 b_m b_s/((b_m + b_s) T)` is the
//! sufficient bound of the paper.

use crate::error::Result;
use crate::experiment::{significant, Cell, Control, Options, Report, Table};
use crate::robot_loop::{
    no_force, run as run_loop, PebControl, RobotLoop, RobotSetup, Wall, G, NO_ARM,
};
use crate::trajectory::{Multisine, Trajectory};
use teleop_model::params::{Environment, HumanImpedance, MasterSlave, PebGains};
use teleop_model::sampled::{max_stable_gain, GainMode, SampledSetup};

/// The protocol's parameters (see the [module documentation](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct PebSampling {
    /// The robots.
    pub robots: MasterSlave,
    /// The operator's arm in free motion.
    pub arm: HumanImpedance,
    /// The hanging weight, kg.
    pub weight: f64,
    /// The wall.
    pub wall: Wall,
    /// The derivative gain, N·s/m (0: proportional control).
    pub kv: f64,
    /// Proportional gains tabulated, N/m.
    pub gains: Vec<f64>,
    /// Sampling periods, s.
    pub periods: Vec<f64>,
    /// Base step, s.
    pub dt: f64,
    /// Free-motion run length, s.
    pub free_duration: f64,
    /// Contact run length, s.
    pub contact_duration: f64,
    /// Stability-test run length, s.
    pub test_duration: f64,
    /// Seed of the operator's multisine.
    pub seed: u64,
}

impl PebSampling {
    /// The protocol of the module documentation (`quick`: fewer gains, shorter runs).
    pub fn new(quick: bool) -> Self {
        PebSampling {
            robots: MasterSlave {
                m_m: 0.2,
                b_m: 0.5,
                m_s: 1.0,
                b_s: 5.0,
            },
            arm: HumanImpedance {
                m_h: 0.1,
                b_h: 2.0,
                k_h: 50.0,
            },
            weight: 0.1,
            wall: Wall {
                position: 0.005,
                stiffness: 5000.0,
                damping: 10.0,
            },
            kv: 0.0,
            gains: if quick {
                vec![30.0, 300.0, 3000.0]
            } else {
                vec![10.0, 30.0, 100.0, 300.0, 1000.0, 3000.0, 10000.0]
            },
            periods: vec![1e-3, 1e-2],
            dt: 1e-4,
            free_duration: if quick { 3.0 } else { 10.0 },
            contact_duration: if quick { 3.0 } else { 5.0 },
            test_duration: 8.0,
            seed: 7,
        }
    }

    /// The operator's force in free motion.
    pub fn force(&self) -> Result<Trajectory> {
        Ok(Trajectory::Multisine(Multisine::random(
            self.seed, 1.0, 0.05, 1.0, 8,
        )?))
    }

    /// The set-up at gain `kp` with `control`, free motion (`contact = false`: the arm, no
    /// wall, no weight) or hard contact (the weight, the wall, no arm).
    pub fn setup(&self, kp: f64, control: PebControl, contact: bool) -> RobotSetup {
        RobotSetup {
            robots: self.robots,
            gains: PebGains {
                kp_m: kp,
                kv_m: self.kv,
                kp_s: kp,
                kv_s: self.kv,
                n_p: 1.0,
            },
            arm: if contact { NO_ARM } else { self.arm },
            weight: if contact { self.weight } else { 0.0 },
            wall: contact.then_some(self.wall),
            control,
            dt: self.dt,
        }
    }

    /// The analysis' set-up of the linear loop matching [`PebSampling::setup`] at `period`:
    /// in contact the weight is the arm's mass and the wall is `Z_e`.
    pub fn sampled_setup(&self, period: f64, contact: bool) -> SampledSetup {
        SampledSetup {
            robots: self.robots,
            human: if contact {
                HumanImpedance {
                    m_h: self.weight,
                    b_h: 0.0,
                    k_h: 0.0,
                }
            } else {
                self.arm
            },
            env: if contact {
                Environment {
                    k_e: self.wall.stiffness,
                    b_e: self.wall.damping,
                }
            } else {
                Environment { k_e: 0.0, b_e: 0.0 }
            },
            n_p: 1.0,
            dt: period,
            lag: 0,
        }
    }

    /// Whether the loop at gain `kp` fails to settle (see the [module documentation](self)):
    /// released from a 1 mm master offset (free motion) or from resting on the wall with a
    /// 1 mm master offset (contact), with no operator force.
    pub fn unstable(&self, kp: f64, control: PebControl, contact: bool) -> Result<bool> {
        let setup = self.setup(kp, control, contact);
        let mut lp = RobotLoop::new(&setup)?;
        if contact {
            // at the wall, the weight's force balanced by the master controller, then offset
            let xs = self.wall.position + self.weight * G / self.wall.stiffness;
            lp.set_state([xs + self.weight * G / kp + 1e-3, 0.0, xs, 0.0]);
        } else {
            lp.set_state([1e-3, 0.0, 0.0, 0.0]);
        }
        let n = (self.test_duration / self.dt).round() as usize;
        let (w1, w2, w3) = (3 * n / 10, n / 2, 4 * n / 5);
        let (mut a1, mut a2) = (0.0f64, 0.0f64);
        for k in 0..n {
            let v = lp.step(0.0).v_s;
            if !v.is_finite() {
                return Ok(true);
            }
            if (w1..w2).contains(&k) {
                a1 = a1.max(v.abs());
            } else if k >= w3 {
                a2 = a2.max(v.abs());
            }
        }
        Ok(a2 >= 0.9 * a1 && a2 > 0.0)
    }

    /// The largest gain at which [`PebSampling::unstable`] is false, by bisection between
    /// `lo` (stable) and `hi` (unstable) to 0.5 % — `None` when the bracket does not hold.
    pub fn simulated_limit(
        &self,
        control: PebControl,
        contact: bool,
        lo: f64,
        hi: f64,
    ) -> Result<Option<f64>> {
        if self.unstable(lo, control, contact)? || !self.unstable(hi, control, contact)? {
            return Ok(None);
        }
        let (mut lo, mut hi) = (lo, hi);
        while hi - lo > 5e-3 * lo {
            let mid = (lo * hi).sqrt();
            if self.unstable(mid, control, contact)? {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Ok(Some(lo))
    }
}

fn controls(p: &PebSampling) -> Vec<PebControl> {
    let mut c = vec![PebControl::Continuous];
    c.extend(
        p.periods
            .iter()
            .map(|&period| PebControl::Sampled { period }),
    );
    c
}

/// Run the protocol (the experiment registry's entry).
pub fn run(opts: &Options, ctl: &Control<'_>) -> Result<Report> {
    let p = PebSampling::new(opts.quick);
    let mut report = Report::new(
        "peb-sampling",
        "seed 002 §6: analog vs sampled PEB — tracking against gain, hard contact, stability limit",
        "robot PEB loop with wall contact and a hanging weight (teleop_sim::robot_loop), exact \
         per contact mode at a 0.1 ms base step",
    );
    report.quantities(
        "robots",
        &[
            ("m_m", p.robots.m_m, "kg"),
            ("b_m", p.robots.b_m, "N s/m"),
            ("m_s", p.robots.m_s, "kg"),
            ("b_s", p.robots.b_s, "N s/m"),
        ],
        "",
    );
    report.quantities(
        "arm (free motion)",
        &[
            ("m_h", p.arm.m_h, "kg"),
            ("b_h", p.arm.b_h, "N s/m"),
            ("k_h", p.arm.k_h, "N/m"),
        ],
        "",
    );
    report.quantities(
        "controller",
        &[("k_v", p.kv, "N s/m")],
        "equal master/slave PD on x_m - x_s, k_p as tabulated; sampled: backward difference \
         (seed 002 eq. 8) with ZOH",
    );
    report.quantities(
        "operator force (free motion)",
        &[("seed", p.seed as f64, "")],
        "multisine 1 N RMS, 0.05-1 Hz, 8 components",
    );
    report.quantities(
        "hard contact",
        &[
            ("weight", p.weight, "kg"),
            ("weight force", p.weight * G, "N"),
            ("wall position", p.wall.position, "m"),
            ("wall stiffness", p.wall.stiffness, "N/m"),
            ("wall damping", p.wall.damping, "N s/m"),
        ],
        "no arm",
    );
    report.quantities(
        "runs",
        &[
            ("free motion", p.free_duration, "s"),
            ("contact", p.contact_duration, "s"),
            ("stability test", p.test_duration, "s"),
            ("base step", p.dt, "s"),
        ],
        "",
    );
    let ctrls = controls(&p);
    let labels: Vec<String> = ctrls.iter().map(|c| c.label()).collect();
    let force = p.force()?;
    let total = 2 * p.gains.len() * ctrls.len() + 2 * p.periods.len();
    let mut done = 0;
    let tick = |done: &mut usize| {
        *done += 1;
        (ctl.progress)(*done, total);
    };

    // free motion (Figs 8-9)
    let mut cols: Vec<String> = vec!["k_p (N/m)".into()];
    cols.extend(labels.iter().map(|l| format!("RMS x_m-x_s {l} (mm)")));
    cols.extend(labels.iter().map(|l| format!("norm {l} (mm)")));
    let colrefs: Vec<&str> = cols.iter().map(String::as_str).collect();
    let mut free = Table::new(
        "free_motion",
        "free motion under the operator's hand (seed 002 Figs 8-9): position tracking error; \
         norm = Euclidean norm of the error sampled every 10 ms",
        &colrefs,
    );
    let mut cols: Vec<String> = vec!["k_p (N/m)".into(), "m_w g / k_p (mm)".into()];
    cols.extend(labels.iter().map(|l| format!("steady error {l} (mm)")));
    let colrefs: Vec<&str> = cols.iter().map(String::as_str).collect();
    let mut contact = Table::new(
        "hard_contact",
        "hard contact under the hanging weight (seed 002 Fig. 11): mean |x_m - x_s| over the \
         last 20 % of the run",
        &colrefs,
    );
    for &kp in &p.gains {
        if ctl.cancelled() {
            report.interrupted = true;
            break;
        }
        let mut rms = vec![];
        let mut norm = vec![];
        let mut steady = vec![];
        for &c in &ctrls {
            if p.unstable(kp, c, false)? {
                rms.push(Cell::from("unstable"));
                norm.push(Cell::from("unstable"));
            } else {
                let m = run_loop(&p.setup(kp, c, false), &force, p.free_duration)?.metrics(1.0)?;
                rms.push(significant(m.rms_error * 1e3, 4).into());
                norm.push(significant(m.euclidean_norm * 1e3, 4).into());
            }
            tick(&mut done);
            if p.unstable(kp, c, true)? {
                steady.push(Cell::from("unstable"));
            } else {
                let m = run_loop(&p.setup(kp, c, true), &no_force(), p.contact_duration)?
                    .metrics(1.0)?;
                steady.push(significant(m.final_error * 1e3, 4).into());
            }
            tick(&mut done);
        }
        let mut row = vec![Cell::Num(kp)];
        row.extend(rms);
        row.extend(norm);
        free.push(row);
        let mut row = vec![
            Cell::Num(kp),
            significant(p.weight * G / kp * 1e3, 4).into(),
        ];
        row.extend(steady);
        contact.push(row);
    }

    // stability limits
    let mut limits = Table::new(
        "stability_limit",
        "largest stable k_p (N/m) of the sampled loop: simulated (bisection of the settling \
         test), analysed (teleop_model::sampled::max_stable_gain) and seed 002 condition (9) \
         (sufficient); the continuous loop is stable at every gain",
        &[
            "T (ms)",
            "free: simulated",
            "free: analysed",
            "contact: simulated",
            "contact: analysed",
            "off the wall: analysed",
            "condition (9)",
        ],
    );
    for &period in &p.periods {
        if ctl.cancelled() {
            report.interrupted = true;
            break;
        }
        let mut row = vec![Cell::Num(period * 1e3)];
        let mut c9 = None;
        for contact in [false, true] {
            let analysed =
                max_stable_gain(&p.sampled_setup(period, contact), GainMode::Kp { kv: p.kv })
                    .map_err(|e| crate::error::SimError::Invalid(e.to_string()))?;
            c9 = analysed.condition9_gain;
            let simulated = match analysed.gain {
                Some(g) => {
                    p.simulated_limit(PebControl::Sampled { period }, contact, 0.5 * g, 2.0 * g)?
                }
                None => None,
            };
            row.push(simulated.map_or(Cell::from("none found"), |g| significant(g, 4).into()));
            row.push(
                analysed
                    .gain
                    .map_or(Cell::from("none"), |g| significant(g, 4).into()),
            );
            tick(&mut done);
        }
        // off the wall the contact loop is the free loop with the weight and without the arm
        let off = SampledSetup {
            env: Environment { k_e: 0.0, b_e: 0.0 },
            ..p.sampled_setup(period, true)
        };
        let off = max_stable_gain(&off, GainMode::Kp { kv: p.kv })
            .map_err(|e| crate::error::SimError::Invalid(e.to_string()))?;
        row.push(
            off.gain
                .map_or(Cell::from("none"), |g| significant(g, 4).into()),
        );
        row.push(c9.map_or(Cell::from("none"), |g| significant(g, 4).into()));
        limits.push(row);
    }
    report.tables = vec![free, contact, limits];
    report.notes = vec![
        "The paper's gains (1, 10, 20 digital; 1, 20, 80 analog) are in its hardware's units and \
         its plant is not published: compare trends, not digits (docs/seed-notes.md)."
            .into(),
        "As in the paper, larger gains track better in free motion and against the wall, and \
         only the sampled loops have a gain limit, lower at 10 ms than at 1 ms; against the wall \
         the error is the weight over the gain (m_w g / k_p), so the analog loop's unlimited \
         gain buys the accuracy the sampled one cannot reach."
            .into(),
        "Condition (9) is sufficient for every passive termination; the exact limit for these \
         terminations is larger. In free motion the simulated limit is the analysed one (to the \
         settling test's resolution: near the limit the decay is too slow to see in 8 s). In \
         contact the simulated limit is below the linear contact loop's: released with a 1 mm \
         offset, the slave loses contact, and off the wall the loop is the weight's free loop \
         (no arm, no wall: 'off the wall: analysed'), unstable above its own limit (at 1 ms far \
         lower); between the limits whether the loop settles on the wall or keeps bouncing \
         (seed 002: 'oscillate indefinitely') depends on the size of the disturbance."
            .into(),
    ];
    Ok(report)
}
