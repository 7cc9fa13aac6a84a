//! Task-dependent performance objectives, the feasibility test of Table II and the prioritised
//! measures Q_β of seed 003 eqs. (16)–(23).
//!
//! A TDPO is the four lower bounds β′₁ (force error ≤ 1/β′₁), β′₂ (position error ≤ 1/β′₂),
//! β′_zh, β′_ze (the human and environment uncertainty sizes to be robust to), §III-B. A value of
//! β is **feasible** when the synthesis finds a controller whose closed loop `T(β)` is stable with
//! `‖T(β)‖_μ ≤ 1` (eq. (11)), as certified by [`Analysis::verdict`].
//!
//! **Feasibility types** (Table II, with the corrected inequality of docs/seed-notes.md — the paper's
//! "if ‖T′‖_μ > 1 … feasible" is inverted; feasible means ‖T′‖_μ ≤ 1):
//! * type 1: `T(β′₁, β′₂, β′_zh, β′_ze)` is feasible;
//! * type 2: it is not, but `T(β₁, β₂, β′_zh, β′_ze)` is for some `β₁ < β′₁`, `β₂ < β′₂` —
//!   tested at the relaxed `β_i = r β′_i` ([`QcOptions::relax`], default r = 1e-3: bounds a
//!   thousand times looser);
//! * type 3: not even the relaxed objective is feasible: stability with the required margins
//!   cannot be guaranteed.
//!
//! **Prioritised measures** (eqs. (16)–(23)). Feasibility is monotone in each β (a larger β only
//! scales rows of `T` up, so a controller that works for β works for every smaller β), so the
//! minimum of eq. (16) over `β₂ ≥ β′₂, …` is attained at `β₂ = β′₂, …`, and
//! `Q_β1 = 1/β₁*` with `β₁* = max{β₁ : T(β₁, β′₂, β′_zh, β′_ze) feasible}`. Eqs. (20)–(23) then
//! maximise the next β in the priority order with the earlier ones fixed at their optimum:
//! `β₂* = max{β₂ : T(β₁*, β₂, β′_zh, β′_ze) feasible}`, and so on. Each maximum is found by
//! expanding from the feasible lower bound by [`QcOptions::grow`] until infeasible, then
//! geometric bisection to `β_hi/β_lo ≤ 1 + rel_tol`; the reported β* is the *certified* β_lo
//! (the next measure is computed at it). Because β₁* is approached from the feasible side, β₂* is
//! above β′₂ only where the feasible region's boundary is flat in β₁ (Fig. 5(a)); how far above
//! depends on `rel_tol` — reported, not hidden.

use crate::error::{invalid, Result};
use crate::model::{Betas, QcPlant};
use crate::synthesis::{Analysis, Synthesis, Verdict};
use serde::{Deserialize, Serialize};
use std::fmt;

/// A task-dependent performance objective: the minimum bounds of §III-B.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Tdpo {
    /// β′₁: the force error must be ≤ 1/β′₁ (N).
    pub b1: f64,
    /// β′₂: the position error must be ≤ 1/β′₂.
    pub b2: f64,
    /// β′_zh: robustness to this relative human-impedance uncertainty.
    pub bzh: f64,
    /// β′_ze: robustness to this relative environment-impedance uncertainty.
    pub bze: f64,
}

impl Tdpo {
    /// The TDPO as the β of [`QcPlant::scaled`].
    pub fn betas(&self) -> Betas {
        Betas {
            b1: self.b1,
            b2: self.b2,
            bzh: self.bzh,
            bze: self.bze,
        }
    }

    /// Errors unless every bound is positive and finite.
    pub fn check(&self) -> Result<()> {
        for (v, n) in [
            (self.b1, "tdpo.beta1"),
            (self.b2, "tdpo.beta2"),
            (self.bzh, "tdpo.beta_zh"),
            (self.bze, "tdpo.beta_ze"),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(invalid(
                    n,
                    format!(
                        "must be positive and finite, got {}",
                        teleop_lti::error::compact(v)
                    ),
                ));
            }
        }
        Ok(())
    }
}

