//! Stability of a delay loop at a given delay by the stability-switching argument.
//!
//! The delays of the loop's channels scale with one parameter, `τ_i = c_i τ` (as in
//! [`crate::delay_margin`]). For a *retarded* loop `x' = A₀ x + Σ_j A_j x(t − κ_j τ)` the
//! characteristic roots are continuous in `τ`, and the roots that appear as `τ` leaves 0 come from
//! `Re s = −∞` (the characteristic function is `det(sI − A₀ − Σ A_j e^{−sκ_jτ})`, whose roots
//! for small `τ` are the `n` eigenvalues of `A₀ + Σ A_j` plus roots with `Re s → −∞`). The number
//! `U(τ)` of roots in the open right half-plane therefore changes only where a root crosses the
//! imaginary axis, by `±2` for a complex pair crossing with `Re(ds/dτ) ≷ 0` (K. L. Cooke,
//! P. van den Driessche, *On zeroes of some transcendental equations*, Funkcialaj Ekvacioj 29,
//! 1986; K. L. Cooke, Z. Grossman, *Discrete delay, distributed delay and stability switches*,
//! J. Math. Anal. Appl. 86, 1982):
//!
//! ```text
//! U(τ) = U(0) + Σ_{crossings τ_{k,n} < τ} 2 sign Re(ds/dτ)|_{τ_{k,n}},
//! ```
//!
//! and the loop is asymptotically stable at `τ` exactly when `U(τ) = 0` and no root is on the
//! axis. `U(0)` is the count of the eigenvalues of `A₀ + Σ A_j` with `Re > 0`.
//!
//! **Roots at `s = 0`.** `Δ(0) = −(A₀ + Σ A_j)` does not depend on `τ`: a zero root at `τ = 0` is
//! a root at every delay (a neutral mode, the verdict at best *marginal*), and otherwise no root
//! ever passes through 0. A simple zero root (left and right null vectors `u`, `v`) stays simple
//! while `d/ds det Δ(s, τ)|₀ ∝ uᵀ(I + τ K)v ≠ 0`, `K = Σ κ_j A_j`: a real root passes through
//! `s = 0` exactly at `τ₀ = −uᵀv / uᵀKv`. A zero root shared by every `A_j` (a common null
//! vector: a conserved quantity) is deflated first.
//!
//! **All crossings.** With `z = e^{−s h τ}` (`h` the unit of the commensurate delays,
//! `κ_j = k_j h`) a root `s = jω` satisfies `(jω I − Σ_k z^k A_k) v = 0` and, conjugated,
//! `(−jω I − Σ_k z^{−k} A_k) v̄ = 0`; so `X = v vᴴ` solves `Σ_k (z^k A_k X + z^{−k} X A_kᵀ) = 0`,
//! the polynomial eigenvalue problem `Σ_k [z^{q+k} (I ⊗ A_k) + z^{q−k} (A_k ⊗ I)] vec X = 0` of
//! degree `2q` and size `n²` (J. Louisell, *A matrix method for determining the imaginary axis
//! eigenvalues of a delay system*, IEEE TAC 46(12), 2001; the same pencil as Chen, Gu and Nett
//! 1995). Every crossing gives an eigenvalue `z` on the unit circle; each one is confirmed by an
//! imaginary eigenvalue `jω` of `Σ z^k A_k`, then `τ_{k,n} = (−arg z + 2πn) / (ω h)` and the
//! crossing is polished by Newton's method on `(τ, s)` with its direction `Re(ds/dτ)`
//! ([`crate::delay_margin`]). This enumeration is finite and grid-free, unlike the frequency
//! sweep of the delay margin, whose crossings are checked against it
//! ([`SwitchingVerdict::confirm_sweep`]).
//!
//! The argument does not decide (and says why, [`SwitchingVerdict::undecided`]) for a root on
//! the axis at `τ = 0` other than `s = 0`, a multiple zero root, a real root passing through 0
//! below `τ`, a tangent (`Re(ds/dτ) ≈ 0`) or multiple crossing, `τ` within `tau_tol` of a
//! crossing, an eigenvalue problem larger than `max_order`, or crossings the enumeration and the
//! sweep disagree on. A neutral loop is an error ([`LtiError::NeutralLoop`]).

