//! Delay margin of a delay loop: the smallest common delay scale that destabilises it.
//!
//! The delays of the loop's channels scale with one parameter, `τ_i = c_i τ` (default
//! `c_i = 1`). With `M(s) = C (sI − A)⁻¹ B + D` the delay-channel transfer of the inner system
//! (external signals ignored; channels with `c_i = 0` closed statically first), a characteristic
//! root is on the imaginary axis at `s = jω` exactly when `det(I − M(jω) diag(e^{−jω c_i τ})) = 0`.
//!
//! For commensurate multipliers `c_i = c q_i` (`q_i` positive integers) put `μ = e^{jω c τ}` on
//! the unit circle: `μ^{q̄} v = Σ_{p=1}^{q̄} N_p μ^{q̄−p} v` with `N_p = M(jω) E_p`,
//! `E_p = diag(q_i = p)` and `q̄ = max q_i` — a polynomial eigenvalue problem in `μ` solved through
//! its companion linearisation of order `k q̄` (for equal delays this is just the eigenvalues of
//! `M(jω)`). A crossing frequency is an `ω > 0` where an eigenvalue has `|μ| = 1`, and then
//! `τ = (arg μ + 2πk) / (ω c)`, the smallest positive one being the candidate (the frequency-sweep
//! method of J. Chen, G. Gu, C. N. Nett, *A new method for computing delay margins for
//! stability of linear delay systems*, Systems & Control Letters 26, 1995, whose test is an
//! eigenvalue problem of the same pencil).
//!
//! **Finding the crossings.** The number of eigenvalues with `|μ(ω)| > 1` is evaluated on a
//! logarithmic grid densified around every pole `p` of `M` (at `|Im p|` and `|p|`, with offsets
//! from `|Re p|/10` to `8|Re p|`, where a lightly damped pole makes a narrow peak); between two
//! grid points where the count changes the crossing is bracketed and located by bisection to
//! `10⁻¹⁴` relative. The grid extends to `ω_max = ‖A‖ + ‖B‖‖C‖/(1 − ‖D‖)` (beyond which
//! `ρ(M(jω)) < 1` when `‖D‖ < 1`; 100 times the largest pole modulus otherwise) and down to
//! `10⁻⁵ min(1, |p|_min)`. A peak narrower than the densified grid, or a crossing below the
//! lowest frequency, would be missed; the count change is not a certificate of that.
//!
//! Each candidate is polished by Newton's method on `(τ, s)`: the root near `jω` of the
//! retarded DDE at `τ` ([`RetardedDde::refine_root`]) and `τ ← τ − Re s / Re(ds/dτ)`, where the
//! crossing direction `ds/dτ = −uᴴ ∂_τΔ v / uᴴ ∂_sΔ v` (`u`, `v` the left and right null vectors of
//! `Δ(jω, τ)`). At the margin `Re(ds/dτ) > 0` (the root moves into the right half-plane); the
//! verdicts at `0.99 τ*` and `1.01 τ*` are then checked by collocation ([`RetardedDde::spectrum`]).
//!
//! The delay-independent test: with `A` Hurwitz and the zero-delay loop stable,
//! `sup_ω max |μ(ω)| < 1` is sufficient for stability at every `τ ≥ 0`; its value is reported.

use crate::dde::{LoopBlocks, RetardedDde, SpectrumOptions, Stability};
use crate::delay::DelaySs;
use crate::domain::TimeDomain;
use crate::error::{LtiError, Result};
use crate::freq::FreqResp;
use crate::linalg::{eigenvalues, solve_complex};
use crate::ss::Ss;
use faer::Mat;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// Options of [`DelaySs::delay_margin`].
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct DelayMarginOptions {
    /// Delay multipliers `c_i ≥ 0` (`τ_i = c_i τ`), one per delay channel; `None` for all 1.
    /// The positive ones must be integer multiples of the smallest (within `10⁻⁹`).
    pub multipliers: Option<Vec<f64>>,
    /// Points of the logarithmic part of the frequency grid. Default 400.
    pub grid_points: usize,
    /// Check the verdicts at `0.99 τ*` and `1.01 τ*` by collocation. Default true.
    pub verify: bool,
    /// Options of the collocation used by the checks.
    pub spectrum: SpectrumOptions,
}

