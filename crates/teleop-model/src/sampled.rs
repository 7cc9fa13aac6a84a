//! Stability of sampled-data PEB teleoperation (seed 002 §3.2): the sampled closed loop for
//! given terminations, the largest stable control gain for a sampling period, the longest
//! stable period for given gains, and the sufficient condition of seed 002 eq. (9).
//!
//! ## The sampled closed loop
//! [`sampled_peb_closed_loop`] is exact at the sampling instants (ZOH outputs on continuous
//! bodies), so the sampled-data loop is asymptotically stable iff every eigenvalue of its state
//! matrix lies inside the unit circle. With no stiffness to ground at either port
//! (`k_h = k_e = 0`) the two robots can drift together: `(x_m, x_s) = (1, n_p)`, `v = 0` is an
//! equilibrium for every gain, an eigenvalue exactly at `z = 1`. That *neutral mode* is reported
//! apart and the verdict is taken on the remaining eigenvalues (it is neither a decaying nor a
//! growing mode; docs/seed-notes.md discusses the same situation in seed 000).
//!
//! ## Largest stable gain: root-locus crossings
//! With equal master and slave controllers (as in eq. (9)) the loop is single-input: the common
//! controller output `c = C(z) e` drives `u_m = −c`, `u_s = c`, and with the plant `P(z) = e/c`
//! ([`sampled_peb_loop`]) the characteristic polynomial is `p(z) = d_C d_P − n_C n_P`. The gain
//! enters affinely, `p = p₀ + K p₁`, either as
//! * [`GainMode::Kp`]: `K = k_p` with `k_v` fixed, `n_C = k_v (z − 1) + K T z`, `d_C = T z`; or
//! * [`GainMode::Scale`]: `K` scales both, `n_C = K ((k_p T + k_v) z − k_v)`: the paper's
//!   "control gain" read as a common factor of the PD.
//!
//! Stability can change only at a gain where a root crosses the unit circle, `p₀(z) + K p₁(z)
//! = 0` with `|z| = 1` and `K` real: there `p₀ p̄₁` is real, i.e. `z` is a root on the unit
//! circle of `q(z) = p₀(z) p₁*(z) − p₀*(z) p₁(z)` with `p*(z) = z^N p(1/z)` (the reversed
//! polynomial; on `|z| = 1`, `conj p(z) = z^{−N} p*(z)` for real coefficients). The crossing
//! gains `K = −p₀(z)/p₁(z)` are all the gains where stability can change; the eigenvalues of the
//! full closed loop between consecutive crossings decide which interval is stable (no
//! monotonicity is assumed). The first crossing out of the stable interval at small gains is the
//! limit; it is then refined by bisection of `ρ(K) − 1` (spectral radius of the full closed loop,
//! neutral mode excluded) to `10⁻¹⁰` relative.
//!
//! ## With a channel delay of `d ≥ 1` periods
//! The master controller acts on `e_m = n_p x_m − z^{−d} x_s`, the slave's on
//! `e_s = n_p z^{−d} x_m − x_s` ([`crate::peb`]), so the loop is no longer single-input. With
//! `G_m(z)`, `G_s(z)` the ZOH transfers from each controller force to its body's position
//! (terminations merged; `u_m = −C e_m`, `u_s = C e_s`), the errors obey `(I + C M) e = 0` with
//! `M = [[n_p G_m, z^{−d} G_s], [n_p z^{−d} G_m, G_s]]`, so the characteristic equation is
//!
//! ```text
//!   det(I + C M) = 1 + C (n_p G_m + G_s) + C² n_p G_m G_s (1 − z^{−2d}) = 0,
//! ```
//!
//! quadratic in the controller `C(z)` (at `d = 0` it is the single-input `1 − C P` above). A
//! crossing is a `z = e^{jθ}` where one of its two roots `C` gives a real positive `K`
//! (`K = C T z/((k_p T + k_v) z − k_v)` in [`GainMode::Scale`], `K = C − k_v (z − 1)/(T z)` in
//! [`GainMode::Kp`]). [`max_stable_gain`] follows both roots over `θ ∈ (0, π]` on a grid fine
//! enough for the phase `2dθ` of the delay (`4000 + 400 d` uniform points and 2000 logarithmic
//! ones from `10⁻⁷ π`), locates each sign change of `Im K` by bisection in `θ`, takes `z = −1`
//! (where the roots are real) as a candidate too, and from there proceeds as without delay: the
//! eigenvalues of the full closed loop (`6 + 2d` states) just past each candidate decide, and
//! the limit is refined by bisection of the spectral radius. Condition (9) is a result for the
//! undelayed loop and is not evaluated with delay. [`max_stable_period`] is not defined with a
//! delay (the period would change the delay's number of periods) and is an error.
//!
//! ## Longest stable period
//! The period does not enter affinely, so [`max_stable_period`] scans `T` geometrically (×1.05)
//! from `10⁻⁶` s until the loop is unstable and bisects `ρ(T) − 1` to `10⁻¹⁰` relative; it then
//! checks 40 periods up to ten times the limit and reports whether stability returns
//! (`restabilises`), so a non-monotone case is flagged, not hidden.
//!
//! ## Condition (9)
//! Jazayeri & Tavakoli (2013) give, for equal backward-difference PD controllers, the
//! *sufficient* absolute-stability condition `b_m b_s/(b_m + b_s) > k_p T/2 + k_v` (seed 002
//! eq. (9)), valid for all passive terminations; the exact limit for given terminations
//! ([`max_stable_gain`]) can only be larger.