use crate::dde::{LoopBlocks, RetardedDde, Stability};
use crate::delay::DelaySs;
use crate::delay_margin::{checked_multipliers, polish, Crossing};
use crate::error::{compact, LtiError, Result};
use crate::linalg::{eigenvalues, qz_real};
use faer::Mat;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// Options of [`DelaySs::stability_at_delay`].
#[derive(Debug, Clone)]
#[non_exhaustive]
pub struct SwitchingOptions {
    /// Delay multipliers `c_i ≥ 0` (`τ_i = c_i τ`), one per delay channel; `None` for all 1.
    pub multipliers: Option<Vec<f64>>,
    /// Largest order `2 q̄ n²` of the linearised crossing eigenvalue problem. Default 1600.
    pub max_order: usize,
    /// Relative distance `|τ − τ_{k,n}| ≤ tau_tol · τ_{k,n}` from a crossing at which the
    /// verdict is not decided. Default `10⁻⁶`.
    pub tau_tol: f64,
    /// A zero-delay root is on the imaginary axis when `|Re λ| ≤ axis_tol · max(1, max|λ|)`.
    /// Default `10⁻⁸` (the tolerance of the zero-delay classification).
    pub axis_tol: f64,
}

impl Default for SwitchingOptions {
    fn default() -> Self {
        SwitchingOptions {
            multipliers: None,
            max_order: 1600,
            tau_tol: 1e-6,
            axis_tol: 1e-8,
        }
    }
}

/// Result of [`DelaySs::stability_at_delay`].
#[derive(Debug, Clone)]
pub struct SwitchingVerdict {
    /// The delay scale `τ` (s).
    pub tau: f64,
    /// The proved verdict at `τ`, `None` when the argument cannot decide.
    pub verdict: Option<Stability>,
    /// Why the argument cannot decide (`None` when it did).
    pub undecided: Option<String>,
    /// `U(0)`: roots in the open right half-plane at `τ = 0`.
    pub unstable_at_zero: usize,
    /// A root at `s = 0` for every delay (the loop is marginal at best).
    pub zero_root: bool,
    /// The crossing families `(ω_k, τ_{k,0}, Re(ds/dτ))`, by increasing `τ_{k,0}`.
    pub families: Vec<Crossing>,
    /// Every crossing `τ_{k,n} < τ`, by increasing `τ`.
    pub crossings_below: Vec<Crossing>,
    /// The first crossing at or above `τ`.
    pub next_crossing: Option<Crossing>,
    /// `U(τ)` when decided.
    pub unstable_at_tau: Option<usize>,
    /// Order of the linearised crossing eigenvalue problem solved (0 when not needed).
    pub eigen_order: usize,
}

impl SwitchingVerdict {
    fn undecided(mut self, why: String) -> Self {
        self.verdict = None;
        self.unstable_at_tau = None;
        if self.undecided.is_none() {
            self.undecided = Some(why);
        }
        self
    }

    /// Check the crossings a frequency sweep found ([`crate::DelayMargin::crossings`], the same
    /// multipliers) against the enumeration: a sweep crossing that is not one of
    /// [`Self::families`] (frequency and `τ` within `10⁻⁶` relative) means the enumeration
    /// missed one, and the verdict is withdrawn.
    pub fn confirm_sweep(self, sweep: &[Crossing]) -> Self {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * a.abs().max(b.abs());
        let missing = sweep.iter().find(|c| {
            !self
                .families
                .iter()
                .any(|f| close(f.frequency, c.frequency) && close(f.tau, c.tau))
        });
        match missing {
            Some(c) => {
                let why = format!(
                    "the frequency sweep found a crossing (ω = {} rad/s, τ = {} s) that the \
                     eigenvalue enumeration did not: the crossings are not all found",
                    compact(c.frequency),
                    compact(c.tau)
                );
                self.undecided(why)
            }
            None => self,
        }
    }
}