impl Default for DelayMarginOptions {
    fn default() -> Self {
        DelayMarginOptions {
            multipliers: None,
            grid_points: 400,
            verify: true,
            spectrum: SpectrumOptions::default(),
        }
    }
}

/// A crossing of the imaginary axis by a characteristic root.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// Crossing frequency `ω > 0` (rad/s): the root is at `jω`.
    pub frequency: f64,
    /// The smallest delay scale `τ > 0` (s) at which the root is there.
    pub tau: f64,
    /// `Re(ds/dτ)` at the crossing (1/s²): positive when the root moves to the right.
    pub direction: f64,
}

/// Result of [`DelaySs::delay_margin`].
#[derive(Debug, Clone)]
pub struct DelayMargin {
    /// The delay margin `τ*` (s): the smallest `τ > 0` with a characteristic root on the
    /// imaginary axis away from `s = 0`; `Some(0.0)` when the zero-delay loop is already unstable
    /// (or has imaginary-axis roots other than 0); `None` when no crossing exists (stable for
    /// every delay scale).
    pub margin: Option<f64>,
    /// The crossing frequency at the margin (rad/s).
    pub frequency: Option<f64>,
    /// `Re(ds/dτ)` at the margin (> 0: the root crosses from left to right).
    pub direction: Option<f64>,
    /// Verdict of the zero-delay loop (its exact poles).
    pub zero_delay: Stability,
    /// All crossings found, by increasing `τ`.
    pub crossings: Vec<Crossing>,
    /// `sup_ω max |μ(ω)|` over the grid (refined around its maximum): the spectral radius of
    /// `M(jω)` for equal delays.
    pub sup_spectral_radius: f64,
    /// The frequency of that supremum (rad/s).
    pub sup_frequency: f64,
    /// Whether `A` is Hurwitz.
    pub open_loop_stable: bool,
    /// The sufficient delay-independent condition: `A` Hurwitz, zero-delay loop stable and
    /// `sup_spectral_radius < 1`.
    pub delay_independent: bool,
    /// No root in the open right half-plane at `0.99 τ*` (collocation), when verified.
    pub stable_below: Option<bool>,
    /// Some root in the open right half-plane at `1.01 τ*` (collocation), when verified.
    pub unstable_above: Option<bool>,
}

/// The delay-channel transfer and the integer exponents of the commensurate delays.
struct Pencil {
    resp: FreqResp,
    m: Mat<C64>,
    q: Vec<usize>,
    qmax: usize,
    comp: Mat<C64>,
}

impl Pencil {
    /// Eigenvalues `μ` of the companion matrix at `ω` (None when `jω` is a pole of `M`).
    fn mus(&mut self, w: f64) -> Option<Vec<C64>> {
        self.resp.freq_into(w, &mut self.m).ok()?;
        let k = self.q.len();
        for (j, &qj) in self.q.iter().enumerate() {
            for i in 0..k {
                self.comp[(i, (qj - 1) * k + j)] = self.m[(i, j)];
            }
        }
        let _ = self.qmax;
        self.comp.eigenvalues().ok()
    }

    fn count(&mut self, w: f64) -> Option<(usize, f64)> {
        let mus = self.mus(w)?;
        let cnt = mus.iter().filter(|m| m.norm() > 1.0).count();
        let mx = mus.iter().map(|m| m.norm()).fold(0.0, f64::max);
        Some((cnt, mx))
    }
}

fn verdict_of(dde: &RetardedDde, opts: &SpectrumOptions) -> Result<Stability> {
    Ok(dde.spectrum(opts)?.verdict)
}

/// Left and right null vectors of `Δ(s)` by two steps of inverse iteration each.
fn null_vectors(delta: &Mat<C64>) -> (Mat<C64>, Mat<C64>) {
    let n = delta.nrows();
    let start = Mat::from_fn(n, 1, |i, _| C64::new(1.0 + 0.3 * i as f64, 0.2));
    let iterate = |m: &Mat<C64>| -> Mat<C64> {
        let mut v = start.clone();
        for _ in 0..3 {
            match solve_complex(m.as_ref(), v.as_ref(), "Delta") {
                Ok(x) if x.norm_l2().is_finite() && x.norm_l2() > 0.0 => {
                    let nrm = x.norm_l2();
                    v = Mat::from_fn(n, 1, |i, _| x[(i, 0)] / nrm);
                }
                _ => break,
            }
        }
        v
    };
    let adj = delta.adjoint().to_owned();
    (iterate(delta), iterate(&adj))
}