use crate::error::{ModelError, Result};
use crate::params::{Environment, HumanImpedance, MasterSlave, PebGains};
use crate::peb::{
    peb_two_port, sampled_peb_closed_loop_delayed, sampled_peb_loop, terminated_bodies, Body,
};
use crate::twoport::Llewellyn;
use num_complex::Complex64 as C64;
use teleop_lti::{linalg, Discretization, Poly, Ss, Tf};

/// A sampled PEB set-up: robots, terminations, position ratio and sampling period.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SampledSetup {
    /// Master and slave masses and dampings.
    pub robots: MasterSlave,
    /// The operator's arm at the master.
    pub human: HumanImpedance,
    /// The environment at the slave.
    pub env: Environment,
    /// Position ratio n_p.
    pub n_p: f64,
    /// Sampling period T, s.
    pub dt: f64,
    /// One-way channel delay in whole sampling periods `d` (each direction; `τ = d T`).
    pub lag: usize,
}

impl SampledSetup {
    /// Whether the loop has the neutral drift mode (`k_h = k_e = 0`).
    pub fn has_neutral_mode(&self) -> bool {
        self.human.k_h == 0.0 && self.env.k_e == 0.0
    }

    /// Equal master and slave gains `kp`, `kv` with this set-up's `n_p`.
    pub fn equal_gains(&self, kp: f64, kv: f64) -> PebGains {
        PebGains {
            kp_m: kp,
            kv_m: kv,
            kp_s: kp,
            kv_s: kv,
            n_p: self.n_p,
        }
    }
}

/// Stability of a sampled closed loop.
#[derive(Debug, Clone, PartialEq)]
pub struct SampledStability {
    /// Eigenvalues of the closed loop, neutral mode excluded.
    pub eigenvalues: Vec<C64>,
    /// The neutral mode (eigenvalue at `z = 1`) when there is one.
    pub neutral_modes: Vec<C64>,
    /// Spectral radius of the remaining eigenvalues.
    pub spectral_radius: f64,
    /// `ρ < 1`.
    pub stable: bool,
    /// Stability margin `1 − ρ` (negative when unstable).
    pub margin: f64,
}