/// Orthonormal basis (columns) of the common right null space of the matrices `ms`
/// (`σ ≤ tol`), from the SVD of the stacked matrix.
fn common_null(ms: &[&Mat<f64>], n: usize, tol: f64) -> Result<Mat<f64>> {
    let stacked = Mat::from_fn(ms.len() * n, n, |i, j| ms[i / n][(i % n, j)]);
    let svd = stacked.svd().map_err(|e| LtiError::NoConvergence {
        routine: "SVD of the delay terms".into(),
        reason: format!("{e:?}"),
    })?;
    let s = svd.S().column_vector();
    let v = svd.V();
    let null: Vec<usize> = (0..n).filter(|&j| j >= s.nrows() || s[j] <= tol).collect();
    Ok(Mat::from_fn(n, null.len(), |i, j| v[(i, null[j])]))
}

/// Deflate the roots at `s = 0` that every `A_k` shares (a common right or left null vector):
/// returns the reduced matrices and the number of deflated roots.
fn deflate_common_zero(mut a: Vec<Mat<f64>>, tol: f64) -> Result<(Vec<Mat<f64>>, usize)> {
    let mut removed = 0;
    loop {
        let n = a[0].nrows();
        if n == 0 {
            return Ok((a, removed));
        }
        let refs: Vec<&Mat<f64>> = a.iter().collect();
        let mut basis = common_null(&refs, n, tol)?;
        if basis.ncols() == 0 {
            // a common left null vector: Qᵀ A_k Q has a zero first row instead
            let t: Vec<Mat<f64>> = a.iter().map(|m| m.transpose().to_owned()).collect();
            let trefs: Vec<&Mat<f64>> = t.iter().collect();
            basis = common_null(&trefs, n, tol)?;
        }
        if basis.ncols() == 0 {
            return Ok((a, removed));
        }
        // Q = [v, complement]: Qᵀ A_k Q is block triangular with a zero (1, 1) entry, so
        // det(sI − Σ z^k A_k) = s · det(sI − Σ z^k complementᵀ A_k complement).
        let v = basis.col(0).to_owned();
        let proj = Mat::from_fn(n, n, |i, j| f64::from(u8::from(i == j)) - v[i] * v[j]);
        let svd = proj.svd().map_err(|e| LtiError::NoConvergence {
            routine: "SVD of the deflation projector".into(),
            reason: format!("{e:?}"),
        })?;
        let comp = svd.U().get(.., 0..n - 1).to_owned();
        a = a.iter().map(|m| comp.transpose() * m * &comp).collect();
        removed += 1;
    }
}

/// Kronecker product `x ⊗ y`.
fn kron(x: &Mat<f64>, y: &Mat<f64>) -> Mat<f64> {
    let (p, q) = (y.nrows(), y.ncols());
    Mat::from_fn(x.nrows() * p, x.ncols() * q, |i, j| {
        x[(i / p, j / q)] * y[(i % p, j % q)]
    })
}

/// `Σ_k z^k A_k` as a complex matrix.
fn poly_at(a: &[Mat<f64>], z: C64) -> Mat<C64> {
    let n = a[0].nrows();
    let mut m = Mat::<C64>::zeros(n, n);
    let mut zk = C64::new(1.0, 0.0);
    for ak in a {
        for j in 0..n {
            for i in 0..n {
                m[(i, j)] += zk * ak[(i, j)];
            }
        }
        zk *= z;
    }
    m
}