/// `Re(ds/dτ)`, `ds/dτ = −uᴴ ∂_τΔ v / uᴴ ∂_sΔ v`, for the DDE with unit-scale delays `unit` at
/// scale `tau` and root `s`.
fn direction(unit: &RetardedDde, tau: f64, s: C64) -> C64 {
    let dde = unit.scaled(tau);
    let (delta, ds) = dde.char_matrix(s);
    let n = dde.nstates();
    // ∂_τ Δ = Σ κ_j s A_j e^{−s κ_j τ}
    let mut dt = Mat::<C64>::zeros(n, n);
    for t in unit.terms() {
        let e = (-s * t.delay * tau).exp() * s * t.delay;
        for j in 0..n {
            for i in 0..n {
                dt[(i, j)] += e * t.a[(i, j)];
            }
        }
    }
    let (v, u) = null_vectors(&delta);
    let num = (u.adjoint() * &dt * &v)[(0, 0)];
    let den = (u.adjoint() * &ds * &v)[(0, 0)];
    -num / den
}

impl DelaySs {
    /// The delay margin of the loop of a continuous delay system (external signals ignored):
    /// see the [module docs](crate::delay_margin).
    ///
    /// Errors: [`LtiError::WrongDomain`] for a sampled system; [`LtiError::Dimension`] /
    /// [`LtiError::InvalidArgument`] for bad multipliers (wrong count, negative, non-finite or
    /// incommensurate); [`LtiError::NeutralLoop`] for a neutral loop.
    pub fn delay_margin(&self, options: &DelayMarginOptions) -> Result<DelayMargin> {
        if !self.domain().is_continuous() {
            return Err(LtiError::WrongDomain {
                operation: "delay margin".into(),
                expected: "continuous".into(),
                got: self.domain(),
            });
        }
        let k_all = self.ndelays();
        let c = checked_multipliers(k_all, options.multipliers.as_deref())?;
        let blocks = LoopBlocks::of(self);
        let unit = RetardedDde::from_blocks(&blocks, &c)?;
        let at_zero = RetardedDde::from_blocks(&blocks, &vec![0.0; k_all])?;
        let zero_spec = at_zero.spectrum(&options.spectrum)?;
        let zero_delay = zero_spec.verdict;
        let zero_is_unstable = zero_delay == Stability::Unstable
            || zero_spec.neutral_modes.iter().any(|s| s.im.abs() > 0.0);
        let zero: Vec<bool> = c.iter().map(|&v| v == 0.0).collect();
        let (bl, kept) = blocks.close_zero(&zero)?;
        let poles = eigenvalues(bl.a.as_ref())?;
        let open_loop_stable = poles.iter().all(|p| p.re < 0.0);
        let mut result = DelayMargin {
            margin: if zero_is_unstable { Some(0.0) } else { None },
            frequency: None,
            direction: None,
            zero_delay,
            crossings: vec![],
            sup_spectral_radius: 0.0,
            sup_frequency: 0.0,
            open_loop_stable,
            delay_independent: false,
            stable_below: None,
            unstable_above: None,
        };
        if kept.is_empty() {
            result.delay_independent = open_loop_stable && zero_delay == Stability::Stable;
            return Ok(result);
        }
        let cmin = kept.iter().map(|&i| c[i]).fold(f64::INFINITY, f64::min);
        let mut q = Vec::with_capacity(kept.len());
        for &i in &kept {
            let r = c[i] / cmin;
            let qi = r.round();
            if (r - qi).abs() > 1e-9 * r {
                return Err(LtiError::InvalidArgument {
                    name: "multipliers".into(),
                    reason: format!(
                        "delay multipliers must be integer multiples of the smallest ({cmin}); {} is not",
                        c[i]
                    ),
                });
            }
            q.push(qi as usize);
        }
        let k = kept.len();
        let qmax = *q.iter().max().unwrap_or(&1);
        let mss = Ss::new(
            bl.a.clone(),
            bl.b.clone(),
            bl.c.clone(),
            bl.d.clone(),
            TimeDomain::Continuous,
        )?;
        let resp = FreqResp::new(&mss)?;
        let mut comp = Mat::zeros(k * qmax, k * qmax);
        for r in 1..qmax {
            for i in 0..k {
                comp[(r * k + i, (r - 1) * k + i)] = C64::new(1.0, 0.0);
            }
        }
        let mut pencil = Pencil {
            m: resp.new_output(),
            resp,
            q,
            qmax,
            comp,
        };
        let grid = frequency_grid(&bl, &poles, options.grid_points);
        // Sweep.
        let mut vals: Vec<(f64, usize, f64)> = Vec::with_capacity(grid.len());
        for &w in &grid {
            if let Some((cnt, mx)) = pencil.count(w) {
                vals.push((w, cnt, mx));
            }
        }
        // Supremum of max |μ|, refined by golden section around the grid maximum.
        if let Some(imax) = (0..vals.len()).max_by(|&a, &b| vals[a].2.total_cmp(&vals[b].2)) {
            let lo = vals[imax.saturating_sub(1)].0;
            let hi = vals[(imax + 1).min(vals.len() - 1)].0;
            let (w, v) = golden_max(&mut pencil, lo, hi, vals[imax].0, vals[imax].2);
            result.sup_spectral_radius = v;
            result.sup_frequency = w;
        }
        result.delay_independent =
            open_loop_stable && zero_delay == Stability::Stable && result.sup_spectral_radius < 1.0;
        // Crossings.
        let mut crossings = Vec::new();
        for pair in vals.windows(2) {
            let (wa, ca, _) = pair[0];
            let (wb, cb, _) = pair[1];
            if ca == cb {
                continue;
            }
            let Some(w) = bisect(&mut pencil, wa, ca, wb) else {
                continue;
            };
            let Some(mus) = pencil.mus(w) else { continue };
            // Every eigenvalue on the unit circle at this frequency is a crossing (several
            // when the commensurate delays make the pencil symmetric, e.g. μ^q = const).
            let dist = |m: &C64| (m.norm() - 1.0).abs();
            let Some(best) = mus.iter().map(dist).min_by(f64::total_cmp) else {
                continue;
            };
            for mu in mus.iter().filter(|m| dist(m) <= best.max(1e-7)) {
                let phase = mu.arg().rem_euclid(2.0 * PI);
                let tau0 = phase / (w * cmin);
                if tau0 > 0.0 {
                    crossings.push(polish(&unit, tau0, w));
                }
            }
        }
        crossings.sort_by(|a, b| a.tau.total_cmp(&b.tau));
        if !zero_is_unstable {
            if let Some(first) = crossings.first() {
                result.margin = Some(first.tau);
                result.frequency = Some(first.frequency);
                result.direction = Some(first.direction);
                if options.verify {
                    result.stable_below = Some(
                        verdict_of(&unit.scaled(0.99 * first.tau), &options.spectrum)?
                            != Stability::Unstable,
                    );
                    result.unstable_above = Some(
                        verdict_of(&unit.scaled(1.01 * first.tau), &options.spectrum)?
                            == Stability::Unstable,
                    );
                }
            }
        }
        result.crossings = crossings;
        Ok(result)
    }
}