/// One of the four β of a TDPO.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Measure {
    /// β₁, force tracking (Q_β1, eq. (16)).
    Force,
    /// β₂, position tracking (Q_β2, eq. (17)).
    Position,
    /// β_zh, human-impedance uncertainty (Q_βzh, eq. (18)).
    Human,
    /// β_ze, environment-impedance uncertainty (Q_βze, eq. (19)).
    Environment,
}

impl Measure {
    /// Name used in reports and files (`"force"`, …).
    pub fn name(self) -> &'static str {
        match self {
            Measure::Force => "force",
            Measure::Position => "position",
            Measure::Human => "human",
            Measure::Environment => "environment",
        }
    }

    /// The measure of a name (as [`Measure::name`]).
    pub fn parse(s: &str) -> Option<Measure> {
        [
            Measure::Force,
            Measure::Position,
            Measure::Human,
            Measure::Environment,
        ]
        .into_iter()
        .find(|m| m.name() == s.trim())
    }

    fn get(self, b: &Betas) -> f64 {
        match self {
            Measure::Force => b.b1,
            Measure::Position => b.b2,
            Measure::Human => b.bzh,
            Measure::Environment => b.bze,
        }
    }

    fn set(self, b: &mut Betas, v: f64) {
        match self {
            Measure::Force => b.b1 = v,
            Measure::Position => b.b2 = v,
            Measure::Human => b.bzh = v,
            Measure::Environment => b.bze = v,
        }
    }
}

impl fmt::Display for Measure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// The classes of Table II.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum FeasibilityType {
    /// Type 1: the TDPO is feasible; quantitative comparison is possible.
    #[serde(rename = "1")]
    Feasible,
    /// Type 2: not feasible, but feasible when the performance bounds are relaxed.
    #[serde(rename = "2")]
    Relaxable,
    /// Type 3: not feasible; stability with the TDPO's margins is not guaranteed.
    #[serde(rename = "3")]
    Unstabilisable,
}

impl FeasibilityType {
    /// 1, 2 or 3.
    pub fn number(self) -> u8 {
        match self {
            FeasibilityType::Feasible => 1,
            FeasibilityType::Relaxable => 2,
            FeasibilityType::Unstabilisable => 3,
        }
    }
}

/// Options of the QC evaluation.
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct QcOptions {
    /// The priority order of eqs. (20)–(23); the measures listed are computed in this order
    /// (a prefix is allowed, e.g. `[Force]` for Q_β1 only). Default: force, position.
    pub priority: Vec<Measure>,
    /// Relative tolerance of each bisection: stop when `β_hi/β_lo ≤ 1 + rel_tol`. Default 0.02.
    pub rel_tol: f64,
    /// Expansion factor while searching for an infeasible upper β: the first step from the
    /// certified lower end is `√grow`, squared after every feasible step. Default 4.
    pub grow: f64,
    /// Give up expanding above `max_factor × β′` (the reported β* is then a lower bound and
    /// `bounded` is false). Default 1e4.
    pub max_factor: f64,
    /// Relaxation factor of the type-2 test (module docs). Default 1e-3.
    pub relax: f64,
    /// The closed-loop analysis.
    pub analysis: Analysis,
}

impl Default for QcOptions {
    fn default() -> Self {
        QcOptions {
            priority: vec![Measure::Force, Measure::Position],
            rel_tol: 0.02,
            grow: 4.0,
            max_factor: 1e4,
            relax: 1e-3,
            analysis: Analysis::default(),
        }
    }
}