/// The candidate crossings `(ω, z)`, `ω > 0`, of `x' = Σ_k A_k x(t − k h τ)` from the unit-circle
/// eigenvalues of the Kronecker polynomial eigenvalue problem (see the [module docs](self)).
fn crossing_candidates(a: &[Mat<f64>]) -> Result<Vec<(f64, C64)>> {
    let n = a[0].nrows();
    let q = a.len() - 1;
    let nn = n * n;
    let deg = 2 * q;
    let eye = Mat::<f64>::identity(n, n);
    let mut p: Vec<Mat<f64>> = vec![Mat::zeros(nn, nn); deg + 1];
    for (k, ak) in a.iter().enumerate() {
        p[q + k] += kron(&eye, ak);
        p[q - k] += kron(ak, &eye);
    }
    let scale = p
        .iter()
        .map(|m| m.norm_l2())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let size = deg * nn;
    let mut ac = Mat::<f64>::zeros(size, size);
    let mut bc = Mat::<f64>::identity(size, size);
    for blk in 0..deg - 1 {
        for i in 0..nn {
            ac[(blk * nn + i, (blk + 1) * nn + i)] = 1.0;
        }
    }
    let last = (deg - 1) * nn;
    for (pi, m) in p.iter().enumerate().take(deg) {
        for j in 0..nn {
            for i in 0..nn {
                ac[(last + i, pi * nn + j)] = -m[(i, j)] / scale;
            }
        }
    }
    for j in 0..nn {
        for i in 0..nn {
            bc[(last + i, last + j)] = p[deg][(i, j)] / scale;
        }
    }
    let qz = qz_real(ac.as_ref(), bc.as_ref())?;
    let mut out = Vec::new();
    for &(alpha, beta) in &qz.eig {
        if alpha.norm() <= 1e-12 && beta.abs() <= 1e-12 {
            return Err(LtiError::NoConvergence {
                routine: "crossing eigenvalue problem".into(),
                reason: "the polynomial eigenvalue problem is singular".into(),
            });
        }
        if beta == 0.0 {
            continue;
        }
        let z = alpha / beta;
        if !z.is_finite() || (z.norm() - 1.0).abs() > 1e-4 {
            continue;
        }
        let zc = z / z.norm();
        let m = poly_at(a, zc);
        let Ok(ev) = m.eigenvalues() else {
            return Err(LtiError::NoConvergence {
                routine: "eigenvalues of the crossing candidate".into(),
                reason: format!("at z = {zc}"),
            });
        };
        for s in ev {
            if s.im > 0.0 && s.re.abs() <= 1e-4 * s.norm().max(1.0) {
                out.push((s.im, zc));
            }
        }
    }
    Ok(out)
}