/// Eigenvalues of `sys.a()` with the neutral mode split off when `neutral` is set.
fn classify(sys: &Ss, neutral: bool) -> Result<SampledStability> {
    let mut eig = linalg::eigenvalues(sys.a().as_ref())?;
    let mut neutral_modes = vec![];
    if neutral && !eig.is_empty() {
        let (k, d) = eig
            .iter()
            .enumerate()
            .map(|(k, z)| (k, (z - 1.0).norm()))
            .fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
        if d > 1e-6 {
            return Err(ModelError::Invalid(format!(
                "expected a neutral mode at z = 1, nearest eigenvalue is {} away",
                d
            )));
        }
        neutral_modes.push(eig.remove(k));
    }
    let rho = eig.iter().map(|z| z.norm()).fold(0.0, f64::max);
    Ok(SampledStability {
        eigenvalues: eig,
        neutral_modes,
        spectral_radius: rho,
        stable: rho < 1.0,
        margin: 1.0 - rho,
    })
}

/// Stability of the sampled PEB loop of `setup` with `gains` (master and slave gains may
/// differ; `gains.n_p` is used).
pub fn sampled_stability(setup: &SampledSetup, gains: &PebGains) -> Result<SampledStability> {
    let sys = sampled_peb_closed_loop_delayed(
        &setup.robots,
        gains,
        setup.dt,
        setup.lag,
        &setup.human,
        &setup.env,
    )?;
    classify(&sys, setup.has_neutral_mode())
}

/// Which gain [`max_stable_gain`] searches (master and slave gains equal, as in eq. (9)).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GainMode {
    /// The proportional gain `k_p` (N/m), with `k_v` (N·s/m) fixed.
    Kp {
        /// The fixed derivative gain.
        kv: f64,
    },
    /// A common factor `K` of both gains: `K k_p`, `K k_v`.
    Scale {
        /// The proportional gain at `K = 1`.
        kp: f64,
        /// The derivative gain at `K = 1`.
        kv: f64,
    },
}

impl GainMode {
    /// The equal gains `(k_p, k_v)` at the search gain `k`.
    pub fn gains(&self, k: f64) -> (f64, f64) {
        match *self {
            GainMode::Kp { kv } => (k, kv),
            GainMode::Scale { kp, kv } => (k * kp, k * kv),
        }
    }
}

/// The largest stable gain of a sampled PEB loop.
#[derive(Debug, Clone, PartialEq)]
pub struct MaxStableGain {
    /// The largest stable gain (`k_p` in N/m for [`GainMode::Kp`], the factor `K` for
    /// [`GainMode::Scale`]); `None` when no crossing destabilises the loop.
    pub gain: Option<f64>,
    /// Where the loop leaves the unit disc at the limit, `ω = arg z / T` (rad/s).
    pub crossing_frequency: Option<f64>,
    /// All positive crossing gains found (sorted).
    pub crossings: Vec<f64>,
    /// Condition (9) evaluated at the limit gain (it must fail there if it is sufficient).
    pub condition9_at_limit: Option<Condition9>,
    /// The largest gain condition (9) allows (`None` when it allows no positive gain).
    pub condition9_gain: Option<f64>,
}

/// Seed 002 eq. (9): `b_m b_s/(b_m + b_s) > k_p T/2 + k_v`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Condition9 {
    /// Left side `b_m b_s/(b_m + b_s)`, N·s/m.
    pub lhs: f64,
    /// Right side `k_p T/2 + k_v`, N·s/m.
    pub rhs: f64,
    /// `lhs > rhs`.
    pub holds: bool,
}

/// Evaluate the sufficient condition of seed 002 eq. (9) for equal gains `kp`, `kv` and period
/// `dt`.
pub fn condition9(robots: &MasterSlave, kp: f64, kv: f64, dt: f64) -> Result<Condition9> {
    robots.validate("robots")?;
    let lhs = if robots.b_m + robots.b_s > 0.0 {
        robots.b_m * robots.b_s / (robots.b_m + robots.b_s)
    } else {
        0.0
    };
    let rhs = kp * dt / 2.0 + kv;
    Ok(Condition9 {
        lhs,
        rhs,
        holds: lhs > rhs,
    })
}