/// The delay multipliers `c_i` of `k_all` channels (all 1 for `None`). Errors:
/// [`LtiError::Dimension`] for the wrong count, [`LtiError::InvalidArgument`] for a value that
/// is not finite and `≥ 0`.
pub(crate) fn checked_multipliers(k_all: usize, multipliers: Option<&[f64]>) -> Result<Vec<f64>> {
    let c: Vec<f64> = match multipliers {
        None => vec![1.0; k_all],
        Some(c) => {
            if c.len() != k_all {
                return Err(LtiError::Dimension {
                    what: "delay multipliers (one per delay channel)".into(),
                    expected: k_all,
                    got: c.len(),
                });
            }
            c.to_vec()
        }
    };
    if let Some(bad) = c.iter().find(|v| !(v.is_finite() && **v >= 0.0)) {
        return Err(LtiError::InvalidArgument {
            name: "multipliers".into(),
            reason: format!(
                "delay multipliers must be finite and >= 0, got {}",
                crate::error::compact(*bad)
            ),
        });
    }
    Ok(c)
}

/// Newton on `(τ, s)`: refine the root near `jω` at `τ`, then `τ ← τ − Re s / Re(ds/dτ)`.
pub(crate) fn polish(unit: &RetardedDde, tau0: f64, w: f64) -> Crossing {
    let mut tau = tau0;
    let mut s = C64::new(0.0, w);
    let mut dir = direction(unit, tau, s);
    for _ in 0..6 {
        let Ok(r) = unit.scaled(tau).refine_root(s) else {
            break;
        };
        // Accept only a root that stayed near the crossing.
        if (r.s - C64::new(0.0, w)).norm() > 1e-3 * w.max(1.0) {
            break;
        }
        s = r.s;
        dir = direction(unit, tau, s);
        if dir.re == 0.0 || !dir.re.is_finite() {
            break;
        }
        let dtau = s.re / dir.re;
        let new_tau = tau - dtau;
        if new_tau.is_nan() || new_tau <= 0.0 || (new_tau - tau0).abs() > 1e-3 * tau0 {
            break;
        }
        tau = new_tau;
        if dtau.abs() <= 1e-15 * tau {
            break;
        }
    }
    Crossing {
        frequency: s.im.abs().max(f64::MIN_POSITIVE),
        tau,
        direction: dir.re,
    }
}