impl DelaySs {
    /// The stability of the loop (external signals ignored) at the delay scale `tau`
    /// (`τ_i = c_i τ`) by the stability-switching argument: see the [module docs](self).
    ///
    /// Errors: [`LtiError::WrongDomain`] for a sampled system; [`LtiError::NeutralLoop`] for a
    /// neutral loop; [`LtiError::InvalidArgument`] for a `tau` that is not finite and `≥ 0`,
    /// or bad multipliers (as [`DelaySs::delay_margin`]).
    pub fn stability_at_delay(
        &self,
        tau: f64,
        options: &SwitchingOptions,
    ) -> Result<SwitchingVerdict> {
        if !self.domain().is_continuous() {
            return Err(LtiError::WrongDomain {
                operation: "stability switching".into(),
                expected: "continuous".into(),
                got: self.domain(),
            });
        }
        if !(tau.is_finite() && tau >= 0.0) {
            return Err(LtiError::InvalidArgument {
                name: "tau".into(),
                reason: format!(
                    "the delay scale must be finite and >= 0, got {}",
                    compact(tau)
                ),
            });
        }
        let c = checked_multipliers(self.ndelays(), options.multipliers.as_deref())?;
        let unit = RetardedDde::from_blocks(&LoopBlocks::of(self), &c)?;
        let n = unit.nstates();
        let mut out = SwitchingVerdict {
            tau,
            verdict: None,
            undecided: None,
            unstable_at_zero: 0,
            zero_root: false,
            families: vec![],
            crossings_below: vec![],
            next_crossing: None,
            unstable_at_tau: None,
            eigen_order: 0,
        };
        // The delay unit h and the integer exponents k_j (κ_j = k_j h).
        let h = c
            .iter()
            .copied()
            .filter(|&v| v > 0.0)
            .fold(f64::INFINITY, f64::min);
        let mut a: Vec<Mat<f64>> = vec![unit.a0().clone()];
        for t in unit.terms() {
            let r = t.delay / h;
            let k = r.round();
            if (r - k).abs() > 1e-9 * r || k < 1.0 {
                return Err(LtiError::InvalidArgument {
                    name: "multipliers".into(),
                    reason: format!(
                        "the loop's delays must be integer multiples of {}; {} is not",
                        compact(h),
                        compact(t.delay)
                    ),
                });
            }
            let k = k as usize;
            while a.len() <= k {
                a.push(Mat::zeros(n, n));
            }
            a[k] += &t.a;
        }
        let norm = a.iter().map(|m| m.norm_l2()).fold(0.0, f64::max).max(1.0);
        let (red, structural) = deflate_common_zero(a, 1e-13 * norm)?;
        let nr = red[0].nrows();
        let free = red.iter().fold(Mat::<f64>::zeros(nr, nr), |acc, m| acc + m);
        let ev = eigenvalues(free.as_ref())?;
        let big = ev.iter().map(|l| l.norm()).fold(0.0, f64::max).max(1.0);
        let tol = options.axis_tol * big;
        out.unstable_at_zero = ev.iter().filter(|l| l.re > tol).count();
        let zeros = ev.iter().filter(|l| l.norm() <= tol).count();
        out.zero_root = structural > 0 || zeros > 0;
        if let Some(l) = ev.iter().find(|l| l.re.abs() <= tol && l.norm() > tol) {
            return Ok(out.undecided(format!(
                "a root on the imaginary axis at τ = 0 (s = {}j)",
                compact(l.im.abs())
            )));
        }
        if zeros > 1 {
            return Ok(out.undecided(format!(
                "a multiple root at s = 0 ({} of them) at every delay",
                zeros
            )));
        }
        if zeros == 1 {
            // τ₀ = −uᵀv / uᵀKv with K = Σ k h A_k: where a real root passes through s = 0.
            let kmat = red
                .iter()
                .enumerate()
                .fold(Mat::<f64>::zeros(nr, nr), |acc, (k, m)| {
                    acc + m * (k as f64 * h)
                });
            let v = common_null(&[&free], nr, f64::INFINITY)?;
            let u = common_null(&[&free.transpose().to_owned()], nr, f64::INFINITY)?;
            let (v, u) = (v.col(nr - 1).to_owned(), u.col(nr - 1).to_owned());
            let uv: f64 = (0..nr).map(|i| u[i] * v[i]).sum();
            let kv = &kmat * &v;
            let ukv: f64 = (0..nr).map(|i| u[i] * kv[i]).sum();
            let tau0 = -uv / ukv;
            if tau0.is_finite() && tau0 > 0.0 && tau0 <= tau * (1.0 + options.tau_tol) {
                return Ok(out.undecided(format!(
                    "a real root passes through s = 0 at τ = {} s",
                    compact(tau0)
                )));
            }
        }
        let has_delay = red.len() > 1 && red[1..].iter().any(|m| m.norm_l2() > 0.0);
        if nr > 0 && has_delay {
            let order = 2 * (red.len() - 1) * nr * nr;
            out.eigen_order = order;
            if order > options.max_order {
                return Ok(out.undecided(format!(
                    "the crossing eigenvalue problem would have order {} (limit {})",
                    order, options.max_order
                )));
            }
            let cands = match crossing_candidates(&red) {
                Ok(c) => c,
                Err(e) => {
                    return Ok(out.undecided(format!("the crossings are not all found ({e})")))
                }
            };
            for (w, z) in cands {
                let mut theta = (-z.arg()).rem_euclid(2.0 * PI);
                if theta == 0.0 {
                    theta = 2.0 * PI;
                }
                let c0 = polish(&unit, theta / (w * h), w);
                let refined = unit.scaled(c0.tau).refine_root(C64::new(0.0, c0.frequency));
                let on_axis = refined.is_ok_and(|r| {
                    r.s.re.abs() <= 1e-8 * r.s.norm().max(1.0)
                        && (r.s.im - c0.frequency).abs() <= 1e-6 * c0.frequency
                });
                if !on_axis {
                    return Ok(out.undecided(format!(
                        "a crossing near ω = {} rad/s could not be refined",
                        compact(w)
                    )));
                }
                let same = |f: &Crossing| {
                    (f.frequency - c0.frequency).abs() <= 1e-7 * c0.frequency
                        && (f.tau - c0.tau).abs() <= 1e-7 * c0.tau
                };
                if !out.families.iter().any(same) {
                    out.families.push(c0);
                }
            }
            out.families.sort_by(|x, y| x.tau.total_cmp(&y.tau));
        }
        // Walk the crossings in order of τ up to the first at or above `tau`.
        let mut below: Vec<Crossing> = Vec::new();
        let mut next: Option<Crossing> = None;
        for f in &out.families {
            let period = 2.0 * PI / (f.frequency * h);
            let mut t = f.tau;
            let mut count = 0usize;
            while t < tau * (1.0 + options.tau_tol) {
                count += 1;
                if count > 10_000 {
                    return Ok(out.undecided(format!("more than {} crossings below τ", count - 1)));
                }
                below.push(if t == f.tau {
                    *f
                } else {
                    polish(&unit, t, f.frequency)
                });
                t += period;
            }
            let nx = if t == f.tau {
                *f
            } else {
                polish(&unit, t, f.frequency)
            };
            if next.is_none_or(|x| nx.tau < x.tau) {
                next = Some(nx);
            }
        }
        below.sort_by(|x, y| x.tau.total_cmp(&y.tau));
        out.next_crossing = next;
        let near = |c: &Crossing| (c.tau - tau).abs() <= options.tau_tol * c.tau;
        if let Some(c) = below.iter().chain(next.iter()).find(|c| near(c)) {
            let why = format!(
                "τ = {} s is within numerical tolerance of a crossing at τ = {} s",
                compact(tau),
                compact(c.tau)
            );
            out.crossings_below = below;
            return Ok(out.undecided(why));
        }
        let mut u = out.unstable_at_zero as i64;
        for (i, c) in below.iter().enumerate() {
            let scale = c.frequency / c.tau;
            if !c.direction.is_finite() || c.direction.abs() <= 1e-8 * scale {
                let why = format!(
                    "a tangent crossing at τ = {} s (Re ds/dτ ≈ 0)",
                    compact(c.tau)
                );
                out.crossings_below = below;
                return Ok(out.undecided(why));
            }
            if below[..i].iter().any(|p| {
                (p.tau - c.tau).abs() <= 1e-7 * c.tau
                    && (p.frequency - c.frequency).abs() <= 1e-7 * c.frequency
            }) {
                let why = format!("a multiple crossing at τ = {} s", compact(c.tau));
                out.crossings_below = below;
                return Ok(out.undecided(why));
            }
            u += if c.direction > 0.0 { 2 } else { -2 };
            if u < 0 {
                let why = format!(
                    "the root count turns negative at τ = {} s (a crossing was missed)",
                    compact(c.tau)
                );
                out.crossings_below = below;
                return Ok(out.undecided(why));
            }
        }
        out.crossings_below = below;
        let u = u as usize;
        out.unstable_at_tau = Some(u);
        out.verdict = Some(if u > 0 {
            Stability::Unstable
        } else if out.zero_root {
            Stability::Marginal
        } else {
            Stability::Stable
        });
        Ok(out)
    }
}