impl QcOptions {
    fn check(&self) -> Result<()> {
        if !(self.rel_tol > 0.0 && self.rel_tol < 1.0) {
            return Err(invalid(
                "rel_tol",
                format!(
                    "must lie in (0, 1), got {}",
                    teleop_lti::error::compact(self.rel_tol)
                ),
            ));
        }
        if !(self.grow > 1.0 && self.grow.is_finite()) {
            return Err(invalid(
                "grow",
                format!("must be > 1, got {}", teleop_lti::error::compact(self.grow)),
            ));
        }
        if self.max_factor.is_nan() || self.max_factor <= 1.0 {
            return Err(invalid(
                "max_factor",
                format!(
                    "must be > 1, got {}",
                    teleop_lti::error::compact(self.max_factor)
                ),
            ));
        }
        if !(self.relax > 0.0 && self.relax < 1.0) {
            return Err(invalid(
                "relax",
                format!(
                    "must lie in (0, 1), got {}",
                    teleop_lti::error::compact(self.relax)
                ),
            ));
        }
        let mut seen = std::collections::HashSet::new();
        if !self.priority.iter().all(|m| seen.insert(*m)) {
            return Err(invalid("priority", "lists a measure twice"));
        }
        Ok(())
    }
}

/// One evaluated β vector.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Trial {
    /// The β tried.
    pub betas: Betas,
    /// Whether the synthesis succeeded and the loop was certified (stable, μ ≤ 1).
    pub feasible: bool,
    /// Peak μ upper bound of the closed loop (∞ when unstable or when the synthesis failed).
    pub mu: f64,
}

/// The result of the feasibility test.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Feasibility {
    /// Table II's type.
    #[serde(rename = "type")]
    pub kind: FeasibilityType,
    /// ‖T′‖_μ at the TDPO with its controller (∞ when the synthesis failed).
    #[serde(with = "crate::float_json::any")]
    pub mu_tdpo: f64,
    /// ‖T′‖_μ at the relaxed TDPO (`None` when type 1).
    #[serde(with = "crate::float_json::option")]
    pub mu_relaxed: Option<f64>,
}

/// One maximised β (eqs. (20)–(23)).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MeasureResult {
    /// Which β.
    pub measure: Measure,
    /// β*: the largest certified-feasible value found.
    pub beta: f64,
    /// The smallest infeasible value found (`None` when the search stopped at the cap).
    pub beta_infeasible: Option<f64>,
    /// `Q = 1/β*` (the error bound: N for force, position units for position).
    #[serde(with = "crate::float_json::any")]
    pub q: f64,
    /// Certified bound on μ of the best controller's closed loop at β* (1: β* = β/μ̄ of a
    /// feasible trial, see [`QcOptions`] and the module docs).
    pub mu: f64,
    /// Whether an infeasible upper value was found (false: β* hit `max_factor × β′`).
    pub bounded: bool,
}

/// The QC of one system (one configuration and gear pair).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct QcResult {
    /// The feasibility test.
    pub feasibility: Feasibility,
    /// The measures in priority order (empty unless type 1).
    pub measures: Vec<MeasureResult>,
    /// The final β vector (the TDPO with every computed measure at its optimum).
    pub betas: Betas,
    /// Number of synthesis + analysis runs.
    pub evaluations: usize,
    /// The synthesis used.
    pub synthesis: String,
}

impl QcResult {
    /// The result for `m`, if computed.
    pub fn measure(&self, m: Measure) -> Option<&MeasureResult> {
        self.measures.iter().find(|r| r.measure == m)
    }
}

/// Synthesis and analysis of one β vector; a synthesis that fails (no H∞ solution, a broken
/// assumption at this β) counts as infeasible, with μ = ∞.
pub fn trial(
    plant: &QcPlant,
    betas: &Betas,
    synth: &dyn Synthesis,
    analysis: &Analysis,
) -> Result<Trial> {
    let p = plant.scaled(betas)?;
    let verdict = match synth.synthesize(&p, plant.blocks(), analysis) {
        Ok((_, v)) => v,
        Err(crate::QcError::Robust(_)) => Verdict::unstable(),
        Err(e) => return Err(e),
    };
    Ok(Trial {
        betas: *betas,
        feasible: verdict.feasible(),
        mu: verdict.mu,
    })
}

struct Runner<'a> {
    plant: &'a QcPlant,
    synth: &'a dyn Synthesis,
    opts: &'a QcOptions,
    count: usize,
}