/// Bisection on the change of the count of `|μ| > 1` between `wa` (count `ca`) and `wb`.
fn bisect(p: &mut Pencil, mut wa: f64, ca: usize, mut wb: f64) -> Option<f64> {
    for _ in 0..200 {
        if (wb - wa) <= 1e-14 * wb {
            break;
        }
        let wm = 0.5 * (wa + wb);
        let (cm, _) = p.count(wm)?;
        if cm == ca {
            wa = wm;
        } else {
            wb = wm;
        }
    }
    Some(0.5 * (wa + wb))
}

/// Golden-section maximisation of `max |μ(ω)|` on `[lo, hi]` starting from the grid maximum.
fn golden_max(p: &mut Pencil, lo: f64, hi: f64, w0: f64, v0: f64) -> (f64, f64) {
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let f = |p: &mut Pencil, w: f64| p.count(w).map_or(f64::NEG_INFINITY, |(_, m)| m);
    let (mut a, mut b) = (lo, hi);
    let mut x1 = b - g * (b - a);
    let mut x2 = a + g * (b - a);
    let (mut f1, mut f2) = (f(p, x1), f(p, x2));
    let (mut best_w, mut best) = (w0, v0);
    for _ in 0..80 {
        if (b - a) <= 1e-12 * b {
            break;
        }
        if f1 > f2 {
            b = x2;
            x2 = x1;
            f2 = f1;
            x1 = b - g * (b - a);
            f1 = f(p, x1);
        } else {
            a = x1;
            x1 = x2;
            f1 = f2;
            x2 = a + g * (b - a);
            f2 = f(p, x2);
        }
    }
    for (w, v) in [(x1, f1), (x2, f2)] {
        if v > best {
            best = v;
            best_w = w;
        }
    }
    (best_w, best)
}

/// The frequency grid: logarithmic from `ω_min` to `ω_max`, plus points around every pole of
/// `A` (see the [module docs](self)).
fn frequency_grid(bl: &LoopBlocks, poles: &[C64], npts: usize) -> Vec<f64> {
    let norm = |m: &Mat<f64>| m.norm_l2();
    let nd = norm(&bl.d);
    let pmax = poles.iter().map(|p| p.norm()).fold(0.0, f64::max);
    let pmin = poles
        .iter()
        .map(|p| p.norm())
        .filter(|&v| v > 0.0)
        .fold(f64::INFINITY, f64::min);
    let mut hi = 100.0 * pmax.max(1.0);
    if nd < 1.0 {
        hi = hi.max(2.0 * (norm(&bl.a) + norm(&bl.b) * norm(&bl.c) / (1.0 - nd)));
    }
    let lo = 1e-5 * pmin.min(1.0);
    let npts = npts.max(16);
    let mut grid: Vec<f64> = (0..npts)
        .map(|i| lo * (hi / lo).powf(i as f64 / (npts - 1) as f64))
        .collect();
    let offsets = [0.0, 0.1, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0];
    for p in poles {
        let width = p.re.abs().max(1e-9 * p.norm());
        for center in [p.im.abs(), p.norm()] {
            if center <= 0.0 {
                continue;
            }
            for &o in &offsets {
                for sgn in [-1.0, 1.0] {
                    let w = center + sgn * o * width;
                    if w > 0.0 && w.is_finite() {
                        grid.push(w);
                    }
                }
            }
        }
    }
    grid.sort_by(f64::total_cmp);
    grid.dedup_by(|a, b| (*a - *b).abs() <= 1e-14 * b.abs());
    grid
}