/// The supremum of the gains that satisfy condition (9) in `mode`.
fn condition9_gain(setup: &SampledSetup, mode: GainMode) -> Result<Option<f64>> {
    let lhs = condition9(&setup.robots, 0.0, 0.0, setup.dt)?.lhs;
    Ok(match mode {
        GainMode::Kp { kv } => {
            let g = 2.0 * (lhs - kv) / setup.dt;
            (g > 0.0).then_some(g)
        }
        GainMode::Scale { kp, kv } => {
            let per = kp * setup.dt / 2.0 + kv;
            (per > 0.0 && lhs > 0.0).then_some(lhs / per)
        }
    })
}

/// `z^N p(1/z)` for `N ≥ deg p`.
fn reversed(p: &Poly, n: usize) -> Result<Poly> {
    let c = p.coeffs();
    let mut v = vec![0.0; n + 1 - c.len()];
    v.extend_from_slice(c);
    v.reverse();
    Ok(Poly::new(v)?)
}

/// `p₀`, `p₁` of the characteristic polynomial `p₀ + K p₁` (module documentation).
fn affine_charpoly(setup: &SampledSetup, mode: GainMode) -> Result<(Poly, Poly)> {
    let plant = sampled_peb_loop(&setup.robots, setup.n_p, setup.dt, &setup.human, &setup.env)?;
    let tf = plant.to_tf()?;
    let (np, dp) = (tf.num().clone(), tf.den().clone());
    let t = setup.dt;
    let tz = Poly::new(vec![t, 0.0])?;
    Ok(match mode {
        GainMode::Kp { kv } => {
            let zm1 = Poly::new(vec![kv, -kv])?;
            (tz.mul(&dp).sub(&zm1.mul(&np)), tz.mul(&np).scale(-1.0))
        }
        GainMode::Scale { kp, kv } => {
            let nc = Poly::new(vec![kp * t + kv, -kv])?;
            (tz.mul(&dp), nc.mul(&np).scale(-1.0))
        }
    })
}