impl Runner<'_> {
    fn run(&mut self, b: &Betas) -> Result<Trial> {
        self.count += 1;
        trial(self.plant, b, self.synth, &self.opts.analysis)
    }

    /// Maximise `m` from the feasible `base` (its value of `m` is the start) — module docs.
    ///
    /// A feasible trial at β with μ̄ < 1 certifies β/μ̄ as well, with the same controller:
    /// scaling rows of `T` by `k ≥ 1` scales the D-scaled bound `σ̄(D^½ S T D^-½)` by at most `k`
    /// (the diagonal row scaling `S` commutes with the block-diagonal D). So the lower end
    /// jumps to β/μ̄ after every feasible trial, and the search steps from there.
    fn maximise(&mut self, base: Betas, m: Measure, start: Trial) -> Result<MeasureResult> {
        let o = self.opts;
        let floor = m.get(&base);
        let cap = floor * o.max_factor;
        let lift = |beta: f64, mu: f64| if mu > 0.0 { beta / mu.max(1e-300) } else { cap };
        let mut lo = lift(floor, start.mu).min(cap).max(floor);
        let mut hi: Option<f64> = None;
        let mut b = base;
        let mut step = o.grow.sqrt().max(1.0 + 4.0 * o.rel_tol);
        let mut guard = 0;
        loop {
            guard += 1;
            let next = match hi {
                None if lo >= cap => break,
                None => (lo * step).min(cap),
                Some(h) if h / lo <= 1.0 + o.rel_tol => break,
                Some(h) => (lo * h).sqrt(),
            };
            if guard > 60 {
                break;
            }
            m.set(&mut b, next);
            let t = self.run(&b)?;
            if t.feasible {
                lo = lift(next, t.mu).min(cap).max(next);
                if let Some(h) = hi {
                    if lo >= h {
                        // the synthesis did better here than at h: h was not a true limit
                        hi = None;
                    }
                }
            } else {
                match hi {
                    None => {
                        hi = Some(next);
                        step = step.max(1.0 + 4.0 * o.rel_tol);
                    }
                    Some(_) => hi = Some(next),
                }
            }
            if hi.is_none() && t.feasible {
                step *= step; // accelerate while feasible
            }
        }
        Ok(MeasureResult {
            measure: m,
            beta: lo,
            beta_infeasible: hi,
            q: 1.0 / lo,
            mu: 1.0,
            bounded: hi.is_some(),
        })
    }
}

/// The QC procedure of §III-C for one plant: the feasibility test, then (type 1 only) the
/// prioritised measures in `opts.priority` order.
///
/// Errors: [`crate::QcError::Invalid`] for a bad TDPO or options; analysis failures propagate.
pub fn qc(
    plant: &QcPlant,
    tdpo: &Tdpo,
    synth: &dyn Synthesis,
    opts: &QcOptions,
) -> Result<QcResult> {
    tdpo.check()?;
    opts.check()?;
    let mut r = Runner {
        plant,
        synth,
        opts,
        count: 0,
    };
    let base = tdpo.betas();
    let t0 = r.run(&base)?;
    let feasibility = if t0.feasible {
        Feasibility {
            kind: FeasibilityType::Feasible,
            mu_tdpo: t0.mu,
            mu_relaxed: None,
        }
    } else {
        let relaxed = Betas {
            b1: base.b1 * opts.relax,
            b2: base.b2 * opts.relax,
            ..base
        };
        let t1 = r.run(&relaxed)?;
        Feasibility {
            kind: if t1.feasible {
                FeasibilityType::Relaxable
            } else {
                FeasibilityType::Unstabilisable
            },
            mu_tdpo: t0.mu,
            mu_relaxed: Some(t1.mu),
        }
    };
    let mut measures = Vec::new();
    let mut betas = base;
    if feasibility.kind == FeasibilityType::Feasible {
        let mut start = t0;
        for &m in &opts.priority {
            let res = r.maximise(betas, m, start)?;
            m.set(&mut betas, res.beta);
            start = Trial {
                betas,
                feasible: true,
                mu: res.mu,
            };
            measures.push(res);
        }
    }
    Ok(QcResult {
        feasibility,
        measures,
        betas,
        evaluations: r.count,
        synthesis: synth.name(),
    })
}