/// Real positive gains where a root of `p₀ + K p₁` lies on the unit circle, with the angle of
/// that root.
fn crossings(p0: &Poly, p1: &Poly) -> Result<Vec<(f64, f64)>> {
    let n = p0.degree().max(p1.degree());
    let q = p0.mul(&reversed(p1, n)?).sub(&reversed(p0, n)?.mul(p1));
    if q.is_zero() {
        return Ok(vec![]);
    }
    let scale1 = p1.coeffs().iter().map(|c| c.abs()).fold(0.0, f64::max);
    let mut out: Vec<(f64, f64)> = vec![];
    for z in q.roots()? {
        if (z.norm() - 1.0).abs() > 1e-6 {
            continue;
        }
        let z = z / z.norm();
        let b = p1.eval(z);
        if b.norm() <= 1e-9 * scale1 {
            continue; // a common root of p₀ and p₁ (the neutral mode): not a crossing
        }
        let k = -p0.eval(z) / b;
        if k.re > 0.0
            && k.im.abs() <= 1e-6 * k.re
            && !out.iter().any(|(g, _)| (g - k.re).abs() <= 1e-9 * k.re)
        {
            out.push((k.re, z.arg().abs()));
        }
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// The largest gain for which the sampled PEB loop of `setup` is stable, with equal master and
/// slave gains (root-locus crossings, then bisection of the spectral radius; module
/// documentation).
///
/// Errors: invalid parameters; the loop is unstable already at small gains
/// ([`ModelError::Invalid`]).
pub fn max_stable_gain(setup: &SampledSetup, mode: GainMode) -> Result<MaxStableGain> {
    let cands = if setup.lag == 0 {
        let (p0, p1) = affine_charpoly(setup, mode)?;
        crossings(&p0, &p1)?
    } else {
        delayed_crossings(setup, mode)?
    };
    let rho = |k: f64| -> Result<f64> {
        let (kp, kv) = mode.gains(k);
        Ok(sampled_stability(setup, &setup.equal_gains(kp, kv))?.spectral_radius)
    };
    let small = cands.first().map_or(1.0, |c| 0.5 * c.0);
    if rho(small)? >= 1.0 {
        return Err(ModelError::Invalid(format!(
            "the sampled loop is unstable already at the small gain {small}"
        )));
    }
    // condition (9) is a result for the undelayed loop
    let c9 = if setup.lag == 0 {
        condition9_gain(setup, mode)?
    } else {
        None
    };
    let mut limit = None;
    for (i, &(k, theta)) in cands.iter().enumerate() {
        // just past the crossing (before the next one): a root that crosses outwards makes
        // the loop unstable there, a root that only touches the circle does not
        let above = cands
            .get(i + 1)
            .map_or(2.0 * k, |c| 0.5 * (k + c.0))
            .min(k * (1.0 + 1e-5));
        if rho(above)? >= 1.0 {
            limit = Some((k, theta));
            break;
        }
    }
    let Some((k, theta)) = limit else {
        return Ok(MaxStableGain {
            gain: None,
            crossing_frequency: None,
            crossings: cands.iter().map(|c| c.0).collect(),
            condition9_at_limit: None,
            condition9_gain: c9,
        });
    };
    // refine: ρ(lo) < 1 ≤ ρ(hi), bisection to 1e-10 relative
    let mut bracket = None;
    for rel in [1e-8, 1e-6, 1e-4, 1e-2] {
        let (lo, hi) = (k * (1.0 - rel), k * (1.0 + rel));
        if rho(lo)? < 1.0 && rho(hi)? >= 1.0 {
            bracket = Some((lo, hi));
            break;
        }
    }
    let (lo, hi) = bracket.ok_or_else(|| {
        ModelError::Invalid(format!(
            "the crossing gain {k} does not bracket the loss of stability (eigenvalues and \
             characteristic polynomial disagree)"
        ))
    })?;
    let gain = bisect_stable(lo, hi, &rho)?;
    let (kp, kv) = mode.gains(gain);
    Ok(MaxStableGain {
        gain: Some(gain),
        crossing_frequency: Some(theta / setup.dt),
        crossings: cands.iter().map(|c| c.0).collect(),
        condition9_at_limit: if setup.lag == 0 {
            Some(condition9(&setup.robots, kp, kv, setup.dt)?)
        } else {
            None
        },
        condition9_gain: c9,
    })
}

/// The ZOH transfer from the force on `body` to its position, period `dt`.
fn zoh_position(body: Body, dt: f64) -> Result<Tf> {
    let ss = body
        .to_ss(&[("u", 1.0)], "x", "v")?
        .c2d(dt, Discretization::Zoh)?;
    Ok(ss.select(&[0], &[0])?.to_tf()?)
}

/// The two roots `K` of the delayed characteristic equation at `z = e^{jθ}` (module
/// documentation), non-finite where a root is infinite.
struct DelayedLocus {
    g_m: Tf,
    g_s: Tf,
    n_p: f64,
    dt: f64,
    lag: f64,
    mode: GainMode,
}

impl DelayedLocus {
    fn roots(&self, theta: f64) -> [C64; 2] {
        let z = C64::from_polar(1.0, theta);
        let (gm, gs) = (self.g_m.eval(z), self.g_s.eval(z));
        let d2 = C64::from_polar(1.0, -2.0 * self.lag * theta);
        let a = self.n_p * gm * gs * (1.0 - d2);
        let b = self.n_p * gm + gs;
        // a C² + b C + 1 = 0 without cancellation: q = −(b ± √(b² − 4a))/2, C = q/a, 1/q
        let sq = (b * b - 4.0 * a).sqrt();
        let sq = if (b.conj() * sq).re >= 0.0 { sq } else { -sq };
        let q = -(b + sq) / 2.0;
        let t = self.dt;
        [q / a, 1.0 / q].map(|c| match self.mode {
            GainMode::Scale { kp, kv } => c * t * z / ((kp * t + kv) * z - kv),
            GainMode::Kp { kv } => c - kv * (z - 1.0) / (t * z),
        })
    }

    /// The roots at `theta` ordered to continue `prev` (nearest pairing).
    fn follow(&self, theta: f64, prev: [C64; 2]) -> [C64; 2] {
        let r = self.roots(theta);
        let dist = |x: C64, y: C64| {
            let d = (x - y).norm();
            if d.is_finite() {
                d
            } else {
                f64::INFINITY
            }
        };
        let straight = dist(r[0], prev[0]) + dist(r[1], prev[1]);
        let swapped = dist(r[1], prev[0]) + dist(r[0], prev[1]);
        if swapped < straight {
            [r[1], r[0]]
        } else {
            r
        }
    }
}

/// Positive real gains where a root of the delayed sampled loop (`setup.lag ≥ 1`) lies on the
/// unit circle, with the angle of that root (module documentation).
fn delayed_crossings(setup: &SampledSetup, mode: GainMode) -> Result<Vec<(f64, f64)>> {
    let (m, s) = terminated_bodies(&setup.robots, &setup.human, &setup.env)?;
    let locus = DelayedLocus {
        g_m: zoh_position(m, setup.dt)?,
        g_s: zoh_position(s, setup.dt)?,
        n_p: setup.n_p,
        dt: setup.dt,
        lag: setup.lag as f64,
        mode,
    };
    let pi = std::f64::consts::PI;
    let uniform = 4000 + 400 * setup.lag;
    let mut grid: Vec<f64> = (1..=uniform)
        .map(|i| pi * i as f64 / uniform as f64)
        .collect();
    grid.extend((0..2000).map(|i| pi * 10f64.powf(-7.0 + 7.0 * i as f64 / 2000.0)));
    grid.sort_by(f64::total_cmp);
    grid.dedup();
    let mut out: Vec<(f64, f64)> = vec![];
    let push = |k: C64, theta: f64, out: &mut Vec<(f64, f64)>| {
        if k.re.is_finite()
            && k.re > 0.0
            && k.im.abs() <= 1e-6 * k.re
            && !out.iter().any(|(g, _)| (g - k.re).abs() <= 1e-9 * k.re)
        {
            out.push((k.re, theta));
        }
    };
    // z = −1: real coefficients, a real root is a crossing
    for k in locus.roots(pi) {
        if k.im == 0.0 || k.im.abs() <= 1e-12 * k.norm() {
            push(C64::new(k.re, 0.0), pi, &mut out);
        }
    }
    let mut prev = locus.roots(grid[0]);
    for w in grid.windows(2) {
        let next = locus.follow(w[1], prev);
        for b in 0..2 {
            let (ka, kb) = (prev[b], next[b]);
            if !(ka.im.is_finite() && kb.im.is_finite()) || (ka.im > 0.0) == (kb.im > 0.0) {
                continue;
            }
            // bisection in θ along the branch
            let (mut lo, mut hi, mut klo) = (w[0], w[1], ka);
            for _ in 0..100 {
                let mid = 0.5 * (lo + hi);
                if mid <= lo || mid >= hi {
                    break;
                }
                let r = locus.roots(mid);
                let km = if (r[0] - klo).norm() <= (r[1] - klo).norm() {
                    r[0]
                } else {
                    r[1]
                };
                if (km.im > 0.0) == (klo.im > 0.0) {
                    lo = mid;
                    klo = km;
                } else {
                    hi = mid;
                }
            }
            push(klo, 0.5 * (lo + hi), &mut out);
        }
        prev = next;
    }
    out.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(out)
}

/// Bisection of `ρ(x) < 1` between a stable `lo` and an unstable `hi`, to `10⁻¹⁰` relative.
fn bisect_stable(mut lo: f64, mut hi: f64, rho: &dyn Fn(f64) -> Result<f64>) -> Result<f64> {
    while hi - lo > 1e-10 * hi {
        let mid = 0.5 * (lo + hi);
        if rho(mid)? < 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Ok(0.5 * (lo + hi))
}

/// The longest stable sampling period for given gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MaxStablePeriod {
    /// The longest stable period, s (`None` when stable up to 10 s).
    pub dt: Option<f64>,
    /// Whether some longer period (up to 10× the limit) is stable again.
    pub restabilises: bool,
}

/// The longest sampling period for which the sampled PEB loop is stable with `gains`
/// (geometric scan and bisection of the spectral radius; module documentation). `setup.dt` is
/// ignored.
///
/// Errors: invalid parameters; unstable already at `T = 10⁻⁶` s; a channel delay
/// (`setup.lag > 0`).
pub fn max_stable_period(setup: &SampledSetup, gains: &PebGains) -> Result<MaxStablePeriod> {
    if setup.lag > 0 {
        return Err(ModelError::Invalid(format!(
            "not searched: with a channel delay of {} periods a longer period would change \
             the delay's number of periods",
            teleop_lti::message::count(setup.lag as u64)
        )));
    }
    let rho = |dt: f64| -> Result<f64> {
        let s = SampledSetup { dt, ..*setup };
        Ok(sampled_stability(&s, gains)?.spectral_radius)
    };
    let mut lo = 1e-6;
    if rho(lo)? >= 1.0 {
        return Err(ModelError::Invalid(
            "the sampled loop is unstable already at T = 1e-6 s".into(),
        ));
    }
    let mut hi = None;
    while lo < 10.0 {
        let next = lo * 1.05;
        if rho(next)? >= 1.0 {
            hi = Some(next);
            break;
        }
        lo = next;
    }
    let Some(hi) = hi else {
        return Ok(MaxStablePeriod {
            dt: None,
            restabilises: false,
        });
    };
    let limit = bisect_stable(lo, hi, &rho)?;
    let mut restabilises = false;
    for i in 1..=40 {
        let dt = limit * 10f64.powf(i as f64 / 40.0);
        if rho(dt)? < 1.0 {
            restabilises = true;
            break;
        }
    }
    Ok(MaxStablePeriod {
        dt: Some(limit),
        restabilises,
    })
}

/// If the master and slave controllers are proportional, `C_m = α C_s` with `α > 0`
/// (`kp_m = α kp_s`, `kv_m = α kv_s`, all positive), the ratio `α`.
pub fn controller_ratio(gains: &PebGains) -> Option<f64> {
    let pos = [gains.kp_m, gains.kv_m, gains.kp_s, gains.kv_s]
        .iter()
        .all(|g| *g > 0.0 && g.is_finite());
    if !pos {
        return None;
    }
    let (a, b) = (gains.kp_m / gains.kp_s, gains.kv_m / gains.kv_s);
    ((a - b).abs() <= 1e-12 * a.max(b)).then_some(a)
}

/// Llewellyn's test of the continuous PEB teleoperator (delay `tau`) over the grid `w`
/// (seed 002 §3.2: absolutely stable for positive gains with `C_m/C_s` constant, Tavakoli &
/// Aziminejad 2007).
pub fn continuous_peb_llewellyn(
    robots: &MasterSlave,
    gains: &PebGains,
    tau: f64,
    w: &[f64],
) -> Result<Llewellyn> {
    Ok(peb_two_port(robots, gains, tau)?.hybrid(w)?.llewellyn())
}
