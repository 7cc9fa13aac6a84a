//! H∞ and L∞ norms of state-space systems, continuous and sampled, with the peak frequency.
//!
//! For `G(s) = C (sI − A)⁻¹ B + D` the L∞ norm is the peak gain over the stability boundary,
//!
//! ```text
//! (1)   ‖G‖∞ = sup_{ω ≥ 0} σ̄(G(jω))            (continuous, ω in rad/s)
//! (2)   ‖G‖∞ = sup_{0 ≤ ω ≤ π/T} σ̄(G(e^{jωT}))    (sampled with period T, ω in rad/s)
//! ```
//!
//! and it is the H∞ norm when the system is asymptotically stable. σ̄ is the largest singular
//! value.
//!
//! # Algorithm
//!
//! The level-set method of Boyd, Balakrishnan & Kabamba, "A bisection method for computing the
//! H∞ norm of a transfer matrix and related problems", *Math. Control Signals Systems* 2 (1989)
//! 207–219, in the quadratically convergent form of Boyd & Balakrishnan, "A regularity result
//! for the singular values of a transfer matrix and a quadratically convergent algorithm for
//! computing its L∞-norm", *Systems & Control Letters* 15 (1990) 1–7, and of Bruinsma &
//! Steinbuch, "A fast algorithm to compute the H∞-norm of a transfer function matrix",
//! *Systems & Control Letters* 14 (1990) 287–293 (the algorithm implemented here, with their
//! pole-based initial lower bound).
//!
//! The key fact (BBK 1989): for γ > σ̄(D) and A without imaginary-axis eigenvalues, γ is a
//! singular value of `G(jω)` if and only if `jω` is an eigenvalue of the Hamiltonian matrix
//!
//! ```text
//! (3)   H(γ) = [  F              γ B R⁻¹ Bᵀ ]     R = γ² I_m − DᵀD,   S = γ² I_p − D Dᵀ,
//!              [ −γ Cᵀ S⁻¹ C     −Fᵀ        ],    F = A + B R⁻¹ Dᵀ C.
//! ```
//!
//! (eliminate `u`, `w` from `(sI − A) x = B u`, `(sI + Aᵀ) p = −Cᵀ w`, `γ u = Bᵀ p + Dᵀ w`,
//! `γ w = C x + D u`, which say `γ w = G(s) u` and `γ u = Gᵀ(−s) w`, i.e. `G(jω)ᴴ w` on the
//! axis). So the frequency set where `σ̄(G(jω)) > γ` is a union of intervals whose end points
//! are the imaginary-axis eigenvalues of `H(γ)`. The iteration (Bruinsma & Steinbuch):
//!
//! 1. lower bound `γ_lb = max σ̄(G)` over ω = 0, ω = ∞ (π/T when sampled), and a pole-based
//!    test frequency for every pole `λ = −ζω_n ± jω_n√(1−ζ²)`: its second-order resonance
//!    peak `ω_n √(1 − 2ζ²)` (or `ω_n` when `ζ² ≥ ½` or λ is real). BS take the frequency of
//!    one pole; we take all of them, at `O(n²)` each after one Hessenberg reduction, and then
//!    refine the (up to) three largest sampled local maxima by Brent's method inside the
//!    bracket of their neighbouring samples (again `O(n²)` per evaluation);
//! 2. `γ = (1 + 2 tol) γ_lb`; compute the eigenvalues of `H(γ)` and keep those on the imaginary
//!    axis, `ω₁ < … < ω_k`; if there are none, `‖G‖∞ ∈ [γ_lb, γ]`: stop;
//! 3. otherwise evaluate σ̄ at the candidates and at the midpoints `(ωᵢ + ωᵢ₊₁)/2`, set `γ_lb` to
//!    the largest value, refine it by Brent's method inside its interval, and go to 2.
//!
//! The convergence is quadratic (Boyd & Balakrishnan 1990); with the local refinements the
//! first test of step 2 usually certifies the bound at once, so one eigenvalue computation of
//! the `2n × 2n` matrix (3) typically suffices. It dominates the cost, together with the poles.
//!
//! **Eigenvalues of `H(γ)`.** By default Van Loan's square-reduced method (see
//! `hamiltonian_eigs_sr`): the skew-Hamiltonian `H²` is reduced by orthogonal symplectic
//! similarities to `[W R; 0 Wᵀ]`, `W` upper Hessenberg, whose `n` eigenvalues `μ` give
//! `λ = ±√μ`; a purely imaginary pair is a real negative μ, so the Hamiltonian symmetry is
//! exact, and the cost is about a quarter of the unstructured QR algorithm on `H` (`H²` itself
//! is formed from the rank-`m` and rank-`p` symmetric factors of the off-diagonal blocks of (3),
//! in `2n³` rather than `16n³` flops). Its weakness is the absolute error `err ≈ 10³·2n·ε‖H‖²`
//! of μ, large relative to small |λ|. Two cases: (i) if at most one μ lies in the disk
//! `|μ| ≤ 10·err` and none outside it near the negative real axis, γ is certified by a parity
//! argument (σ̄ − γ is negative at ω = 0 and ω = ∞, so it changes sign an even number of times,
//! each at a crossing, and one unresolved μ is a single frequency; see `certified_by_parity`):
//! this is the usual end of the iteration for a peak at or near ω = 0, where `H(γ)` has a pair
//! `±δ` with `δ² ∝ tol` far below the resolution of μ; (ii) otherwise, when an eigenvalue
//! `|μ| < 10⁶·err` lies near the candidate region (or the current peak is at such a low
//! frequency), the unstructured QR algorithm on `H` is used instead. When γ is within a
//! factor `1 + 5·10⁻⁵` of σ̄(D), `R⁻¹` in (3) would amplify round-off by `γ²/(γ² − σ̄(D)²)`, and
//! the finite eigenvalues are taken from the compressed extended pencil (5) by QZ without
//! inverting `R` (see `pencil_eigenvalues`); slycot's AB13DD, which lacks this, misses a finite
//! peak just above σ̄(D) (regression test `regression_peak_just_above_sigma_d`).
//!
//! **Robust detection of imaginary-axis eigenvalues.** Round-off moves an eigenvalue `jω` of
//! the QR algorithm off the axis by roughly `ε‖H‖·cond(λ)`, and a pair about to coalesce (γ
//! near a local peak) by `O(√ε)`. We therefore accept every eigenvalue with
//! `|Re λ| ≤ 10⁻⁵ |λ| + 10³ ε ‖H‖_F` as a candidate, deliberately loosely, and *confirm*
//! candidates by evaluating σ̄ there: every candidate and every midpoint is a genuine frequency
//! at which σ̄ is evaluated on the original system, so a spurious candidate can only add a test
//! point and can never raise the result above the true norm, while discarding a true crossing
//! (which a confirmation *filter* `σ̄(jω) ≥ γ(1 − tol)` risks when the computed ω is slightly
//! off on a steep flank) would lose an interval; so no candidate is discarded. Since the
//! midpoints of consecutive candidates inside a true interval where `σ̄ > γ` lie inside it, the
//! iteration stops (step 2 above, or "stagnation": no evaluation exceeds γ) only when the
//! eigenvalue test certifies `‖G‖∞ ≤ γ = (1 + 2 tol) γ_lb`.
//!
//! **Returned value and peak frequency.** The value returned is always `σ̄(G)` at the returned
//! peak frequency, exactly as computed there (never the test level γ), so it is a lower bound of
//! the norm and, on convergence, within the relative tolerance (default 1e-10) of it. When the
//! peak is reached only as ω → ∞ (continuous, biproper, `σ̄(D)` dominating) the peak frequency is
//! `f64::INFINITY`. For a static gain every frequency attains the peak and 0 is reported.
//!
//! # Sampled systems: the bilinear map
//!
//! Rather than the symplectic pencil (generalised eigenvalues on the unit circle), a sampled
//! system is mapped to a continuous one by the Cayley transform `z = σ (1 + s)/(1 − s)` with
//! `σ = ±1`:
//!
//! ```text
//! (4)   Â = σA,  Ĉ = σC,  M = (I + Â)⁻¹,
//!       A_c = M (Â − I),  B_c = √2 M B,  C_c = √2 Ĉ M,  D_c = D − Ĉ M B,
//! ```
//!
//! for which `G_c(jν) = G(σ e^{jθ'})` with `θ' = 2 atan ν`. The map is a bijection of the
//! imaginary axis (with ∞) onto the unit circle, so it preserves the L∞ norm exactly and maps
//! the stable region onto the stable region. The Hamiltonian (3) of `G_c` then locates the
//! crossings; a crossing `ν ≥ 0` is the physical frequency `ω = 2 atan(ν)/T` (σ = 1) or
//! `ω = (π − 2 atan ν)/T` (σ = −1, using `|G(e^{jθ})| = |G(e^{−jθ})|`). We choose this over the
//! pencil because (a) it reuses the standard `2n × 2n` eigenvalue problem instead of a QZ on a
//! `(2n+m+p)`-pencil, about three times cheaper, and (b) its only weakness, `I + Â` being
//! ill-conditioned for a pole near `−σ`, is avoided by choosing the sign σ that keeps the poles
//! farthest from `−σ`, and in any case only affects the *location* of candidate frequencies: all
//! σ̄ values are evaluated on the original sampled system at `z = e^{jωT}`.
//!
//! # Frequency evaluation and poles
//!
//! σ̄ is evaluated after one orthogonal Hessenberg reduction `A = Q H Qᵀ` (of the balanced `A`),
//! solving `(zI − H) X = QᵀB` by Gaussian elimination with adjacent-row pivoting in `O(n² m)` per
//! frequency. For a sampled system the reduction is of `A − I` and the point is
//! `e^{jωT} − 1 = −2 sin²(ωT/2) + j sin ωT`, which keeps the accuracy for slow poles near
//! `z = 1` (fast sampling), where forming `e^{jωT} I − A` directly would cancel. The same
//! Hessenberg form gives the poles (stability test and test frequencies) by the Francis
//! double-shift QR algorithm (`hqr`, eigenvalues only). The evaluations run on the
//! allocation-free [`FreqResp`](crate::freq::FreqResp) workspace of `freq.rs` (on the shifted
//! system `(A − I, B, C, D)` when sampled).
//!
//! # Cost
//!
//! `O(n³)`: one Hessenberg reduction and QR for the poles, usually one square-reduced
//! Hamiltonian eigenvalue problem, and `O(n²)` per frequency evaluation (a few dozen to a few
//! hundred). The reduction and the Hessenberg QR are compiled for AVX2 + FMA where the CPU has
//! them (the reduction's short vector kernels with explicit four-wide registers and masked
//! tails, see `avx`). On the 50-state system of `bench/compare_python.py` (peak at ω = 0, one
//! Hamiltonian test certified by parity) a call executes about 8.2 M instructions: the two
//! `50 × 50` Hessenberg QRs (poles, and `W`) 2.45 M, the frequency evaluations (about 60) 2.3 M,
//! the square-reduced reduction 1.75 M, the Hessenberg reduction of `A` and the rest 1.7 M.
//! `examples/hinf_prof.rs` runs the computation on a system file for such profiles. Timings
//! against slycot's AB13DD are in `benches/hinf.rs` and `docs/benchmarks.md`.

use crate::domain::TimeDomain;
use crate::error::{LtiError, Result};
use crate::linalg;
use crate::scale::Scaled;
use crate::ss::Ss;
use faer::Mat;
use num_complex::Complex64 as C64;
use std::f64::consts::PI;

/// The H∞ (or L∞) norm of a system and a frequency where it is attained.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct HinfNorm {
    /// `sup_ω σ̄(G(jω))` (or over `e^{jωT}` when sampled); `f64::INFINITY` from
    /// [`Ss::hinf_norm`] when a pole lies on the stability boundary.
    pub value: f64,
    /// The frequency in rad/s at which `σ̄` equals [`HinfNorm::value`]: `f64::INFINITY` for a
    /// continuous system whose peak is only approached as ω → ∞ (biproper, `σ̄(D)` dominating);
    /// at most the Nyquist frequency `π/T` for a sampled one; 0 for a static gain. When `value`
    /// is infinite it is the frequency of the boundary pole (`|Im p|`, or `|arg p|/T`).
    pub peak_frequency: f64,
}

/// Options of the H∞ / L∞ norm computation.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct HinfOptions {
    /// Relative tolerance: on return `value ≤ ‖G‖∞ ≤ (1 + 2·rel_tol)·value`. Default 1e-10;
    /// must lie in (0, 1).
    pub rel_tol: f64,
    /// Maximum number of Hamiltonian eigenvalue computations. Default 50 (the iteration
    /// converges quadratically and typically needs 1–4).
    pub max_iter: usize,
}

impl Default for HinfOptions {
    fn default() -> Self {
        HinfOptions {
            rel_tol: 1e-10,
            max_iter: 50,
        }
    }
}

impl Ss {
    /// H∞ norm `‖G‖∞ = sup_ω σ̄(G(jω))` (continuous) or `sup_{ω ≤ π/T} σ̄(G(e^{jωT}))`
    /// (sampled), with the peak frequency in rad/s; see the [module documentation](self) for
    /// the algorithm (Bruinsma & Steinbuch 1990) and its guarantees.
    ///
    /// Errors: [`LtiError::Unstable`] when a pole has `Re p > 0` (or `|p| > 1`). A pole on the
    /// stability boundary (within `100·n·ε·‖A‖_F`, or `100·n·ε·max(‖A‖_F, 1)` from the unit
    /// circle) gives `value = f64::INFINITY` with the pole's frequency as `peak_frequency`.
    pub fn hinf_norm(&self) -> Result<HinfNorm> {
        self.hinf_norm_with(&HinfOptions::default())
    }

    /// [`Ss::hinf_norm`] with explicit options.
    ///
    /// The norm is computed on the exactly scaled system `Ĝ(s) = G(λs)/α` of
    /// [`crate::scale`] (entries of order one) and scaled back, so that it is right across the
    /// whole `f64` range: `‖αG‖∞ = α‖G‖∞` and time scaling maps the peak frequency. A norm
    /// beyond the `f64` range is [`LtiError::OutOfRange`].
    pub fn hinf_norm_with(&self, opts: &HinfOptions) -> Result<HinfNorm> {
        check_options(opts)?;
        let scaled = Scaled::new(self)?;
        let r = scaled
            .sys
            .hinf_norm_unscaled(opts)
            .map_err(|e| scaled.error_of(e))?;
        unscale_norm(&scaled, r, "H-infinity norm")
    }

    fn hinf_norm_unscaled(&self, opts: &HinfOptions) -> Result<HinfNorm> {
        let prep = prepare(self)?;
        let tol = boundary_tol(self);
        let mut boundary = None;
        for &p in &prep.poles {
            match classify(self.domain(), p, tol) {
                PoleClass::Unstable => {
                    return Err(LtiError::Unstable {
                        operation: "H-infinity norm".into(),
                        pole_re: p.re,
                        pole_im: p.im,
                    })
                }
                PoleClass::Boundary => boundary = boundary.or(Some(p)),
                PoleClass::Stable => {}
            }
        }
        if let Some(p) = boundary {
            return Ok(HinfNorm {
                value: f64::INFINITY,
                peak_frequency: pole_frequency(self.domain(), p),
            });
        }
        norm_core(self, prep, opts)
    }

    /// L∞ norm: the peak gain (1) / (2) over the stability boundary, for any system without
    /// poles on it (unstable poles allowed); equal to [`Ss::hinf_norm`] for stable systems.
    ///
    /// Errors: [`LtiError::Infinite`] when a pole lies on the imaginary axis (unit circle),
    /// with the tolerance of [`Ss::hinf_norm`].
    pub fn linf_norm(&self) -> Result<HinfNorm> {
        self.linf_norm_with(&HinfOptions::default())
    }

    /// [`Ss::linf_norm`] with explicit options.
    pub fn linf_norm_with(&self, opts: &HinfOptions) -> Result<HinfNorm> {
        check_options(opts)?;
        let scaled = Scaled::new(self)?;
        let r = scaled
            .sys
            .linf_norm_unscaled(opts, scaled.frequency_of(1.0))
            .map_err(|e| scaled.error_of(e))?;
        unscale_norm(&scaled, r, "L-infinity norm")
    }

    /// `pole_scale`: `λ`, so that a message shows the pole of `G`, `λp̂`.
    fn linf_norm_unscaled(&self, opts: &HinfOptions, pole_scale: f64) -> Result<HinfNorm> {
        let prep = prepare(self)?;
        let tol = boundary_tol(self);
        for &p in &prep.poles {
            if classify(self.domain(), p, tol) == PoleClass::Boundary {
                let place = if self.domain().is_continuous() {
                    "imaginary axis"
                } else {
                    "unit circle"
                };
                return Err(LtiError::Infinite {
                    what: "L-infinity norm".into(),
                    reason: format!(
                        "the pole {} lies on the {place}",
                        crate::error::compact_complex(p.re * pole_scale, p.im * pole_scale)
                    ),
                });
            }
        }
        norm_core(self, prep, opts)
    }
}

/// The norm of `G` from that of the scaled `Ĝ` (an infinite value, a boundary pole, stays
/// infinite).
fn unscale_norm(scaled: &Scaled, r: HinfNorm, what: &str) -> Result<HinfNorm> {
    Ok(HinfNorm {
        value: scaled.gain_of(r.value, what)?,
        peak_frequency: scaled.frequency_of(r.peak_frequency),
    })
}

fn check_options(opts: &HinfOptions) -> Result<()> {
    if !(opts.rel_tol > 0.0 && opts.rel_tol < 1.0) {
        return Err(LtiError::InvalidArgument {
            name: "rel_tol".into(),
            reason: format!("must lie in (0, 1), got {}", opts.rel_tol),
        });
    }
    if opts.max_iter == 0 {
        return Err(LtiError::InvalidArgument {
            name: "max_iter".into(),
            reason: "must be at least 1".into(),
        });
    }
    Ok(())
}

#[derive(Debug, Clone, Copy, PartialEq)]
enum PoleClass {
    Stable,
    Boundary,
    Unstable,
}

/// Distance to the stability boundary below which a pole counts as on it: a multiple of the
/// backward error of the eigenvalue computation.
fn boundary_tol(sys: &Ss) -> f64 {
    let n = sys.nstates() as f64;
    let na = sys.a().norm_l2();
    let scale = if sys.domain().is_continuous() {
        na
    } else {
        na.max(1.0)
    };
    100.0 * n * f64::EPSILON * scale
}

fn classify(domain: TimeDomain, p: C64, tol: f64) -> PoleClass {
    let dist = match domain {
        TimeDomain::Continuous => p.re,
        TimeDomain::Discrete(_) => p.norm() - 1.0,
    };
    if dist.abs() <= tol {
        PoleClass::Boundary
    } else if dist > 0.0 {
        PoleClass::Unstable
    } else {
        PoleClass::Stable
    }
}

/// The frequency (rad/s) of a pole on the stability boundary.
fn pole_frequency(domain: TimeDomain, p: C64) -> f64 {
    match domain {
        TimeDomain::Continuous => p.im.abs(),
        TimeDomain::Discrete(dt) => p.arg().abs() / dt,
    }
}

/// Best evaluation so far: `σ̄` and where.
#[derive(Debug, Clone, Copy)]
struct Best {
    value: f64,
    w: f64,
}

impl Best {
    fn offer(&mut self, value: f64, w: f64) {
        if value > self.value {
            self.value = value;
            self.w = w;
        }
    }
}

/// The system in balanced coordinates (`x → D⁻¹x`, which leaves `G` unchanged and improves the
/// conditioning of the evaluator and of the Hamiltonian), its frequency evaluator and its
/// poles (from the evaluator's Hessenberg form by [`hqr`], or faer's eigenvalues should that
/// not converge).
struct Prepared {
    a: Mat<f64>,
    b: Mat<f64>,
    c: Mat<f64>,
    eval: SigmaEval,
    poles: Vec<C64>,
}

fn prepare(sys: &Ss) -> Result<Prepared> {
    let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
    let (a, dscale) = linalg::balance(sys.a().as_ref());
    let b = Mat::from_fn(n, m, |i, j| sys.b()[(i, j)] / dscale[i]);
    let c = Mat::from_fn(p, n, |i, j| sys.c()[(i, j)] * dscale[j]);
    let eval = SigmaEval::new(&a, &b, &c, sys.d(), sys.domain())?;
    let poles = match eval.poles() {
        Ok(poles) => poles,
        Err(_) => linalg::eigenvalues(sys.a().as_ref())?,
    };
    Ok(Prepared {
        a,
        b,
        c,
        eval,
        poles,
    })
}

/// The algorithm of the module documentation, for a system without boundary poles.
fn norm_core(sys: &Ss, prep: Prepared, opts: &HinfOptions) -> Result<HinfNorm> {
    norm_core_counted(sys, prep, opts).map(|(r, _)| r)
}

/// [`norm_core`], also returning the number of Hamiltonian eigenvalue computations.
fn norm_core_counted(sys: &Ss, prep: Prepared, opts: &HinfOptions) -> Result<(HinfNorm, usize)> {
    let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
    let domain = sys.domain();
    if m == 0 || p == 0 {
        return Ok((
            HinfNorm {
                value: 0.0,
                peak_frequency: 0.0,
            },
            0,
        ));
    }
    let Prepared {
        a: ab,
        b: bb,
        c: cb,
        mut eval,
        poles,
    } = prep;
    let poles = &poles[..];
    let d = sys.d().clone();
    let w_top = match domain {
        TimeDomain::Continuous => f64::INFINITY,
        TimeDomain::Discrete(dt) => PI / dt,
    };

    // Step 1: initial lower bound at 0, at ∞ (or Nyquist) and at the pole-based frequencies,
    // then a local (Brent) refinement around the largest sampled maxima.
    let mut samples: Vec<(f64, f64)> = vec![(0.0, eval.sigma_max(0.0))];
    for w in pole_test_frequencies(domain, poles) {
        samples.push((w, eval.sigma_max(w)));
    }
    samples.push((w_top, eval.sigma_max(w_top)));
    let mut best = Best {
        value: f64::NEG_INFINITY,
        w: 0.0,
    };
    for &(w, v) in &samples {
        best.offer(v, w);
    }
    if n == 0 || !best.value.is_finite() {
        return Ok((result(best), 0));
    }
    if best.value == 0.0 {
        // G vanishes at all test points; a nonzero G(s) = N(s)/det(sI − A) with D = 0 has a
        // numerator of degree < n, so n further distinct points decide whether G ≡ 0.
        for w in extra_frequencies(domain, poles, n) {
            best.offer(eval.sigma_max(w), w);
        }
        if best.value == 0.0 {
            return Ok((result(best), 0));
        }
    }
    refine_local_maxima(&mut eval, &mut best, &samples, 3);

    let ce = ContinuousEquivalent::new(&ab, &bb, &cb, &d, domain, poles)?;
    let mut cands: Vec<f64> = Vec::new();
    for iter in 1..=opts.max_iter {
        // Step 2: imaginary-axis eigenvalues of H(γ).
        let gamma = (1.0 + 2.0 * opts.rel_tol) * best.value;
        let (ev, hnorm) = ce.level_set_eigenvalues(gamma, best.w)?;
        cands.clear();
        for l in ev {
            if l.re.abs() <= 1e-5 * l.norm() + 1e3 * f64::EPSILON * hnorm {
                cands.push(ce.physical_frequency(l.im.abs()));
            }
        }
        if cands.is_empty() {
            return Ok((result(best), iter));
        }
        cands.sort_by(f64::total_cmp);
        cands.dedup();
        // Step 3: confirm the candidates and test the midpoints.
        samples.clear();
        for k in 0..cands.len() {
            let w = cands[k];
            samples.push((w, eval.sigma_max(w)));
            if k + 1 < cands.len() {
                let mid = 0.5 * (w + cands[k + 1]);
                samples.push((mid, eval.sigma_max(mid)));
            }
        }
        for &(w, v) in &samples {
            best.offer(v, w);
        }
        if best.value <= gamma {
            // Stagnation: no evaluation exceeds the test level, so no interval above γ exists
            // and the candidates were round-off: ‖G‖∞ ≤ γ.
            return Ok((result(best), iter));
        }
        refine_local_maxima(&mut eval, &mut best, &samples, 1);
    }
    Err(LtiError::NoConvergence {
        routine: "H-infinity norm (Bruinsma-Steinbuch)".into(),
        reason: format!(
            "no convergence to relative tolerance {} in {} Hamiltonian iterations (best lower bound {} at {} rad/s)",
            opts.rel_tol, opts.max_iter, best.value, best.w
        ),
    })
}

/// Local refinement of the `count` largest local maxima of the samples `(ω, σ̄)` (sorted by ω)
/// that reach at least half the largest, each within the bracket of its neighbouring samples: a cheap (`O(n²)` per evaluation)
/// improvement of the lower bound, so that the Hamiltonian test usually certifies the bound at
/// the first iteration. Every evaluated point is offered to `best`.
fn refine_local_maxima(
    eval: &mut SigmaEval,
    best: &mut Best,
    samples: &[(f64, f64)],
    count: usize,
) {
    let k = samples.len();
    let mut peaks: Vec<usize> = (0..k)
        .filter(|&i| {
            let v = samples[i].1;
            (i == 0 || samples[i - 1].1 <= v) && (i + 1 == k || samples[i + 1].1 <= v)
        })
        .collect();
    peaks.sort_by(|&i, &j| samples[j].1.total_cmp(&samples[i].1));
    let top = peaks.first().map_or(0.0, |&i| samples[i].1);
    for &i in peaks.iter().take(count) {
        let (w, v) = samples[i];
        if !w.is_finite() || v < 0.5 * top {
            continue; // the peak is at ω = ∞, or too low to become the largest
        }
        let lo = if i > 0 { samples[i - 1].0 } else { 0.0 };
        let hi = match samples.get(i + 1) {
            Some(&(h, _)) if h.is_finite() => h,
            _ => (10.0 * w).max(lo + 1.0),
        };
        // σ̄ is even about ω = 0 (and, sampled, about the Nyquist frequency): a maximum sampled
        // there is a stationary point; probe towards the neighbour before searching.
        let edge = if i == 0 && w == 0.0 {
            Some(hi)
        } else if i + 1 == k && !eval.domain.is_continuous() {
            Some(lo)
        } else {
            None
        };
        match edge {
            None => brent_max(eval, best, lo, (w, v), hi),
            Some(nb) => {
                let mut top = (w, v);
                for j in 1..=4 {
                    let wj = w + (nb - w) * 0.5f64.powi(5 - j);
                    let vj = eval.sigma_max(wj);
                    best.offer(vj, wj);
                    if vj > top.1 {
                        top = (wj, vj);
                    }
                }
                if top.1 > v {
                    let (a, b) = if nb > w { (w, nb) } else { (nb, w) };
                    brent_max(eval, best, a, top, b);
                }
            }
        }
    }
}

/// Brent's method (parabolic interpolation safeguarded by golden section; Brent, *Algorithms
/// for Minimization without Derivatives*, 1973, ch. 5) for a maximum of σ̄ on `[lo, hi]`
/// starting from the sample `start = (ω₀, σ̄(ω₀))` inside it; in log ω when `lo > 0`. Stops
/// at a relative bracket of 1e-10 in ω (the peak value's error is second order in it), when
/// three evaluations in a row come within 1e-12 (relative) of the best value (the peak is then
/// resolved to round-off, and further golden sections would not change it), or after 60
/// evaluations.
fn brent_max(eval: &mut SigmaEval, best: &mut Best, lo: f64, start: (f64, f64), hi: f64) {
    if hi <= lo || start.0 < lo || start.0 > hi || hi.is_nan() || start.0.is_nan() {
        return;
    }
    let log = lo > 0.0;
    let to_w = |x: f64| if log { x.exp() } else { x };
    let (mut a, mut b) = if log { (lo.ln(), hi.ln()) } else { (lo, hi) };
    let mut f = |x: f64, best: &mut Best| {
        let w = to_w(x);
        let v = eval.sigma_max(w);
        best.offer(v, w);
        -v
    };
    const CGOLD: f64 = 0.381_966_011_250_105_1;
    let tol = 1e-10;
    let zeps = if log { 1e-12 } else { 1e-12 * b.abs() };
    let mut x = if log { start.0.ln() } else { start.0 };
    let (mut w, mut v) = (x, x);
    let mut fx = -start.1;
    let (mut fw, mut fv) = (fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    let mut flat = 0;
    for _ in 0..60 {
        if flat >= 3 {
            break;
        }
        let xm = 0.5 * (a + b);
        let tol1 = tol * x.abs() + zeps;
        let tol2 = 2.0 * tol1;
        if (x - xm).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let etemp = e;
            if !(p.abs() >= (0.5 * q * etemp).abs() || p <= q * (a - x) || p >= q * (b - x)) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(xm - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= xm { a - x } else { b - x };
            d = CGOLD * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u, best);
        // a plateau: three evaluations in a row within 1e-12 (relative) of the best value
        // mean the maximum is resolved to round-off; stop rather than shrink the bracket
        // further by golden sections that cannot change the value
        flat = if (fu - fx).abs() <= 1e-12 * fx.abs() {
            flat + 1
        } else {
            0
        };
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            v = w;
            fv = fw;
            w = x;
            fw = fx;
            x = u;
            fx = fu;
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                v = w;
                fv = fw;
                w = u;
                fw = fu;
            } else if fu <= fv || v == x || v == w {
                v = u;
                fv = fu;
            }
        }
    }
}

fn result(best: Best) -> HinfNorm {
    HinfNorm {
        value: best.value,
        peak_frequency: best.w,
    }
}

/// Test frequencies (rad/s), one per pole `λ = −ζω_n ± jω_n√(1−ζ²)` (for sampled systems the
/// pole `s = ln(z)/T`): the resonance peak `ω_n √(1 − 2ζ²)` of the second-order mode when
/// `ζ² < ½`, else the corner frequency `ω_n`; clamped to Nyquist.
fn pole_test_frequencies(domain: TimeDomain, poles: &[C64]) -> Vec<f64> {
    let mut ws = Vec::with_capacity(poles.len());
    for &p in poles {
        if p.im < 0.0 {
            continue; // conjugate of one already taken
        }
        // the pole in s (for sampled systems s = ln(z)/T)
        let (sp, top) = match domain {
            TimeDomain::Continuous => (p, f64::INFINITY),
            TimeDomain::Discrete(dt) => {
                if p.norm() == 0.0 {
                    continue;
                }
                (p.ln() / dt, PI / dt)
            }
        };
        let wn = sp.norm();
        let zeta = if wn > 0.0 { -sp.re / wn } else { 1.0 };
        let w = if sp.im != 0.0 && zeta * zeta < 0.5 {
            wn * (1.0 - 2.0 * zeta * zeta).sqrt()
        } else {
            wn
        };
        ws.push(w.min(top));
    }
    ws.retain(|w| w.is_finite() && *w > 0.0);
    ws.sort_by(f64::total_cmp);
    ws.dedup_by(|a, b| (*a - *b).abs() <= 1e-13 * b.abs());
    ws
}

/// `k` distinct frequencies spread over the range of the poles (used only when G vanishes at
/// every test frequency).
fn extra_frequencies(domain: TimeDomain, poles: &[C64], k: usize) -> Vec<f64> {
    let mags: Vec<f64> = poles
        .iter()
        .map(|p| match domain {
            TimeDomain::Continuous => p.norm(),
            TimeDomain::Discrete(dt) => p.ln().norm() / dt,
        })
        .filter(|x| x.is_finite() && *x > 0.0)
        .collect();
    let lo = mags.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = mags.iter().copied().fold(0.0, f64::max);
    let (lo, hi) = if lo.is_finite() && hi > 0.0 {
        (lo * 0.1, hi * 10.0)
    } else {
        (0.1, 10.0)
    };
    let top = match domain {
        TimeDomain::Continuous => f64::INFINITY,
        TimeDomain::Discrete(dt) => PI / dt,
    };
    (0..k)
        .map(|i| {
            let t = (i as f64 + 0.5) / k as f64;
            (lo * (hi / lo).powf(t)).min(top * (0.3 + 0.6 * t))
        })
        .collect()
}

/// The continuous-time system whose Hamiltonian (3) locates the crossings: the system itself,
/// or the bilinear image (4) of a sampled one.
struct ContinuousEquivalent {
    a: Mat<f64>,
    b: Mat<f64>,
    c: Mat<f64>,
    d: Mat<f64>,
    /// `None` for continuous; `Some((T, σ))` for the Cayley map with sign σ.
    map: Option<(f64, f64)>,
    /// σ̄(D) of this (equivalent) system.
    sigma_d: f64,
}

impl ContinuousEquivalent {
    fn new(
        a: &Mat<f64>,
        b: &Mat<f64>,
        c: &Mat<f64>,
        d: &Mat<f64>,
        domain: TimeDomain,
        poles: &[C64],
    ) -> Result<Self> {
        let dt = match domain {
            TimeDomain::Continuous => {
                return Ok(ContinuousEquivalent {
                    a: a.clone(),
                    b: b.clone(),
                    c: c.clone(),
                    d: d.clone(),
                    map: None,
                    sigma_d: sigma_max_real(d),
                })
            }
            TimeDomain::Discrete(dt) => dt,
        };
        // σ = +1 needs I + A invertible (no pole at −1), σ = −1 needs I − A (no pole at +1):
        // take the sign whose singular point is farther from the poles.
        let dist = |z: f64| {
            poles
                .iter()
                .map(|p| (*p - z).norm())
                .fold(f64::INFINITY, f64::min)
        };
        let sigma = if dist(-1.0) >= dist(1.0) { 1.0 } else { -1.0 };
        let n = a.nrows();
        let ah = Mat::from_fn(n, n, |i, j| sigma * a[(i, j)]);
        let ch = Mat::from_fn(c.nrows(), n, |i, j| sigma * c[(i, j)]);
        let ipa = Mat::from_fn(n, n, |i, j| ah[(i, j)] + if i == j { 1.0 } else { 0.0 });
        let ama = Mat::from_fn(n, n, |i, j| ah[(i, j)] - if i == j { 1.0 } else { 0.0 });
        let what = "I + A in the bilinear map of the sampled system";
        let ac = linalg::solve(ipa.as_ref(), ama.as_ref(), what)?;
        let mb = linalg::solve(ipa.as_ref(), b.as_ref(), what)?;
        // C M = (Mᵀ Cᵀ)ᵀ, Mᵀ = (I + Â)⁻ᵀ
        let cmt = linalg::solve(ipa.transpose(), ch.transpose(), what)?;
        let r2 = std::f64::consts::SQRT_2;
        let bc = Mat::from_fn(n, b.ncols(), |i, j| r2 * mb[(i, j)]);
        let cc = Mat::from_fn(c.nrows(), n, |i, j| r2 * cmt[(j, i)]);
        let dc = d - &ch * &mb;
        let sigma_d = sigma_max_real(&dc);
        Ok(ContinuousEquivalent {
            a: ac,
            b: bc,
            c: cc,
            d: dc,
            map: Some((dt, sigma)),
            sigma_d,
        })
    }

    /// Physical frequency (rad/s) of a crossing at `s = jν` of the equivalent, `ν ≥ 0`.
    fn physical_frequency(&self, nu: f64) -> f64 {
        match self.map {
            None => nu,
            Some((dt, sigma)) => {
                let th = 2.0 * nu.atan();
                if sigma > 0.0 {
                    th / dt
                } else {
                    (PI - th) / dt
                }
            }
        }
    }

    /// Inverse of [`ContinuousEquivalent::physical_frequency`]: the `ν ≥ 0` of `ω` (rad/s).
    fn equivalent_frequency(&self, w: f64) -> f64 {
        match self.map {
            None => w,
            Some((dt, sigma)) => {
                let th = w * dt;
                if sigma > 0.0 {
                    (0.5 * th).tan()
                } else {
                    (0.5 * (PI - th)).tan()
                }
            }
        }
    }

    /// The finite eigenvalues of the Hamiltonian (3) at level γ that may lie on the imaginary
    /// axis, and the norm of the matrix (or reduced pencil) they come from: from `H(γ)` itself
    /// when `R = γ²I − DᵀD` is well conditioned, from the compressed extended pencil (5) when γ
    /// is within a factor `1 + 5·10⁻⁵` of σ̄(D) (then `R⁻¹` would amplify round-off by
    /// `γ²/(γ² − σ̄(D)²)`). An empty list certifies that `σ̄(G(jω)) ≤ γ` at every frequency
    /// (see `certified_by_parity`).
    ///
    /// `w_best` (rad/s) is where the current lower bound is attained: when its image `ν` on
    /// the imaginary axis of this system is so small that crossings near it would be poorly
    /// located by the square-reduced method (see below), and the square-reduced eigenvalues do
    /// not certify the bound, the unstructured method is used.
    fn level_set_eigenvalues(&self, gamma: f64, w_best: f64) -> Result<(Vec<C64>, f64)> {
        if self.sigma_d * self.sigma_d > (1.0 - 1e-4) * gamma * gamma {
            return self.pencil_eigenvalues(gamma);
        }
        let hf = self.hamiltonian(gamma)?;
        let n2 = 2 * hf.f.nrows();
        let hnorm = hf.norm_fro();
        // Structured (square-reduced) eigenvalues μ = λ², whose absolute error is about
        // `err = 10³·2n·ε·‖H²‖_F`.
        if let Ok((mu, nnorm)) = hamiltonian_eigs_sr(&hf) {
            let err = 1e3 * (n2 as f64) * f64::EPSILON * nnorm;
            // An eigenvalue small enough for that error to matter (|μ| < 10⁶·err) *and* near
            // the candidate region (μ ≤ 0: λ on the imaginary axis) might be misclassified or
            // misplaced, and so might crossings next to a low-frequency peak; then use the
            // unstructured QR algorithm on H.
            let nu = self.equivalent_frequency(w_best);
            let low = nu * nu < 1e9 * (n2 as f64) * f64::EPSILON * hnorm * hnorm;
            if certified_by_parity(&mu, err) {
                return Ok((Vec::new(), hnorm));
            }
            let doubtful = mu
                .iter()
                .any(|m| m.norm() < 1e6 * err && near_negative_axis(*m, err));
            if !low && !doubtful {
                return Ok((mu.into_iter().map(|m| m.sqrt()).collect(), hnorm));
            }
        }
        Ok((dense_eigenvalues(&hf.dense())?, hnorm))
    }

    /// Finite eigenvalues of the extended pencil without inverting `R`:
    ///
    /// ```text
    /// (5)   [ A    0    B    0  ]       [ I 0 0 0 ]
    ///       [ 0   −Aᵀ   0   −Cᵀ ]  − λ  [ 0 I 0 0 ]
    ///       [ 0    Bᵀ  −γI   Dᵀ ]       [ 0 0 0 0 ]
    ///       [ C    0    D   −γI ]       [ 0 0 0 0 ]
    /// ```
    ///
    /// whose finite eigenvalues are those of `H(γ)` (eliminating the last two block rows gives
    /// (3)). The last `m + p` columns `W` are compressed away by an orthogonal `Q` with
    /// `Q₁ᵀ W = 0` (the last `2n` columns of the QR factor of `W`), leaving the `2n × 2n` pencil
    /// `Q₁ᵀ M[:, :2n] − λ Q₁ᵀ N[:, :2n]`, solved by QZ (Van Dooren's compression, as in
    /// Benner, Sima & Voigt's structured-pencil L∞ algorithms).
    fn pencil_eigenvalues(&self, gamma: f64) -> Result<(Vec<C64>, f64)> {
        let (a, b, c, d) = (&self.a, &self.b, &self.c, &self.d);
        let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
        let big = 2 * n + m + p;
        let mut w = Mat::<f64>::zeros(big, m + p);
        for j in 0..m {
            for i in 0..n {
                w[(i, j)] = b[(i, j)];
            }
            w[(2 * n + j, j)] = -gamma;
            for i in 0..p {
                w[(2 * n + m + i, j)] = d[(i, j)];
            }
        }
        for j in 0..p {
            for i in 0..n {
                w[(n + i, m + j)] = -c[(j, i)];
            }
            for i in 0..m {
                w[(2 * n + i, m + j)] = d[(j, i)];
            }
            w[(2 * n + m + j, m + j)] = -gamma;
        }
        let q = w.qr().compute_Q();
        let q1 = q.as_ref().submatrix(0, m + p, big, 2 * n);
        // M[:, :2n] = [A 0; 0 −Aᵀ; 0 Bᵀ; C 0], N[:, :2n] = [I; 0]
        let mut m1 = Mat::<f64>::zeros(big, 2 * n);
        for j in 0..n {
            for i in 0..n {
                m1[(i, j)] = a[(i, j)];
                m1[(n + i, n + j)] = -a[(j, i)];
            }
            for i in 0..m {
                m1[(2 * n + i, n + j)] = b[(j, i)];
            }
            for i in 0..p {
                m1[(2 * n + m + i, j)] = c[(i, j)];
            }
        }
        let mr = q1.transpose() * &m1;
        let nr = q1.submatrix(0, 0, 2 * n, 2 * n).transpose().to_owned();
        let mnorm = mr.norm_l2();
        let qz = linalg::qz_real(mr.as_ref(), nr.as_ref())?;
        let mut ev: Vec<C64> = qz
            .eig
            .iter()
            .filter(|(al, be)| be.abs() > 1e3 * f64::EPSILON * al.norm())
            .map(|(al, be)| al / *be)
            .collect();
        // Two crossings of a narrow peak coalesce into a pair off the axis by O(√ε) relative
        // (more than the iteration's candidate test admits); offer their projections `j|Im λ|`
        // too (a spurious candidate only costs a σ̄ evaluation). Without this a sampled system
        // with a DC gain 1 + 4·10⁻¹⁰ beside a resonance of 1 + 8·10⁻⁶ (ζ = 1e-5, γ near σ̄(D)
        // of its continuous equivalent, hence this pencil) was reported at the DC value
        // (test `parity_certificate_with_narrow_low_frequency_peaks`).
        let near: Vec<C64> = ev
            .iter()
            .filter(|l| l.re.abs() <= 1e-3 * l.norm() && l.im != 0.0)
            .map(|l| C64::new(0.0, l.im.abs()))
            .collect();
        ev.extend(near);
        Ok((ev, mnorm))
    }

    /// The Hamiltonian (3) at level γ > σ̄(D) in factored form ([`HamiltonianFactors`]),
    /// scaled by the symplectic similarity `diag(I, tI)` (blocks `t·H₁₂`, `H₂₁/t`) that
    /// equalises the norms of its off-diagonal blocks; the eigenvalues are unchanged.
    ///
    /// With the Cholesky factors `R = γ²I − DᵀD = L Lᵀ` and `S = γ²I − DDᵀ = M Mᵀ`:
    /// `F = A + (B L⁻ᵀ)(L⁻¹ DᵀC)`, `B R⁻¹ Bᵀ = Z₁Z₁ᵀ` with `Z₁ = B L⁻ᵀ`, and
    /// `Cᵀ S⁻¹ C = Z₂Z₂ᵀ` with `Z₂ = Cᵀ M⁻ᵀ`.
    fn hamiltonian(&self, gamma: f64) -> Result<HamiltonianFactors> {
        let (a, b, c, d) = (&self.a, &self.b, &self.c, &self.d);
        let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
        let g2 = gamma * gamma;
        let r = Mat::from_fn(m, m, |i, j| if i == j { g2 } else { 0.0 }) - d.transpose() * d;
        let s = Mat::from_fn(p, p, |i, j| if i == j { g2 } else { 0.0 }) - d * d.transpose();
        let lr = cholesky_lower(&r, "gamma^2 I - D'D")?;
        let ls = cholesky_lower(&s, "gamma^2 I - DD'")?;
        let z1 = solve_right_lt(b, &lr);
        let z2 = solve_right_lt(&c.transpose().to_owned(), &ls);
        let mut f = a.clone();
        if d.norm_max() > 0.0 {
            // F = A + Z₁ (L⁻¹ DᵀC) = A + Z₁ (Cᵀ D L⁻ᵀ)ᵀ
            let w = solve_right_lt(&(c.transpose() * d), &lr);
            f += &z1 * w.transpose();
        }
        // ‖Z Zᵀ‖_F = ‖Zᵀ Z‖_F: the norms of B R⁻¹ Bᵀ and Cᵀ S⁻¹ C from m × m and p × p Grams
        let (n12, n21) = (
            (z1.transpose() * &z1).norm_l2(),
            (z2.transpose() * &z2).norm_l2(),
        );
        let t = if n12 > 0.0 && n21 > 0.0 {
            (n21 / n12).sqrt()
        } else {
            1.0
        };
        debug_assert_eq!((z1.nrows(), z2.nrows(), f.nrows()), (n, n, n));
        Ok(HamiltonianFactors {
            f,
            z1,
            z2,
            s1: gamma * t,
            s2: gamma / t,
            n12: gamma * t * n12,
            n21: gamma / t * n21,
        })
    }
}

/// The Hamiltonian (3), `H = [F  σ₁Z₁Z₁ᵀ; −σ₂Z₂Z₂ᵀ  −Fᵀ]` (`Z₁` is `n × m`, `Z₂` is `n × p`,
/// σ₁, σ₂ > 0): the off-diagonal blocks are kept as their low-rank symmetric factors, so that
/// `H²` is formed in `2n³ + O(n²(m + p))` flops instead of `16n³` (see
/// [`hamiltonian_eigs_sr`]).
struct HamiltonianFactors {
    f: Mat<f64>,
    z1: Mat<f64>,
    z2: Mat<f64>,
    s1: f64,
    s2: f64,
    /// ‖σ₁Z₁Z₁ᵀ‖_F and ‖σ₂Z₂Z₂ᵀ‖_F.
    n12: f64,
    n21: f64,
}

impl HamiltonianFactors {
    /// ‖H‖_F.
    fn norm_fro(&self) -> f64 {
        let nf = self.f.norm_l2();
        (2.0 * nf * nf + self.n12 * self.n12 + self.n21 * self.n21).sqrt()
    }

    /// The `2n × 2n` matrix H, for the unstructured fallback.
    fn dense(&self) -> Mat<f64> {
        let n = self.f.nrows();
        let h12 = &self.z1 * self.z1.transpose();
        let h21 = &self.z2 * self.z2.transpose();
        let mut h = Mat::<f64>::zeros(2 * n, 2 * n);
        for j in 0..n {
            for i in 0..n {
                h[(i, j)] = self.f[(i, j)];
                h[(n + i, n + j)] = -self.f[(j, i)];
                h[(i, n + j)] = self.s1 * h12[(i, j)];
                h[(n + i, j)] = -self.s2 * h21[(i, j)];
            }
        }
        h
    }
}

/// Lower Cholesky factor `L` of the symmetric positive definite `m × m` `R = L Lᵀ` (`m` is
/// the number of inputs or outputs, so plain loops); [`LtiError::Singular`] on a non-positive
/// pivot.
fn cholesky_lower(r: &Mat<f64>, what: &str) -> Result<Mat<f64>> {
    let m = r.nrows();
    let mut l = Mat::<f64>::zeros(m, m);
    let diag_max = (0..m).map(|i| r[(i, i)].abs()).fold(0.0, f64::max);
    for j in 0..m {
        let mut djj = r[(j, j)];
        for k in 0..j {
            djj -= l[(j, k)] * l[(j, k)];
        }
        // (also rejects NaN)
        if djj.is_nan() || djj <= (m as f64) * f64::EPSILON * diag_max {
            return Err(LtiError::Singular {
                what: what.into(),
                rcond: if diag_max > 0.0 {
                    djj.max(0.0) / diag_max
                } else {
                    0.0
                },
            });
        }
        let ljj = djj.sqrt();
        l[(j, j)] = ljj;
        for i in j + 1..m {
            let mut x = r[(i, j)];
            for k in 0..j {
                x -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = x / ljj;
        }
    }
    Ok(l)
}

/// `X L⁻ᵀ` for a lower triangular `m × m` `L` (the solution `Z` of `Z Lᵀ = X`, row by row by
/// forward substitution).
fn solve_right_lt(x: &Mat<f64>, l: &Mat<f64>) -> Mat<f64> {
    let (rows, m) = (x.nrows(), x.ncols());
    let mut z = Mat::<f64>::zeros(rows, m);
    for i in 0..rows {
        for j in 0..m {
            let mut v = x[(i, j)];
            for k in 0..j {
                v -= z[(i, k)] * l[(j, k)];
            }
            z[(i, j)] = v / l[(j, j)];
        }
    }
    z
}

/// `σ̄(G)` at a frequency, through the allocation-free Hessenberg workspace
/// [`FreqResp`](crate::freq::FreqResp) of `freq.rs`.
///
/// A sampled system is evaluated as the continuous-form system `(A − I, B, C, D)` at the point
/// `e^{jωT} − 1 = −2 sin²(ωT/2) + j sin ωT`: `G(z) = C((z − 1)I − (A − I))⁻¹B + D`, which keeps
/// the accuracy for slow poles near `z = 1` (fast sampling), where `e^{jωT} I − A` would cancel.
struct SigmaEval {
    fr: crate::freq::FreqResp,
    domain: TimeDomain,
    /// `σ̄(D)`, the continuous value at ω = ∞.
    sigma_d: f64,
    y: Mat<C64>,
}

impl SigmaEval {
    fn new(
        a: &Mat<f64>,
        b: &Mat<f64>,
        c: &Mat<f64>,
        d: &Mat<f64>,
        domain: TimeDomain,
    ) -> Result<Self> {
        let mut h = a.clone();
        if !domain.is_continuous() {
            for i in 0..h.nrows() {
                h[(i, i)] -= 1.0;
            }
        }
        let shifted = Ss::new(h, b.clone(), c.clone(), d.clone(), TimeDomain::Continuous)?;
        let fr = crate::freq::FreqResp::new(&shifted)?;
        let y = fr.new_output();
        Ok(SigmaEval {
            fr,
            domain,
            sigma_d: sigma_max_real(d),
            y,
        })
    }

    /// Eigenvalues of `A` from the workspace's Hessenberg form (shifted back by 1 when
    /// sampled), by [`hqr`].
    fn poles(&self) -> Result<Vec<C64>> {
        let h = self.fr.kernel_hessenberg();
        let n = h.nrows();
        let mut hc = to_col_major(&h);
        let mut ev = hqr(&mut hc, n)?;
        if !self.domain.is_continuous() {
            for e in &mut ev {
                e.re += 1.0;
            }
        }
        Ok(ev)
    }

    /// `σ̄(G(jω))` or `σ̄(G(e^{jωT}))`; `σ̄(D)` at ω = ∞ (continuous); ∞ at a pole (to working
    /// precision, [`FreqResp`](crate::freq::FreqResp)'s singularity test).
    fn sigma_max(&mut self, w: f64) -> f64 {
        if w.is_infinite() {
            return self.sigma_d;
        }
        // the shifted point: jω, or e^{jωT} − 1 = −2 sin²(ωT/2) + j sin(ωT) without cancellation
        let z = match self.domain {
            TimeDomain::Continuous => C64::new(0.0, w),
            TimeDomain::Discrete(dt) => {
                let th = w * dt;
                let sh = (0.5 * th).sin();
                C64::new(-2.0 * sh * sh, th.sin())
            }
        };
        match self.fr.eval_into(z, &mut self.y) {
            Ok(()) => sigma_max_of(&self.y),
            Err(_) => f64::INFINITY,
        }
    }
}

fn sigma_max_real(d: &Mat<f64>) -> f64 {
    sigma_max_of(&linalg::to_complex(d.as_ref()))
}

/// Largest singular value of a complex matrix: closed forms for one or two columns / rows,
/// faer's SVD otherwise.
fn sigma_max_of(y: &Mat<C64>) -> f64 {
    let (p, m) = (y.nrows(), y.ncols());
    if p == 0 || m == 0 {
        return 0.0;
    }
    if p == 1 || m == 1 {
        let mut s = 0.0;
        for j in 0..m {
            for i in 0..p {
                s += y[(i, j)].norm_sqr();
            }
        }
        return s.sqrt();
    }
    if p == 2 || m == 2 {
        // Gram matrix of the short dimension, [[g11, g12], [conj g12, g22]].
        let (mut g11, mut g22, mut g12) = (0.0, 0.0, C64::new(0.0, 0.0));
        if m == 2 {
            for i in 0..p {
                let (u, v) = (y[(i, 0)], y[(i, 1)]);
                g11 += u.norm_sqr();
                g22 += v.norm_sqr();
                g12 += u.conj() * v;
            }
        } else {
            for j in 0..m {
                let (u, v) = (y[(0, j)], y[(1, j)]);
                g11 += u.norm_sqr();
                g22 += v.norm_sqr();
                g12 += u * v.conj();
            }
        }
        let half = 0.5 * (g11 + g22);
        let dif = 0.5 * (g11 - g22);
        let lmax = half + (dif * dif + g12.norm_sqr()).sqrt();
        return lmax.max(0.0).sqrt();
    }
    match y.singular_values() {
        Ok(s) => s.first().copied().unwrap_or(0.0),
        Err(_) => f64::NAN,
    }
}

fn to_col_major(x: &Mat<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(x.nrows() * x.ncols());
    for j in 0..x.ncols() {
        for i in 0..x.nrows() {
            v.push(x[(i, j)]);
        }
    }
    v
}

/// Orthogonal (Householder) reduction of `A` to upper Hessenberg form, `A ← Qᵀ A Q`, applied
/// also to `B ← Qᵀ B` and `C ← C Q` so the transfer function is unchanged; on column-major
/// buffers: `a` is `n × n`, `b` is `n × m`, `c` is `p × n`.
fn hessenberg_cm(a: &mut [f64], n: usize, b: &mut [f64], m: usize, c: &mut [f64], p: usize) {
    let mut v = vec![0.0; n];
    let mut x = vec![0.0; n];
    let mut w = vec![0.0; n.max(p)];
    for k in 0..n.saturating_sub(2) {
        let len = n - k - 1;
        x[..len].copy_from_slice(&a[k * n + k + 1..k * n + n]);
        if let Some((beta, alpha)) = householder(&x[..len], &mut v) {
            let vv = &v[..len];
            reflect_rows::<false>(a, n, k + 1, vv, beta, k..n);
            reflect_cols::<false>(a, n, k + 1, vv, beta, n, &mut w);
            reflect_rows::<false>(b, n, k + 1, vv, beta, 0..m);
            reflect_cols::<false>(c, p, k + 1, vv, beta, p, &mut w);
            a[k * n + k + 1] = alpha;
            for i in k + 2..n {
                a[k * n + i] = 0.0;
            }
        }
    }
}

/// Whether a square-reduced eigenvalue `μ = λ²` (absolute error about `err`) may come from an
/// eigenvalue `λ` of `H(γ)` on the imaginary axis: `μ` real and negative within the error, or
/// a pair about to coalesce there (a relative imaginary part up to 2·10⁻⁵, the counterpart of
/// the candidate test `|Re λ| ≤ 10⁻⁵ |λ|` of the iteration).
fn near_negative_axis(mu: C64, err: f64) -> bool {
    mu.re <= err && mu.im.abs() <= 2e-5 * mu.norm() + 2.0 * err
}

/// Certificate that `σ̄(G(jω)) ≤ γ` for all ω from the square-reduced eigenvalues `μ` of
/// `H(γ)²` (absolute error about `err`), even when some are too small to be classified: at
/// most one `μ` in the disk `|μ| ≤ 10·err` and none outside it near the negative real axis.
///
/// Why this suffices: the iteration always has `σ̄(G(0)) < γ` and `σ̄(G(j∞)) = σ̄(D) < γ`
/// (both are sampled in step 1 and γ exceeds the best sample), so `σ̄(G(jω)) − γ`, continuous
/// on `[0, ∞]`, changes sign an even number of times, each time at an eigenvalue `jω` of `H(γ)`
/// (BBK 1989), i.e. at `μ = −ω²`. A real negative `μ` of the real Hessenberg factor `W` stays
/// real under the perturbation, so every such `μ` outside the small disk is computed on the
/// negative axis (within `err`) and would have been seen. The remaining sign changes lie in the
/// small disk, which holds a single `μ`, i.e. a single frequency `ω` (a tangency would be a
/// double eigenvalue); one sign change alone is impossible, so there is none. This is what
/// makes a peak at (or near) ω = 0 cheap to certify: there `H(γ)` has the pair `±δ`,
/// `δ² ≈ 4·tol·σ̄² / |∂²σ̄²/∂ω²|`, far below the resolution of `μ`, which used to force the
/// unstructured `2n × 2n` QR algorithm.
///
/// Tested against a dense golden-section reference on narrow low-frequency resonances beside a
/// DC peak (ζ = 1e-3 … 1e-7 at ωn = 2e-3 and 1e-5 rad/s, peaks exceeding the DC gain by 1e-6
/// and 1e-8 or staying below it, continuous and sampled:
/// `parity_certificate_with_narrow_low_frequency_peaks`): the certificate never accepted a
/// level below a peak there (largest under-report 8e-13); the one failure those tests found was
/// in the extended-pencil branch (γ near σ̄(D) of a sampled system's continuous equivalent),
/// where the coalesced crossing pair fell outside the candidate test, fixed in
/// `pencil_eigenvalues` by also offering the projections of near-axis eigenvalues.
fn certified_by_parity(mu: &[C64], err: f64) -> bool {
    let mut small = 0;
    for &m in mu {
        if m.norm() <= 10.0 * err {
            small += 1;
        } else if near_negative_axis(m, err) {
            return false;
        }
    }
    small <= 1
}

/// Eigenvalues of a general real matrix: balancing, [`hessenberg_cm`] and [`hqr`] for small
/// matrices (where they are several times faster than faer's blocked routines), faer's
/// eigenvalues for larger ones or should `hqr` not converge.
fn dense_eigenvalues(x: &Mat<f64>) -> Result<Vec<C64>> {
    let n = x.nrows();
    if n <= 128 {
        let (bal, _) = linalg::balance(x.as_ref());
        let mut h = to_col_major(&bal);
        hessenberg_cm(&mut h, n, &mut [], 0, &mut [], 0);
        if let Ok(ev) = hqr(&mut h, n) {
            return Ok(ev);
        }
    }
    linalg::eigenvalues(x.as_ref())
}

/// Eigenvalues of the `n × n` upper Hessenberg matrix `h` (column-major, overwritten) by the
/// Francis double-shift QR algorithm, eigenvalues only: EISPACK `hqr` (Martin, Peters &
/// Wilkinson, "The QR algorithm for real Hessenberg matrices", *Numer. Math.* 14 (1970)
/// 219–231), with exceptional shifts after 10 and 20 iterations. Only the active window is
/// updated, about `4n³` flops in all. Compiled for AVX2 + FMA when the CPU has them (fused
/// multiply-adds in the reflector updates), like [`sr_reduce`].
fn hqr(h: &mut [f64], n: usize) -> Result<Vec<C64>> {
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports AVX2 and FMA (checked just above).
            return unsafe { hqr_avx2(h, n) };
        }
    }
    hqr_body::<false>(h, n)
}

/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn hqr_avx2(h: &mut [f64], n: usize) -> Result<Vec<C64>> {
    hqr_body::<true>(h, n)
}

#[inline(always)]
fn hqr_body<const FMA: bool>(h: &mut [f64], n: usize) -> Result<Vec<C64>> {
    let ix = |i: usize, j: usize| i + j * n;
    let mut ev = vec![C64::new(0.0, 0.0); n];
    let mut anorm = 0.0f64;
    for j in 0..n {
        for i in 0..n.min(j + 2) {
            anorm += h[ix(i, j)].abs();
        }
    }
    let mut t = 0.0f64;
    let mut nn = n;
    while nn > 0 {
        let e = nn - 1; // active window ends at row/column e
        let mut its = 0;
        loop {
            // look for a single small subdiagonal element: EISPACK's test `sub + s == s`, or,
            // for an entry in the band ε/2·s < |h[l, l−1]| ≤ ε·s, the product criterion of
            // Ahues & Tisseur (LAPACK Working Note 122, 1997) that LAPACK's dlahqr uses. Unlike
            // dlahqr (where that criterion replaces the conventional test and so also protects
            // small eigenvalues), here it only adds deflations in that band: a few QR sweeps
            // fewer, and the backward error stays ≤ ε·s either way
            let mut l = e;
            while l > 0 {
                let sub = h[ix(l, l - 1)].abs();
                let (hll, hpp) = (h[ix(l, l)], h[ix(l - 1, l - 1)]);
                let mut s = hpp.abs() + hll.abs();
                if s == 0.0 {
                    s = anorm;
                }
                if sub + s == s {
                    h[ix(l, l - 1)] = 0.0;
                    break;
                }
                // (only for an entry already below ε·s, as in dlahqr: with h[l−1, l] = 0, say
                // in a companion matrix, the product test alone would pass any h[l, l−1])
                if sub <= f64::EPSILON * s {
                    let sup = h[ix(l - 1, l)].abs();
                    let (ab, ba) = (sub.max(sup), sub.min(sup));
                    let d = (hpp - hll).abs();
                    let (aa, bb) = (hll.abs().max(d), hll.abs().min(d));
                    let s2 = aa + ab;
                    if ba * (ab / s2)
                        <= (f64::MIN_POSITIVE * (n as f64 / f64::EPSILON))
                            .max(f64::EPSILON * (bb * (aa / s2)))
                    {
                        h[ix(l, l - 1)] = 0.0;
                        break;
                    }
                }
                l -= 1;
            }
            let mut x = h[ix(e, e)];
            if l == e {
                ev[e] = C64::new(x + t, 0.0);
                nn -= 1;
                break;
            }
            let mut y = h[ix(e - 1, e - 1)];
            let mut w = h[ix(e, e - 1)] * h[ix(e - 1, e)];
            if l + 1 == e {
                let p = 0.5 * (y - x);
                let q = p * p + w;
                let z = q.abs().sqrt();
                x += t;
                if q >= 0.0 {
                    let z = p + z.copysign(p);
                    ev[e - 1] = C64::new(x + z, 0.0);
                    ev[e] = C64::new(if z != 0.0 { x - w / z } else { x + z }, 0.0);
                } else {
                    ev[e - 1] = C64::new(x + p, z);
                    ev[e] = C64::new(x + p, -z);
                }
                nn -= 2;
                break;
            }
            if its == 60 {
                return Err(LtiError::NoConvergence {
                    routine: "Hessenberg QR (hqr)".into(),
                    reason: format!("eigenvalue {e} not found after 60 iterations"),
                });
            }
            if its % 10 == 0 && its > 0 {
                // exceptional shift
                t += x;
                for i in 0..=e {
                    h[ix(i, i)] -= x;
                }
                let s = h[ix(e, e - 1)].abs() + h[ix(e - 1, e - 2)].abs();
                x = 0.75 * s;
                y = x;
                w = -0.4375 * s * s;
            }
            its += 1;
            // form the shift and look for two consecutive small subdiagonal elements
            let mut m = e - 2;
            let (mut p, mut q, mut r);
            loop {
                let z = h[ix(m, m)];
                let rr = x - z;
                let ss = y - z;
                p = (rr * ss - w) / h[ix(m + 1, m)] + h[ix(m, m + 1)];
                q = h[ix(m + 1, m + 1)] - z - rr - ss;
                r = h[ix(m + 2, m + 1)];
                let s = p.abs() + q.abs() + r.abs();
                p /= s;
                q /= s;
                r /= s;
                if m == l {
                    break;
                }
                let u = h[ix(m, m - 1)].abs() * (q.abs() + r.abs());
                let v = p.abs() * (h[ix(m - 1, m - 1)].abs() + z.abs() + h[ix(m + 1, m + 1)].abs());
                if u + v == v {
                    break;
                }
                m -= 1;
            }
            for i in m + 2..=e {
                h[ix(i, i - 2)] = 0.0;
                if i != m + 2 {
                    h[ix(i, i - 3)] = 0.0;
                }
            }
            // double QR step on rows l..=e and columns m..=e
            let mut xk = 0.0f64;
            for k in m..e {
                if k != m {
                    p = h[ix(k, k - 1)];
                    q = h[ix(k + 1, k - 1)];
                    r = if k + 1 != e { h[ix(k + 2, k - 1)] } else { 0.0 };
                    xk = p.abs() + q.abs() + r.abs();
                    if xk != 0.0 {
                        p /= xk;
                        q /= xk;
                        r /= xk;
                    }
                }
                let s = (p * p + q * q + r * r).sqrt().copysign(p);
                if s == 0.0 {
                    continue;
                }
                if k == m {
                    if l != m {
                        h[ix(k, k - 1)] = -h[ix(k, k - 1)];
                    }
                } else {
                    h[ix(k, k - 1)] = -s * xk;
                }
                p += s;
                let (hx, hy, hz) = (p / s, q / s, r / s);
                q /= p;
                r /= p;
                let three = k + 1 != e;
                // row modification: rows k..k+2 (consecutive in each column), columns k..=e
                if three {
                    for j in k..=e {
                        let col = &mut h[j * n + k..j * n + k + 3];
                        let pp = madd::<FMA>(r, col[2], madd::<FMA>(q, col[1], col[0]));
                        col[2] = madd::<FMA>(-pp, hz, col[2]);
                        col[1] = madd::<FMA>(-pp, hy, col[1]);
                        col[0] = madd::<FMA>(-pp, hx, col[0]);
                    }
                } else {
                    for j in k..=e {
                        let col = &mut h[j * n + k..j * n + k + 2];
                        let pp = madd::<FMA>(q, col[1], col[0]);
                        col[1] = madd::<FMA>(-pp, hy, col[1]);
                        col[0] = madd::<FMA>(-pp, hx, col[0]);
                    }
                }
                // column modification: columns k..k+2, rows l..=min(e, k+3)
                let imax = e.min(k + 3);
                let (left, right) = h.split_at_mut((k + 1) * n);
                let ck = &mut left[k * n + l..k * n + imax + 1];
                let (mid, rest) = right.split_at_mut(n);
                let ck1 = &mut mid[l..=imax];
                if three {
                    let ck2 = &mut rest[l..=imax];
                    for ((a, b), c) in ck.iter_mut().zip(ck1.iter_mut()).zip(ck2.iter_mut()) {
                        let pp = madd::<FMA>(hz, *c, madd::<FMA>(hy, *b, hx * *a));
                        *c = madd::<FMA>(-pp, r, *c);
                        *b = madd::<FMA>(-pp, q, *b);
                        *a -= pp;
                    }
                } else {
                    for (a, b) in ck.iter_mut().zip(ck1.iter_mut()) {
                        let pp = madd::<FMA>(hy, *b, hx * *a);
                        *b = madd::<FMA>(-pp, q, *b);
                        *a -= pp;
                    }
                }
            }
        }
    }
    Ok(ev)
}

/// `Σ aᵢ bᵢ` with four partial sums, so that the loop is vectorised (a single running sum
/// would fix the order of the additions and keep it scalar).
#[inline(always)]
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let (ra, rb) = (ca.remainder(), cb.remainder());
    for (x, y) in ca.zip(cb) {
        for i in 0..4 {
            acc[i] += x[i] * y[i];
        }
    }
    let mut s = (acc[0] + acc[2]) + (acc[1] + acc[3]);
    for (x, y) in ra.iter().zip(rb) {
        s += x * y;
    }
    s
}

/// Householder vector for `x`: returns `(v, β, α)` with `(I − β v vᵀ) x = α e₁`, `v₀ = x₀ − α`.
#[inline(always)]
fn householder(x: &[f64], v: &mut [f64]) -> Option<(f64, f64)> {
    let ss = dot(x, x);
    let nrm = if ss.is_finite() && ss > 1e-280 {
        ss.sqrt()
    } else {
        x.iter().fold(0.0f64, |acc, &t| acc.hypot(t)) // avoid under/overflow
    };
    if nrm == 0.0 || x.len() < 2 {
        return None;
    }
    let alpha = if x[0] >= 0.0 { -nrm } else { nrm };
    v[..x.len()].copy_from_slice(x);
    v[0] -= alpha;
    let vtv = dot(&v[..x.len()], &v[..x.len()]);
    if vtv == 0.0 {
        return None;
    }
    Some((2.0 / vtv, alpha))
}

/// `a·b + c`: fused (one rounding, one instruction) when `FMA` is set, i.e. in the AVX2 + FMA
/// builds of the kernels, the plain expression otherwise (where `mul_add` would call the slow
/// software `fma`).
#[inline(always)]
fn madd<const FMA: bool>(a: f64, b: f64, c: f64) -> f64 {
    if FMA {
        a.mul_add(b, c)
    } else {
        a * b + c
    }
}

/// The invariant behind the `FMA = true` instantiations of [`vdot`], [`axpy`], [`axpy2`] and
/// [`dot_axpy`]: they call AVX2 + FMA intrinsics, so they may only be reached from code that
/// runs after the CPU's support was detected (today only [`sr_reduce_avx2`]). Checked in debug
/// builds (the tests), a no-op in release.
#[cfg(target_arch = "x86_64")]
#[inline(always)]
fn debug_assert_avx2_fma() {
    debug_assert!(
        is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma"),
        "an FMA = true kernel was reached without AVX2 + FMA detected"
    );
}

/// `Σ aᵢ bᵢ` (over the common length) for the reflector updates: with `FMA` set (only
/// inside [`sr_reduce_avx2`]) the AVX2 + FMA kernel [`avx::dot`], else a plain loop.
#[inline(always)]
fn vdot<const FMA: bool>(a: &[f64], b: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if FMA {
        debug_assert_avx2_fma();
        // SAFETY: FMA is set only in `sr_reduce_avx2`, which runs after the CPU's AVX2 and FMA
        // support was detected.
        return unsafe { avx::dot(a, b) };
    }
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `y ← y + t·x` (over the common length): [`avx::axpy`] with `FMA` set, else a plain loop.
#[inline(always)]
fn axpy<const FMA: bool>(y: &mut [f64], t: f64, x: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if FMA {
        debug_assert_avx2_fma();
        // SAFETY: as in `vdot`.
        unsafe { avx::axpy(y, t, x) };
        return;
    }
    for (a, b) in y.iter_mut().zip(x) {
        *a += t * b;
    }
}

/// `y ← y + a·x₁ + b·x₂` (over the common length): [`avx::axpy2`] with `FMA` set, else a
/// plain loop.
#[inline(always)]
fn axpy2<const FMA: bool>(y: &mut [f64], a: f64, x1: &[f64], b: f64, x2: &[f64]) {
    #[cfg(target_arch = "x86_64")]
    if FMA {
        debug_assert_avx2_fma();
        // SAFETY: as in `vdot`.
        unsafe { avx::axpy2(y, a, x1, b, x2) };
        return;
    }
    for ((y, p), q) in y.iter_mut().zip(x1).zip(x2) {
        *y += a * p + b * q;
    }
}

/// `y ← y + t·x` and return `x·v` (over the common length) in one pass over `x`:
/// [`avx::dot_axpy`] with `FMA` set, else a plain loop.
#[inline(always)]
fn dot_axpy<const FMA: bool>(y: &mut [f64], t: f64, x: &[f64], v: &[f64]) -> f64 {
    #[cfg(target_arch = "x86_64")]
    if FMA {
        debug_assert_avx2_fma();
        // SAFETY: as in `vdot`.
        return unsafe { avx::dot_axpy(y, t, x, v) };
    }
    let mut s = 0.0;
    for ((y, x), v) in y.iter_mut().zip(x).zip(v) {
        *y += t * x;
        s += x * v;
    }
    s
}

/// AVX2 + FMA kernels of the square-reduced reduction. The vectors are short (`1..n`, and the
/// triangular columns of [`skew_rank2`] shorter still), so they are written with explicit
/// four-wide registers down to the last three entries: the compiler's auto-vectorised loops
/// (sixteen entries per iteration) ran most of such vectors through their scalar remainder.
#[cfg(target_arch = "x86_64")]
mod avx {
    use std::arch::x86_64::{
        __m256d, __m256i, _mm256_add_pd, _mm256_castpd256_pd128, _mm256_cmpgt_epi64,
        _mm256_extractf128_pd, _mm256_fmadd_pd, _mm256_loadu_pd, _mm256_maskload_pd,
        _mm256_maskstore_pd, _mm256_set1_epi64x, _mm256_set1_pd, _mm256_set_epi64x,
        _mm256_setzero_pd, _mm256_storeu_pd, _mm_add_pd, _mm_cvtsd_f64, _mm_unpackhi_pd,
    };

    /// Sum of the four lanes.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn hsum(v: __m256d) -> f64 {
        let s = _mm_add_pd(_mm256_castpd256_pd128(v), _mm256_extractf128_pd::<1>(v));
        _mm_cvtsd_f64(_mm_add_pd(s, _mm_unpackhi_pd(s, s)))
    }

    /// The lane mask of the first `r < 4` lanes (for the masked loads and stores of a tail).
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    fn tail_mask(r: usize) -> __m256i {
        _mm256_cmpgt_epi64(_mm256_set1_epi64x(r as i64), _mm256_set_epi64x(3, 2, 1, 0))
    }

    /// `Σ aᵢ bᵢ` over the common length, two accumulators of four, a masked tail.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) unsafe fn dot(a: &[f64], b: &[f64]) -> f64 {
        let len = a.len().min(b.len());
        let (pa, pb) = (a.as_ptr(), b.as_ptr());
        let (mut acc0, mut acc1) = (_mm256_setzero_pd(), _mm256_setzero_pd());
        let mut i = 0;
        // SAFETY: the plain loads read entries i..i+4 (i+4..i+8) with i + 4 ≤ len (i + 8 ≤
        // len); the masked ones only the lanes below len.
        unsafe {
            while i + 8 <= len {
                acc0 =
                    _mm256_fmadd_pd(_mm256_loadu_pd(pa.add(i)), _mm256_loadu_pd(pb.add(i)), acc0);
                acc1 = _mm256_fmadd_pd(
                    _mm256_loadu_pd(pa.add(i + 4)),
                    _mm256_loadu_pd(pb.add(i + 4)),
                    acc1,
                );
                i += 8;
            }
            if i + 4 <= len {
                acc0 =
                    _mm256_fmadd_pd(_mm256_loadu_pd(pa.add(i)), _mm256_loadu_pd(pb.add(i)), acc0);
                i += 4;
            }
            if i < len {
                let m = tail_mask(len - i);
                acc1 = _mm256_fmadd_pd(
                    _mm256_maskload_pd(pa.add(i), m),
                    _mm256_maskload_pd(pb.add(i), m),
                    acc1,
                );
            }
        }
        hsum(_mm256_add_pd(acc0, acc1))
    }

    /// `y ← y + t·x` over the common length, a masked tail.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) unsafe fn axpy(y: &mut [f64], t: f64, x: &[f64]) {
        let len = y.len().min(x.len());
        let (py, px) = (y.as_mut_ptr(), x.as_ptr());
        let tv = _mm256_set1_pd(t);
        let mut i = 0;
        // SAFETY: the plain accesses are to entries i..i+4 with i + 4 ≤ len, the masked ones
        // only to the lanes below len; y and x are distinct slices (y is borrowed mutably).
        unsafe {
            while i + 4 <= len {
                let r = _mm256_fmadd_pd(tv, _mm256_loadu_pd(px.add(i)), _mm256_loadu_pd(py.add(i)));
                _mm256_storeu_pd(py.add(i), r);
                i += 4;
            }
            if i < len {
                let m = tail_mask(len - i);
                let r = _mm256_fmadd_pd(
                    tv,
                    _mm256_maskload_pd(px.add(i), m),
                    _mm256_maskload_pd(py.add(i), m),
                );
                _mm256_maskstore_pd(py.add(i), m, r);
            }
        }
    }

    /// `y ← y + a·x₁ + b·x₂` over the common length, a masked tail.
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) unsafe fn axpy2(y: &mut [f64], a: f64, x1: &[f64], b: f64, x2: &[f64]) {
        let len = y.len().min(x1.len()).min(x2.len());
        let (py, p1, p2) = (y.as_mut_ptr(), x1.as_ptr(), x2.as_ptr());
        let (av, bv) = (_mm256_set1_pd(a), _mm256_set1_pd(b));
        let mut i = 0;
        // SAFETY: as in `axpy`.
        unsafe {
            while i + 4 <= len {
                let r = _mm256_fmadd_pd(av, _mm256_loadu_pd(p1.add(i)), _mm256_loadu_pd(py.add(i)));
                let r = _mm256_fmadd_pd(bv, _mm256_loadu_pd(p2.add(i)), r);
                _mm256_storeu_pd(py.add(i), r);
                i += 4;
            }
            if i < len {
                let m = tail_mask(len - i);
                let r = _mm256_fmadd_pd(
                    av,
                    _mm256_maskload_pd(p1.add(i), m),
                    _mm256_maskload_pd(py.add(i), m),
                );
                let r = _mm256_fmadd_pd(bv, _mm256_maskload_pd(p2.add(i), m), r);
                _mm256_maskstore_pd(py.add(i), m, r);
            }
        }
    }

    /// `y ← y + t·x` and return `x·v` over the common length (one pass over `x`).
    ///
    /// # Safety
    /// The CPU must support AVX2 and FMA.
    #[target_feature(enable = "avx2,fma")]
    #[inline]
    pub(super) unsafe fn dot_axpy(y: &mut [f64], t: f64, x: &[f64], v: &[f64]) -> f64 {
        let len = y.len().min(x.len()).min(v.len());
        let (py, px, pv) = (y.as_mut_ptr(), x.as_ptr(), v.as_ptr());
        let tv = _mm256_set1_pd(t);
        let mut acc = _mm256_setzero_pd();
        let mut i = 0;
        // SAFETY: as in `axpy`.
        unsafe {
            while i + 4 <= len {
                let xv = _mm256_loadu_pd(px.add(i));
                acc = _mm256_fmadd_pd(xv, _mm256_loadu_pd(pv.add(i)), acc);
                _mm256_storeu_pd(
                    py.add(i),
                    _mm256_fmadd_pd(tv, xv, _mm256_loadu_pd(py.add(i))),
                );
                i += 4;
            }
            if i < len {
                let m = tail_mask(len - i);
                let xv = _mm256_maskload_pd(px.add(i), m);
                acc = _mm256_fmadd_pd(xv, _mm256_maskload_pd(pv.add(i), m), acc);
                let r = _mm256_fmadd_pd(tv, xv, _mm256_maskload_pd(py.add(i), m));
                _mm256_maskstore_pd(py.add(i), m, r);
            }
        }
        hsum(acc)
    }
}

/// `X[r0..r0+len, cols] ← (I − β v vᵀ) X[r0..r0+len, cols]` for a column-major `n`-row `X`
/// (one dot product and one update per column).
#[inline(always)]
fn reflect_rows<const FMA: bool>(
    x: &mut [f64],
    n: usize,
    r0: usize,
    v: &[f64],
    beta: f64,
    cols: std::ops::Range<usize>,
) {
    let len = v.len();
    for j in cols {
        let col = &mut x[j * n + r0..j * n + r0 + len];
        let s = beta * vdot::<FMA>(col, v);
        axpy::<FMA>(col, -s, v);
    }
}

/// `X[0..rows, c0..c0+len] ← X[0..rows, c0..c0+len] (I − β v vᵀ)` for a column-major `n`-row
/// `X`: `w = X v` by columns, then the rank-one update by columns.
#[inline(always)]
fn reflect_cols<const FMA: bool>(
    x: &mut [f64],
    n: usize,
    c0: usize,
    v: &[f64],
    beta: f64,
    rows: usize,
    w: &mut [f64],
) {
    let w = &mut w[..rows];
    w.iter_mut().for_each(|t| *t = 0.0);
    let col = |jj: usize| (c0 + jj) * n..(c0 + jj) * n + rows;
    let mut jj = 0;
    while jj + 2 <= v.len() {
        axpy2::<FMA>(w, v[jj], &x[col(jj)], v[jj + 1], &x[col(jj + 1)]);
        jj += 2;
    }
    if jj < v.len() {
        axpy::<FMA>(w, v[jj], &x[col(jj)]);
    }
    for (jj, &vj) in v.iter().enumerate() {
        axpy::<FMA>(&mut x[(c0 + jj) * n..(c0 + jj) * n + rows], -beta * vj, w);
    }
}

/// `S₂₂ ← P S₂₂ P` for the trailing block `S[k.., k..]` of a skew-symmetric column-major
/// `n × n` `S` stored by its strict upper triangle (entries `S[r, c]`, `r < c`; the rest is
/// not read), `P = I − β v vᵀ`. Since `vᵀ S₂₂ v = 0`, `P S₂₂ P = S₂₂ + v uᵀ − u vᵀ` with
/// `u = β S₂₂ v` (the skew analogue of the symmetric rank-two update of LAPACK's `dsytrd`):
/// `2 len²` flops instead of `8 len²` for two full reflector products. `u` is workspace.
#[inline(always)]
fn skew_rank2<const FMA: bool>(
    s: &mut [f64],
    n: usize,
    k: usize,
    v: &[f64],
    beta: f64,
    u: &mut [f64],
) {
    let len = v.len();
    let u = &mut u[..len];
    u.iter_mut().for_each(|t| *t = 0.0);
    // u = S₂₂ v from the upper triangle: column c holds S[r, c] (r < c), which contributes
    // S[r, c] v_c to u_r and S[c, r] v_r = −S[r, c] v_r to u_c.
    for c in 1..len {
        let col = &s[(k + c) * n + k..(k + c) * n + k + c];
        u[c] -= dot_axpy::<FMA>(&mut u[..c], v[c], col, &v[..c]);
    }
    u.iter_mut().for_each(|t| *t *= beta);
    for c in 1..len {
        let (uc, vc) = (u[c], v[c]);
        let col = &mut s[(k + c) * n + k..(k + c) * n + k + c];
        axpy2::<FMA>(col, uc, &v[..c], -vc, &u[..c]);
    }
}

/// `G ← P G P` for a skew-symmetric `G` stored by its strict upper triangle and `P` acting on
/// the indices `k..k+len`: the block `G[0..k, k..]` from the right (`G[k.., 0..k]` is its
/// negative transpose, not stored), the trailing block by [`skew_rank2`].
#[inline(always)]
fn skew_reflect<const FMA: bool>(
    g: &mut [f64],
    n: usize,
    k: usize,
    v: &[f64],
    beta: f64,
    w: &mut [f64],
) {
    if k > 0 {
        reflect_cols::<FMA>(g, n, k, v, beta, k, w);
    }
    skew_rank2::<FMA>(g, n, k, v, beta, w);
}

/// The Paige–Van Loan reduction of the skew-Hamiltonian `[A G; Q Aᵀ]` to `[W R; 0 Wᵀ]`, `W`
/// upper Hessenberg left in `a` (column-major `n × n`; `g`, `q` skew-symmetric, read and
/// written by their strict upper triangles only, and overwritten); see
/// [`hamiltonian_eigs_sr`]. Step `j` (`k = j + 1`) zeroes `Q[k+1.., j]` by `diag(P₁, P₁)`,
/// `Q[k, j]` by a symplectic Givens rotation in the plane `(k, n + k)` and `A[k+1.., j]` by
/// `diag(P₂, P₂)` (Van Loan 1984; Benner, Kressner & Mehrmann 2005). Since the rows and columns
/// `0..=j` of `Q` are zero after step `j`, the reflectors touch only its trailing block (and,
/// for `P₁`, the column being zeroed); the skew blocks are updated by rank-two corrections
/// ([`skew_rank2`]). About `12n³` flops (`6n³` multiply-adds; `20n³` with full reflector
/// products on the skew blocks). Compiled for AVX2 + FMA when the CPU has them (the
/// loops are then vectorised four wide with fused multiply-adds), as `freq.rs` does for its
/// kernel.
fn sr_reduce(a: &mut [f64], g: &mut [f64], q: &mut [f64], n: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        if is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma") {
            // SAFETY: the CPU supports AVX2 and FMA (checked just above).
            unsafe { sr_reduce_avx2(a, g, q, n) };
            return;
        }
    }
    sr_reduce_body::<false>(a, g, q, n);
}

/// # Safety
/// The CPU must support AVX2 and FMA.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
unsafe fn sr_reduce_avx2(a: &mut [f64], g: &mut [f64], q: &mut [f64], n: usize) {
    sr_reduce_body::<true>(a, g, q, n);
}

#[inline(always)]
fn sr_reduce_body<const FMA: bool>(a: &mut [f64], g: &mut [f64], q: &mut [f64], n: usize) {
    let mut v = vec![0.0; n];
    let mut w = vec![0.0; n];
    let mut x = vec![0.0; n];
    for j in 0..n.saturating_sub(1) {
        let k = j + 1;
        let len = n - k;
        // (a) zero Q[k+1.., j] by diag(P₁, P₁); Q[k.., j] = −Q[j, k..] (upper triangle)
        for (i, xi) in x[..len].iter_mut().enumerate() {
            *xi = -q[j + (k + i) * n];
        }
        if let Some((beta, alpha)) = householder(&x[..len], &mut v) {
            let vv = &v[..len];
            reflect_rows::<FMA>(a, n, k, vv, beta, j..n);
            reflect_cols::<FMA>(a, n, k, vv, beta, n, &mut w);
            skew_reflect::<FMA>(g, n, k, vv, beta, &mut w);
            // Q: rows and columns 0..j are zero; column j becomes α e₁ (Q[j, k] = −α)
            skew_rank2::<FMA>(q, n, k, vv, beta, &mut w);
            q[j + k * n] = -alpha;
            for i in k + 1..n {
                q[j + i * n] = 0.0;
            }
        }
        // (b) zero Q[k, j] by a symplectic Givens rotation in the plane (k, n+k): rows k of
        // A and Q, columns k of A and G (the other blocks follow by the structure)
        let (akj, qkj) = (a[k + j * n], -q[j + k * n]);
        let r = akj.hypot(qkj);
        if qkj != 0.0 && r != 0.0 {
            let (c, s) = (akj / r, qkj / r);
            a[k + j * n] = r;
            q[j + k * n] = 0.0;
            for l in k + 1..n {
                // Q[k, l] = q[k + l n] (upper)
                let (akl, qkl) = (a[k + l * n], q[k + l * n]);
                a[k + l * n] = c * akl + s * qkl;
                q[k + l * n] = -s * akl + c * qkl;
            }
            for i in 0..n {
                if i == k {
                    continue;
                }
                // G[i, k] = g[i + k n] above the diagonal, −g[k + i n] below
                let gi = if i < k { i + k * n } else { k + i * n };
                let sg = if i < k { 1.0 } else { -1.0 };
                let (aik, gik) = (a[i + k * n], sg * g[gi]);
                a[i + k * n] = c * aik + s * gik;
                g[gi] = sg * (-s * aik + c * gik);
            }
        }
        // (c) zero A[k+1.., j] by diag(P₂, P₂); Q has only its trailing block left
        x[..len].copy_from_slice(&a[j * n + k..j * n + n]);
        if let Some((beta, alpha)) = householder(&x[..len], &mut v) {
            let vv = &v[..len];
            reflect_rows::<FMA>(a, n, k, vv, beta, k..n);
            reflect_cols::<FMA>(a, n, k, vv, beta, n, &mut w);
            skew_reflect::<FMA>(g, n, k, vv, beta, &mut w);
            skew_rank2::<FMA>(q, n, k, vv, beta, &mut w);
            a[k + j * n] = alpha;
            for i in k + 1..n {
                a[i + j * n] = 0.0;
            }
        }
    }
}

/// Eigenvalues of the Hamiltonian `H` (`2n × 2n`) by Van Loan's square-reduced method ("A
/// symplectic method for approximating all the eigenvalues of a Hamiltonian matrix", *Linear
/// Algebra Appl.* 61 (1984) 233–251): `N = H²` is skew-Hamiltonian, `N = [N₁₁ N₁₂; N₂₁ N₁₁ᵀ]`
/// with `N₁₂`, `N₂₁` skew-symmetric, and the Paige–Van Loan reduction by orthogonal symplectic
/// Householder (`diag(P, P)`) and Givens (planes `k, n+k`) similarities brings it to
/// `[W R; 0 Wᵀ]` with `W` upper Hessenberg (Benner, Kressner & Mehrmann, "Skew-Hamiltonian and
/// Hamiltonian eigenvalue problems", 2005). The eigenvalues of `H` are `±√μ`, `μ ∈ λ(W)`.
///
/// Returns `(μᵢ, ‖N‖_F)`; the square root `λ = √μ` loses accuracy for `|μ| ≪ ‖N‖` (absolute
/// error `≈ ε‖N‖/(2|λ|)`), which the caller checks. Cost `≈ 12n³` for the reduction, `2n³` for
/// `N` ([`square_blocks`]) and an `n × n` Hessenberg QR, against `≈ 80n³` for the unstructured
/// `2n × 2n` problem.
fn hamiltonian_eigs_sr(hf: &HamiltonianFactors) -> Result<(Vec<C64>, f64)> {
    let n = hf.f.nrows();
    let (mut a, mut g, mut q, nnorm) = square_blocks(hf);
    sr_reduce(&mut a, &mut g, &mut q, n);
    let mu = hqr(&mut a, n)?;
    Ok((mu, nnorm))
}

/// The blocks of `N = H² = [N₁₁ N₁₂; N₂₁ N₁₁ᵀ]` for `H = [F  G₁; Q₁  −Fᵀ]`,
/// `G₁ = σ₁Z₁Z₁ᵀ`, `Q₁ = −σ₂Z₂Z₂ᵀ` (column-major `n × n`), and `‖N‖_F`:
///
/// ```text
/// N₁₁ = F² + G₁Q₁ = F² − σ₁σ₂ Z₁ (Z₁ᵀZ₂) Z₂ᵀ,
/// N₁₂ = F G₁ − G₁ Fᵀ = σ₁ (X Z₁ᵀ − Z₁ Xᵀ),   X = F Z₁,
/// N₂₁ = Q₁ F − Fᵀ Q₁ = σ₂ (Y Z₂ᵀ − Z₂ Yᵀ),   Y = Fᵀ Z₂,
/// ```
///
/// so `N₁₂`, `N₂₁` are skew-symmetric by construction and only `F²` costs `2n³` flops.
fn square_blocks(hf: &HamiltonianFactors) -> (Vec<f64>, Vec<f64>, Vec<f64>, f64) {
    let HamiltonianFactors {
        f, z1, z2, s1, s2, ..
    } = hf;
    let n = f.nrows();
    let mut n11 = f * f;
    let cross = z1.transpose() * z2; // m × p
    let left = z1 * &cross; // n × p
    n11 -= (left * z2.transpose()) * faer::Scale(s1 * s2);
    let x = f * z1;
    let y = f.transpose() * z2;
    let mut a = vec![0.0; n * n];
    let mut g = vec![0.0; n * n];
    let mut q = vec![0.0; n * n];
    let (mut s11, mut s12, mut s21) = (0.0, 0.0, 0.0);
    for j in 0..n {
        for i in 0..n {
            let v = n11[(i, j)];
            a[i + j * n] = v;
            s11 += v * v;
        }
        for i in 0..j {
            let mut gv = 0.0;
            for k in 0..z1.ncols() {
                gv += x[(i, k)] * z1[(j, k)] - z1[(i, k)] * x[(j, k)];
            }
            let mut qv = 0.0;
            for k in 0..z2.ncols() {
                qv += y[(i, k)] * z2[(j, k)] - z2[(i, k)] * y[(j, k)];
            }
            let (gv, qv) = (s1 * gv, s2 * qv);
            g[i + j * n] = gv;
            g[j + i * n] = -gv;
            q[i + j * n] = qv;
            q[j + i * n] = -qv;
            s12 += gv * gv;
            s21 += qv * qv;
        }
    }
    (a, g, q, (2.0 * s11 + 2.0 * s12 + 2.0 * s21).sqrt())
}

/// The benchmark generator (`benches/common/mod.rs`: splitmix64 uniforms and the
/// skew-plus-damping `A` whose python twin is quoted there), shared with `benches/hinf.rs` so
/// the slycot reference values of the tests and the benchmark's systems come from one piece of
/// code.
#[cfg(test)]
#[path = "../benches/common/mod.rs"]
#[allow(dead_code)]
mod bench_common;

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    // the benchmark generator, shared with benches/hinf.rs (see `bench_common`)
    use super::bench_common::{gen_matrices, SplitMix};

    fn gen_system(n: usize, m: usize, p: usize, seed: u64) -> Ss {
        let (a, b, c, d) = gen_matrices(n, m, p, seed);
        Ss::new(a, b, c, d, TimeDomain::Continuous).unwrap()
    }

    /// Tustin image with step h of a continuous system, sampled with period dt:
    /// `M = (I − Ah/2)⁻¹, A_d = (I + Ah/2) M, B_d = √h M B, C_d = √h C M, D_d = D + C M B h/2`.
    fn tustin(sys: &Ss, h: f64, dt: f64) -> Ss {
        let n = sys.nstates();
        let (a, b, c, d) = (sys.a(), sys.b(), sys.c(), sys.d());
        let eye = Mat::<f64>::identity(n, n);
        let iminus = &eye - a * faer::Scale(h / 2.0);
        let iplus = &eye + a * faer::Scale(h / 2.0);
        let minv = linalg::solve(iminus.as_ref(), eye.as_ref(), "I - Ah/2").unwrap();
        let ad = &iplus * &minv;
        let bd = &minv * b * faer::Scale(h.sqrt());
        let cd = c * &minv * faer::Scale(h.sqrt());
        let dd = d + c * &minv * b * faer::Scale(h / 2.0);
        Ss::new(ad, bd, cd, dd, TimeDomain::Discrete(dt)).unwrap()
    }

    /// Independent reference evaluator: dense complex LU of `(zI − A)` on the unbalanced
    /// matrices and faer's SVD.
    fn sigma_dense(sys: &Ss, w: f64) -> f64 {
        let (p, m) = (sys.noutputs(), sys.ninputs());
        let dc = linalg::to_complex(sys.d().as_ref());
        if w.is_infinite() {
            return dc.singular_values().unwrap()[0];
        }
        let z = sys.domain().frequency_point(w);
        let n = sys.nstates();
        let mut zi = Mat::from_fn(n, n, |i, j| C64::new(-sys.a()[(i, j)], 0.0));
        for i in 0..n {
            zi[(i, i)] += z;
        }
        let bc = linalg::to_complex(sys.b().as_ref());
        let x = linalg::solve_complex(zi.as_ref(), bc.as_ref(), "zI - A").unwrap();
        let g = linalg::to_complex(sys.c().as_ref()) * &x + dc;
        assert_eq!((g.nrows(), g.ncols()), (p, m));
        g.singular_values().unwrap()[0]
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs().max(f64::MIN_POSITIVE)
    }

    fn siso(num: &[f64], den: &[f64], domain: TimeDomain) -> Ss {
        // controllable canonical form of num/den (den monic after scaling), deg num ≤ deg den
        let lead = den[0];
        let den: Vec<f64> = den.iter().map(|x| x / lead).collect();
        let n = den.len() - 1;
        let mut nm = vec![0.0; n + 1 - num.len()];
        nm.extend(num.iter().map(|x| x / lead));
        let d = nm[0];
        let a = Mat::from_fn(n, n, |i, j| {
            if i == 0 {
                -den[j + 1]
            } else if i == j + 1 {
                1.0
            } else {
                0.0
            }
        });
        let b = Mat::from_fn(n, 1, |i, _| if i == 0 { 1.0 } else { 0.0 });
        let c = Mat::from_fn(1, n, |_, j| nm[j + 1] - d * den[j + 1]);
        let dm = Mat::from_fn(1, 1, |_, _| d);
        Ss::new(a, b, c, dm, domain).unwrap()
    }

    /// Check the two defining properties against the dense evaluator.
    fn check_consistent(sys: &Ss, r: &HinfNorm) {
        let at_peak = sigma_dense(sys, r.peak_frequency);
        assert!(
            rel(at_peak, r.value) < 1e-9,
            "sigma at the reported peak {} = {at_peak}, value {}",
            r.peak_frequency,
            r.value
        );
    }

    #[test]
    fn first_order_peak_at_dc() {
        let s = siso(&[1.0], &[1.0, 1.0], TimeDomain::Continuous);
        let r = s.hinf_norm().unwrap();
        assert!(rel(r.value, 1.0) < 1e-14, "{r:?}");
        assert_eq!(r.peak_frequency, 0.0);
    }

    #[test]
    fn lightly_damped_second_order() {
        for zeta in [1e-3, 1e-4] {
            let wn = 3.0f64;
            let s = siso(
                &[wn * wn],
                &[1.0, 2.0 * zeta * wn, wn * wn],
                TimeDomain::Continuous,
            );
            let r = s.hinf_norm().unwrap();
            let want = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
            let wpk = wn * (1.0 - 2.0 * zeta * zeta).sqrt();
            assert!(rel(r.value, want) < 1e-9, "zeta={zeta}: {r:?} want {want}");
            // the peak is flat to second order: |δω| ~ ζ ω_n √tol
            assert!(
                (r.peak_frequency - wpk).abs() < 1e-6 * wpk,
                "zeta={zeta}: {} vs {wpk}",
                r.peak_frequency
            );
            check_consistent(&s, &r);
            assert_eq!(s.linf_norm().unwrap(), r);
        }
    }

    #[test]
    fn biproper_peak_at_infinity() {
        // (s + 0.5)/(s + 1) increases monotonically to 1 as ω → ∞
        let s = siso(&[1.0, 0.5], &[1.0, 1.0], TimeDomain::Continuous);
        let r = s.hinf_norm().unwrap();
        assert_eq!(r.value, 1.0);
        assert_eq!(r.peak_frequency, f64::INFINITY);
        // MIMO: D = diag(2, 0.1) dominating a small stable part
        let a = Mat::from_fn(2, 2, |i, j| [[-1.0, 0.3], [-0.3, -2.0]][i][j]);
        let b = Mat::from_fn(2, 2, |i, j| [[0.1, 0.0], [0.0, 0.1]][i][j]);
        let c = Mat::from_fn(2, 2, |i, j| [[-1.0, 0.0], [0.5, 1.0]][i][j]);
        let d = Mat::from_fn(2, 2, |i, j| [[2.0, 0.0], [0.0, 0.1]][i][j]);
        let s = Ss::new(a, b, c, d, TimeDomain::Continuous).unwrap();
        let r = s.hinf_norm().unwrap();
        // is the peak really at ∞? check a fine grid never exceeds σ̄(D) = 2
        let mut top = 0.0f64;
        for k in 0..400 {
            let w = 10f64.powf(-3.0 + 7.0 * k as f64 / 399.0);
            top = top.max(sigma_dense(&s, w));
        }
        assert!(top < 2.0);
        assert_eq!(r.peak_frequency, f64::INFINITY);
        assert!(rel(r.value, 2.0) < 1e-15);
    }

    #[test]
    fn static_gain() {
        let d = Mat::from_fn(2, 3, |i, j| [[1.0, 2.0, 0.0], [0.0, -1.0, 3.0]][i][j]);
        let want = linalg::to_complex(d.as_ref()).singular_values().unwrap()[0];
        for dom in [TimeDomain::Continuous, TimeDomain::Discrete(0.1)] {
            let s = Ss::gain(d.clone(), dom).unwrap();
            let r = s.hinf_norm().unwrap();
            assert!(rel(r.value, want) < 1e-14);
            assert_eq!(r.peak_frequency, 0.0);
        }
        let s = Ss::gain(Mat::zeros(0, 2), TimeDomain::Continuous).unwrap();
        assert_eq!(s.hinf_norm().unwrap().value, 0.0);
    }

    #[test]
    fn zero_system() {
        let s = Ss::new(
            Mat::from_fn(2, 2, |i, j| if i == j { -1.0 } else { 0.0 }),
            Mat::zeros(2, 1),
            Mat::from_fn(1, 2, |_, _| 1.0),
            Mat::zeros(1, 1),
            TimeDomain::Continuous,
        )
        .unwrap();
        let r = s.hinf_norm().unwrap();
        assert_eq!(r.value, 0.0);
    }

    #[test]
    fn mimo_against_slycot() {
        // python: A=np.array([[-0.5,2.0,0.0],[-2.0,-0.5,1.0],[0.0,0.0,-3.0]]);B=np.array([[1.0,0.0],[0.0,1.0],[1.0,-1.0]]);C=np.array([[1.0,0.5,0.0],[0.0,1.0,2.0]]);D=np.array([[0.1,0.0],[0.2,-0.1]])
        //         slycot.ab13dd('C','I','N','D',3,2,2,A,np.eye(3),B,C,D,1e-12)
        //         -> (1.6714289713070234, 2.076321297385361)   (slycot 0.7.1)
        let s = Ss::from_rows(
            &[
                vec![-0.5, 2.0, 0.0],
                vec![-2.0, -0.5, 1.0],
                vec![0.0, 0.0, -3.0],
            ],
            &[vec![1.0, 0.0], vec![0.0, 1.0], vec![1.0, -1.0]],
            &[vec![1.0, 0.5, 0.0], vec![0.0, 1.0, 2.0]],
            &[vec![0.1, 0.0], vec![0.2, -0.1]],
            TimeDomain::Continuous,
        )
        .unwrap();
        let r = s.hinf_norm().unwrap();
        assert!(rel(r.value, 1.6714289713070234) < 1e-9, "{r:?}");
        assert!(rel(r.peak_frequency, 2.076321297385361) < 1e-4, "{r:?}");
        check_consistent(&s, &r);
    }

    #[test]
    fn stiff_against_slycot() {
        // poles -1e-3, -0.1±1j, -10, -1±100j, -1e4
        // python: A=np.array([[-1e-3,1.0,0,0,0,0,0],[0,-0.1,1.0,0,0,0,0],[0,-1.0,-0.1,0,0,0,0],[0,0,0,-10.0,1.0,0,0],[0,0,0,0,-1.0,100.0,0],[0,0,0,0,-100.0,-1.0,0],[0,0,0,0,0,0,-1e4]])
        //         B=np.array([[0,1.0],[1.0,0],[0,0],[1.0,1.0],[0,1.0],[1.0,0],[1e4,0]])
        //         C=np.array([[1e-3,1.0,0,1.0,0,1.0,1.0],[0,0,1.0,0,1.0,0,-1.0]]); D=np.zeros((2,2))
        //         slycot.ab13dd('C','I','N','D',7,2,2,A,np.eye(7),B,C,D,1e-12)
        //         -> (8.015168997629019, 0.9919747758616718)
        let s = Ss::from_rows(
            &[
                vec![-1e-3, 1.0, 0., 0., 0., 0., 0.],
                vec![0., -0.1, 1.0, 0., 0., 0., 0.],
                vec![0., -1.0, -0.1, 0., 0., 0., 0.],
                vec![0., 0., 0., -10.0, 1.0, 0., 0.],
                vec![0., 0., 0., 0., -1.0, 100.0, 0.],
                vec![0., 0., 0., 0., -100.0, -1.0, 0.],
                vec![0., 0., 0., 0., 0., 0., -1e4],
            ],
            &[
                vec![0., 1.0],
                vec![1.0, 0.],
                vec![0., 0.],
                vec![1.0, 1.0],
                vec![0., 1.0],
                vec![1.0, 0.],
                vec![1e4, 0.],
            ],
            &[
                vec![1e-3, 1.0, 0., 1.0, 0., 1.0, 1.0],
                vec![0., 0., 1.0, 0., 1.0, 0., -1.0],
            ],
            &[],
            TimeDomain::Continuous,
        )
        .unwrap();
        let r = s.hinf_norm().unwrap();
        assert!(rel(r.value, 8.015168997629019) < 1e-9, "{r:?}");
        assert!(rel(r.peak_frequency, 0.9919747758616718) < 1e-4, "{r:?}");
        check_consistent(&s, &r);
    }

    #[test]
    fn sixty_states_against_slycot() {
        // python (gensys as in gen_matrices' doc):
        //   A,B,C,D=gensys(60,3,2,60); slycot.ab13dd('C','I','N','D',60,3,2,A,np.eye(60),B,C,D,1e-12)
        //   -> (87.42588889888263, 2.1458332905315527)
        //   A,B,C,D=gensys(60,3,2,61); D=np.zeros((2,3)); slycot.ab13dd('C','I','N','D',60,3,2,A,np.eye(60),B,C,D,1e-12)
        //   -> (114.04877886961177, 2.7215411423290323)
        let s = gen_system(60, 3, 2, 60);
        let r = s.hinf_norm().unwrap();
        assert!(rel(r.value, 87.42588889888263) < 1e-9, "{r:?}");
        assert!(rel(r.peak_frequency, 2.1458332905315527) < 1e-4, "{r:?}");
        check_consistent(&s, &r);
        let (a, b, c, _) = gen_matrices(60, 3, 2, 61);
        let s = Ss::new(a, b, c, Mat::zeros(2, 3), TimeDomain::Continuous).unwrap();
        let r = s.hinf_norm().unwrap();
        assert!(rel(r.value, 114.04877886961177) < 1e-9, "{r:?}");
        assert!(rel(r.peak_frequency, 2.7215411423290323) < 1e-4, "{r:?}");
        check_consistent(&s, &r);
    }

    /// Regression: with γ_lb = σ̄(D) the test level sits a factor 1 + 2·10⁻¹⁰ above σ̄(D), so
    /// `R = γ²I − DᵀD` is nearly singular and the explicit Hamiltonian (3) loses the crossings
    /// of a finite peak just above σ̄(D) (slycot 0.7.1 AB13DD misses it as well and returns
    /// σ̄(D) = 23.5692225794808). Fixed by the compressed pencil (5).
    #[test]
    fn regression_peak_just_above_sigma_d() {
        // Reference by mpmath at 30 digits:
        // python: A=np.array([[-0.323,6.497,10.819],[-6.075,-0.572,-19.242],[-11.062,19.104,-0.653]]); B=np.array([[0.764,0.429],[2.668,0.413],[-1.352,-0.425]]); C=np.array([[-1.007,-0.808,0.19]]); D=np.array([[22.997,-5.162]])
        //         mpmath.mp.dps=30; sig=lambda w: max(mpmath.svd_c(mpmath.matrix(C)*mpmath.inverse(1j*w*mpmath.eye(3)-mpmath.matrix(A))*mpmath.matrix(B)+mpmath.matrix(D),compute_uv=False))
        //         r=mpmath.findroot(lambda w: mpmath.diff(sig,w), 24.145); (r, sig(r))
        //         -> (24.1449718837798583377871090764, 23.6581384375256786889958943832)
        //         slycot.ab13dd('C','I','N','D',3,2,1,A,np.eye(3),B,C,D,1e-12) -> (23.56922257948087, 23.361954141411434)
        let s = Ss::from_rows(
            &[
                vec![-0.323, 6.497, 10.819],
                vec![-6.075, -0.572, -19.242],
                vec![-11.062, 19.104, -0.653],
            ],
            &[vec![0.764, 0.429], vec![2.668, 0.413], vec![-1.352, -0.425]],
            &[vec![-1.007, -0.808, 0.19]],
            &[vec![22.997, -5.162]],
            TimeDomain::Continuous,
        )
        .unwrap();
        let r = s.hinf_norm().unwrap();
        assert!(rel(r.value, 23.658_138_437_525_68) < 1e-9, "{r:?}");
        assert!(rel(r.peak_frequency, 24.144971883779858) < 1e-4, "{r:?}");
        check_consistent(&s, &r);
    }

    /// Fast sampling puts slow poles next to z = 1 (here dt = 1 ms, resonances at 0.3 and
    /// 0.8 rad/s with ζ = 2e-3, 5e-3, in dense coordinates); the evaluator works with `A − I`
    /// and `e^{jωT} − 1` to avoid the cancellation in `e^{jωT} I − A`.
    #[test]
    fn fast_sampling_slow_resonance() {
        // python: rng=np.random.default_rng(7); n=6; dt=1e-3; Ac=blockdiag of [[-z*w, w*sqrt(1-z*z)], [-w*sqrt(1-z*z), -z*w]]
        //         for (z,w) in [(2e-3,0.3),(5e-3,0.8),(0.3,2.0)]; Q,_=np.linalg.qr(rng.standard_normal((n,n)))
        //         A=scipy.linalg.expm(Q@Ac@Q.T*dt); B=np.round(rng.standard_normal((n,1)),3); C=np.round(rng.standard_normal((1,n)),3)
        //         mpmath.mp.dps=40; sig=lambda w: abs((mpmath.matrix(C)*mpmath.lu_solve(mpmath.exp(1j*w*dt)*mpmath.eye(n)-mpmath.matrix(A),mpmath.matrix(B)))[0])
        //         golden-section maximisation of sig on [0.3(1-1e-3), 0.3(1+1e-3)], 200 steps
        //         -> peak 0.299_999_054_024_470_3 rad/s, value 1220655.5914944265604714
        //         slycot.ab13dd('D','I','N','D',6,1,1,A,np.eye(6),B,C,np.zeros((1,1)),1e-12) -> (1220655.5916318102, 0.0002999990540241578)
        let a = [
            [
                0.9998171339018516,
                9.471339437952211e-05,
                0.0006343542979907503,
                -0.0005463630680188774,
                -0.000567554003022776,
                0.0007501263218344129,
            ],
            [
                -0.0002946031240661398,
                0.9998624944610305,
                -6.201283501063026e-05,
                -0.0003187182185644843,
                0.0004930768607736008,
                0.0007971813004532437,
            ],
            [
                -0.0008608750111245667,
                -0.0003884389045804751,
                0.9995998700754972,
                -0.000870820268814223,
                0.00046889080795520336,
                0.0008150398955638131,
            ],
            [
                0.0002726827340534966,
                0.00030473613092382354,
                0.0009846476609075376,
                0.9998304720372306,
                0.00013857142487440667,
                0.00022281315976807449,
            ],
            [
                0.0007193661421122282,
                -0.00039835301041299615,
                -0.00035158425446868706,
                -3.1451022765084516e-05,
                0.9999631241899911,
                -7.802119705510452e-05,
            ],
            [
                -0.0004182766360301021,
                -0.0008120566923688816,
                -0.001017385697701345,
                0.00021491330968320509,
                -5.057432927462187e-05,
                0.9997136974822269,
            ],
        ];
        let b = [-0.033, 0.884, -0.584, -0.112, 0.11, 0.064];
        let c = [-1.225, 0.076, 1.359, -1.547, 0.859, 0.119];
        let dt = 1e-3;
        let sys = Ss::new(
            Mat::from_fn(6, 6, |i, j| a[i][j]),
            Mat::from_fn(6, 1, |i, _| b[i]),
            Mat::from_fn(1, 6, |_, j| c[j]),
            Mat::zeros(1, 1),
            TimeDomain::Discrete(dt),
        )
        .unwrap();
        let r = sys.hinf_norm().unwrap();
        assert!(rel(r.value, 1220655.5914944266) < 1e-9, "{r:?}");
        assert!(
            rel(r.peak_frequency, 0.299_999_054_024_470_3) < 1e-6,
            "{r:?}"
        );
    }

    #[test]
    fn discrete_first_order() {
        // 0.5/(z − 0.5): |G| = 0.5/|e^{jθ} − 0.5|, peak 1 at θ = 0
        let dt = 0.1;
        let s = siso(&[0.5], &[1.0, -0.5], TimeDomain::Discrete(dt));
        let r = s.hinf_norm().unwrap();
        assert!(rel(r.value, 1.0) < 1e-14, "{r:?}");
        assert_eq!(r.peak_frequency, 0.0);
        // 0.5/(z + 0.5): peak 1 at the Nyquist frequency π/T
        let s = siso(&[0.5], &[1.0, 0.5], TimeDomain::Discrete(dt));
        let r = s.hinf_norm().unwrap();
        assert!(rel(r.value, 1.0) < 1e-14, "{r:?}");
        assert!(rel(r.peak_frequency, PI / dt) < 1e-15, "{r:?}");
    }

    #[test]
    fn discrete_resonance_against_slycot() {
        // poles r e^{±0.3j}, r = 1 − 1e-3, dt = 0.01
        // python: r=1-1e-3; th=0.3; A=np.array([[2*r*np.cos(th), -r*r],[1.0,0.0]]); B=np.array([[1.0],[0.0]]); C=np.array([[0.0,1e-3]]); D=np.zeros((1,1))
        //         slycot.ab13dd('D','I','N','D',2,1,1,A,np.eye(2),B,C,D,1e-12)
        //         -> (1.6927780699471922, 0.29999838201370876)  (fpeak in rad/sample)
        let (r0, th) = (1.0 - 1e-3f64, 0.3f64);
        let dt = 0.01;
        let s = Ss::from_rows(
            &[vec![2.0 * r0 * th.cos(), -r0 * r0], vec![1.0, 0.0]],
            &[vec![1.0], vec![0.0]],
            &[vec![0.0, 1e-3]],
            &[],
            TimeDomain::Discrete(dt),
        )
        .unwrap();
        let r = s.hinf_norm().unwrap();
        assert!(rel(r.value, 1.6927780699471922) < 1e-9, "{r:?}");
        assert!(
            rel(r.peak_frequency * dt, 0.29999838201370876) < 1e-6,
            "{r:?}"
        );
        check_consistent(&s, &r);
    }

    #[test]
    fn discrete_mimo_against_slycot() {
        // python: A,B,C,D=gensys(12,2,2,12); h=0.5; I=np.eye(12); M=np.linalg.inv(I-A*h/2)
        //         Ad=(I+A*h/2)@M; Bd=M@B*np.sqrt(h); Cd=np.sqrt(h)*C@M; Dd=D+C@M@B*h/2
        //         slycot.ab13dd('D','I','N','D',12,2,2,Ad,np.eye(12),Bd,Cd,Dd,1e-12)
        //         -> (13.17854204544674, 0.23477081484951007)
        let dt = 0.05;
        let s = tustin(&gen_system(12, 2, 2, 12), 0.5, dt);
        let r = s.hinf_norm().unwrap();
        assert!(rel(r.value, 13.17854204544674) < 1e-9, "{r:?}");
        assert!(
            rel(r.peak_frequency * dt, 0.23477081484951007) < 1e-4,
            "{r:?}"
        );
        check_consistent(&s, &r);
    }

    #[test]
    fn unstable_and_boundary() {
        let s = siso(&[1.0], &[1.0, -1.0], TimeDomain::Continuous);
        assert!(matches!(
            s.hinf_norm(),
            Err(LtiError::Unstable { pole_re, .. }) if pole_re > 0.0
        ));
        // L∞ of 1/(s − 1) is 1 at ω = 0
        let r = s.linf_norm().unwrap();
        assert!(
            rel(r.value, 1.0) < 1e-14 && r.peak_frequency == 0.0,
            "{r:?}"
        );
        // integrator: infinite H∞ norm at ω = 0; L∞ is an error
        let s = siso(&[1.0], &[1.0, 0.0], TimeDomain::Continuous);
        let r = s.hinf_norm().unwrap();
        assert_eq!(r.value, f64::INFINITY);
        assert_eq!(r.peak_frequency, 0.0);
        assert!(matches!(s.linf_norm(), Err(LtiError::Infinite { .. })));
        // undamped oscillator 1/(s² + 4): infinite at ω = 2
        let s = siso(&[1.0], &[1.0, 0.0, 4.0], TimeDomain::Continuous);
        let r = s.hinf_norm().unwrap();
        assert_eq!(r.value, f64::INFINITY);
        assert!(rel(r.peak_frequency, 2.0) < 1e-12);
        // sampled: pole at z = −1 (Nyquist), pole outside the unit circle
        let s = siso(&[1.0], &[1.0, 1.0], TimeDomain::Discrete(0.5));
        let r = s.hinf_norm().unwrap();
        assert_eq!(r.value, f64::INFINITY);
        assert!(rel(r.peak_frequency, PI / 0.5) < 1e-15);
        let s = siso(&[1.0], &[1.0, -2.0], TimeDomain::Discrete(0.5));
        assert!(matches!(s.hinf_norm(), Err(LtiError::Unstable { .. })));
        // L∞ of 1/(z − 2): |e^{jθ} − 2| ≥ 1, so 1 at θ = 0
        let r = s.linf_norm().unwrap();
        assert!(
            rel(r.value, 1.0) < 1e-14 && r.peak_frequency == 0.0,
            "{r:?}"
        );
    }

    #[test]
    fn linf_of_unstable_mimo_matches_grid() {
        // a resonance mirrored into the right half plane keeps |G(jω)|
        let s = siso(&[1.0], &[1.0, -0.02, 1.0], TimeDomain::Continuous);
        let r = s.linf_norm().unwrap();
        let want = 1.0 / (2.0 * 0.01 * (1.0 - 1e-4f64).sqrt());
        assert!(rel(r.value, want) < 1e-9, "{r:?}");
        check_consistent(&s, &r);
    }

    #[test]
    fn options_are_checked() {
        let s = siso(&[1.0], &[1.0, 1.0], TimeDomain::Continuous);
        let o = HinfOptions {
            rel_tol: 0.0,
            ..HinfOptions::default()
        };
        assert!(matches!(
            s.hinf_norm_with(&o),
            Err(LtiError::InvalidArgument { .. })
        ));
        let o = HinfOptions {
            rel_tol: 1e-6,
            max_iter: 0,
        };
        assert!(s.hinf_norm_with(&o).is_err());
        let o = HinfOptions {
            rel_tol: 1e-6,
            max_iter: 5,
        };
        let r = s.hinf_norm_with(&o).unwrap();
        assert!(rel(r.value, 1.0) < 1e-12);
    }

    /// A random stable system for the property test: either the dissipative generator above or
    /// a modal form (ζ log-uniform in [1e-3, 1], ω_n log-uniform in [1e-2, 1e2]) rotated by a
    /// random orthogonal matrix; optionally sampled (Tustin image), optionally with D = 0.
    fn random_stable(seed: u64, n: usize, m: usize, p: usize, kind: u8) -> Ss {
        let mut rng = SplitMix::new(seed ^ 0xA5A5_5A5A);
        let sys = if kind & 1 == 0 {
            gen_system(n, m, p, seed)
        } else {
            let mut a = Mat::<f64>::zeros(n, n);
            let mut i = 0;
            while i < n {
                let wn = 10f64.powf(2.0 * rng.next_f());
                if i + 1 < n && rng.next_f() > -0.5 {
                    let zeta = 10f64.powf(-1.5 + 1.5 * rng.next_f());
                    let (re, im) = (-zeta * wn, wn * (1.0 - zeta * zeta).max(0.0).sqrt());
                    a[(i, i)] = re;
                    a[(i + 1, i + 1)] = re;
                    a[(i, i + 1)] = im;
                    a[(i + 1, i)] = -im;
                    i += 2;
                } else {
                    a[(i, i)] = -wn;
                    i += 1;
                }
            }
            let q = rng.mat(n, n).qr().compute_Q();
            let a = &q * &a * q.transpose();
            let b = rng.mat(n, m);
            let c = rng.mat(p, n);
            let d = if kind & 4 == 0 {
                rng.mat(p, m) * faer::Scale(0.1)
            } else {
                Mat::zeros(p, m)
            };
            Ss::new(a, b, c, d, TimeDomain::Continuous).unwrap()
        };
        if kind & 2 == 0 {
            sys
        } else {
            tustin(&sys, 0.1, 0.1)
        }
    }

    fn matches_as_sets(got: &[C64], want: &[C64], tol: f64) {
        assert_eq!(got.len(), want.len());
        let mut used = vec![false; want.len()];
        for g in got {
            let (k, dist) = want
                .iter()
                .enumerate()
                .filter(|(k, _)| !used[*k])
                .map(|(k, w)| (k, (*g - *w).norm()))
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .unwrap();
            assert!(dist <= tol, "eigenvalue {g} unmatched (closest at {dist})");
            used[k] = true;
        }
    }

    /// Orthogonal (Householder) reduction of `A` to upper Hessenberg form, `A ← Qᵀ A Q`, applied
    /// also to `B ← Qᵀ B` and `C ← C Q` so the transfer function is unchanged.
    fn hessenberg_system(a: &mut Mat<f64>, b: &mut Mat<f64>, c: &mut Mat<f64>) {
        let (n, m, p) = (a.nrows(), b.ncols(), c.nrows());
        let mut av = to_col_major(a);
        let mut bv = to_col_major(b);
        let mut cv = to_col_major(c);
        hessenberg_cm(&mut av, n, &mut bv, m, &mut cv, p);
        *a = Mat::from_fn(n, n, |i, j| av[i + j * n]);
        *b = Mat::from_fn(n, m, |i, j| bv[i + j * n]);
        *c = Mat::from_fn(p, n, |i, j| cv[i + j * p]);
    }

    #[test]
    fn hqr_matches_faer() {
        for (n, seed) in [(1usize, 1u64), (2, 2), (3, 3), (7, 4), (30, 5), (80, 6)] {
            let mut r = SplitMix::new(seed);
            let mut a = r.mat(n, n);
            let (mut b, mut c) = (Mat::zeros(n, 0), Mat::zeros(0, n));
            let want = linalg::eigenvalues(a.as_ref()).unwrap();
            hessenberg_system(&mut a, &mut b, &mut c);
            let mut h = vec![0.0; n * n];
            for j in 0..n {
                for i in 0..n {
                    h[i + j * n] = a[(i, j)];
                }
            }
            let mut h2 = h.clone();
            let got = hqr(&mut h, n).unwrap();
            matches_as_sets(&got, &want, 1e-10 * n as f64);
            // the plain build too (the machine running the tests may use the AVX2 one)
            let got = hqr_body::<false>(&mut h2, n).unwrap();
            matches_as_sets(&got, &want, 1e-10 * n as f64);
        }
        // Hessenberg matrices with zeros above the subdiagonal (a companion matrix, whose
        // superdiagonal is zero, and a bidiagonal one): the deflation tests must not split
        // them where the subdiagonal is large
        let den = [1.0, 4.0, 6.0, 4.0]; // (s + 2)(s² + 2s + 2)
        let want = [
            C64::new(-2.0, 0.0),
            C64::new(-1.0, 1.0),
            C64::new(-1.0, -1.0),
        ];
        let comp = Mat::from_fn(3, 3, |i, j| {
            if i == 0 {
                -den[j + 1]
            } else if i == j + 1 {
                1.0
            } else {
                0.0
            }
        });
        let bidiag = Mat::from_fn(6, 6, |i, j| {
            if i == j + 1 {
                1.0 + i as f64
            } else if i == j {
                -(i as f64) * 0.5
            } else if j == 5 && i == 0 {
                2.0
            } else {
                0.0
            }
        });
        for (a, want) in [
            (comp, want.to_vec()),
            (
                bidiag.clone(),
                linalg::eigenvalues(bidiag.as_ref()).unwrap(),
            ),
        ] {
            let n = a.nrows();
            let h = to_col_major(&a);
            let got = hqr(&mut h.clone(), n).unwrap();
            matches_as_sets(&got, &want, 1e-12 * n as f64);
            let got = hqr_body::<false>(&mut h.clone(), n).unwrap();
            matches_as_sets(&got, &want, 1e-12 * n as f64);
        }
    }

    #[test]
    fn square_reduced_matches_dense() {
        for (n, seed) in [(1usize, 11u64), (2, 12), (5, 13), (20, 14), (40, 15)] {
            let mut r = SplitMix::new(seed);
            let f = r.mat(n, n);
            let u = r.mat(n, 2);
            let v = r.mat(n, 3);
            let g = &u * u.transpose();
            let q = &v * v.transpose();
            let mut h = Mat::<f64>::zeros(2 * n, 2 * n);
            for j in 0..n {
                for i in 0..n {
                    h[(i, j)] = f[(i, j)];
                    h[(n + i, n + j)] = -f[(j, i)];
                    h[(i, n + j)] = 0.5 * g[(i, j)];
                    h[(n + i, j)] = -3.0 * q[(i, j)];
                }
            }
            let hf = HamiltonianFactors {
                f: f.clone(),
                z1: u.clone(),
                z2: v.clone(),
                s1: 0.5,
                s2: 3.0,
                n12: 0.5 * g.norm_l2(),
                n21: 3.0 * q.norm_l2(),
            };
            // the factored form, its dense matrix, its norm and the blocks of H² agree with H
            assert!((&hf.dense() - &h).norm_max() <= 1e-14 * h.norm_max());
            assert!(rel(hf.norm_fro(), h.norm_l2()) < 1e-14);
            let nm = &h * &h;
            let (a2, g2, q2, nnorm) = square_blocks(&hf);
            assert!(rel(nnorm, nm.norm_l2()) < 1e-13);
            for j in 0..n {
                for i in 0..n {
                    let tol = 1e-13 * nnorm;
                    assert!((a2[i + j * n] - nm[(i, j)]).abs() <= tol);
                    assert!((a2[j + i * n] - nm[(n + i, n + j)]).abs() <= tol);
                    assert!((g2[i + j * n] - nm[(i, n + j)]).abs() <= tol);
                    assert!((q2[i + j * n] - nm[(n + i, j)]).abs() <= tol);
                }
            }
            let want = linalg::eigenvalues(h.as_ref()).unwrap();
            let (mu, _) = hamiltonian_eigs_sr(&hf).unwrap();
            let got: Vec<C64> = mu.iter().flat_map(|&m| [m.sqrt(), -m.sqrt()]).collect();
            matches_as_sets(&got, &want, 1e-7 * (n as f64));
        }
    }

    /// The AVX2 + FMA kernels of the reduction against plain loops, at every length through
    /// the masked tails (0..=21: empty, tail only, one and two blocks of eight, plus tails).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn reduction_kernels_match_plain_loops() {
        if !(is_x86_feature_detected!("avx2") && is_x86_feature_detected!("fma")) {
            return;
        }
        let mut r = SplitMix::new(77);
        for len in 0..=21usize {
            let x: Vec<f64> = (0..len).map(|_| r.next_f() - 0.5).collect();
            let v: Vec<f64> = (0..len).map(|_| r.next_f() - 0.5).collect();
            let y0: Vec<f64> = (0..len + 3).map(|_| r.next_f() - 0.5).collect();
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * (1.0 + b.abs());
            // SAFETY: AVX2 and FMA were detected above.
            let got = unsafe { avx::dot(&x, &v) };
            assert!(close(got, vdot::<false>(&x, &v)), "dot, len {len}");
            let (mut ya, mut yb) = (y0.clone(), y0.clone());
            // y is longer than x: the entries past the common length must stay untouched
            unsafe { avx::axpy(&mut ya, 0.7, &x) };
            axpy::<false>(&mut yb, 0.7, &x);
            assert!(
                ya.iter().zip(&yb).all(|(a, b)| close(*a, *b)),
                "axpy, len {len}"
            );
            assert_eq!(ya[len..], y0[len..]);
            let (mut ya, mut yb) = (y0.clone(), y0.clone());
            unsafe { avx::axpy2(&mut ya, 0.7, &x, -1.3, &v) };
            axpy2::<false>(&mut yb, 0.7, &x, -1.3, &v);
            assert!(
                ya.iter().zip(&yb).all(|(a, b)| close(*a, *b)),
                "axpy2, len {len}"
            );
            assert_eq!(ya[len..], y0[len..]);
            let (mut ya, mut yb) = (y0.clone(), y0.clone());
            let da = unsafe { avx::dot_axpy(&mut ya, -0.4, &x, &v) };
            let db = dot_axpy::<false>(&mut yb, -0.4, &x, &v);
            assert!(close(da, db), "dot_axpy (dot), len {len}");
            assert!(
                ya.iter().zip(&yb).all(|(a, b)| close(*a, *b)),
                "dot_axpy, len {len}"
            );
            assert_eq!(ya[len..], y0[len..]);
        }
    }

    /// The Paige–Van Loan reduction on its own, in both builds (plain and AVX2 + FMA): `W`
    /// upper Hessenberg, the orthogonal similarity keeps `‖N‖_F² = 2‖W‖_F² + ‖R‖_F²`, and the
    /// eigenvalues of `W` are those of the dense `N = H²` (each of which is double).
    #[test]
    fn paige_van_loan_reduction_invariants() {
        for (n, seed) in [
            (1usize, 31u64),
            (2, 32),
            (3, 33),
            (9, 34),
            (17, 35),
            (40, 36),
        ] {
            let mut r = SplitMix::new(seed);
            let hf = HamiltonianFactors {
                f: r.mat(n, n),
                z1: r.mat(n, 2),
                z2: r.mat(n, 3),
                s1: 0.8,
                s2: 1.7,
                n12: 0.0,
                n21: 0.0,
            };
            let (a0, g0, q0, nnorm) = square_blocks(&hf);
            let nm = &hf.dense() * &hf.dense();
            let want = linalg::eigenvalues(nm.as_ref()).unwrap();
            let mut results = Vec::new();
            for avx in [false, true] {
                let (mut a, mut g, mut q) = (a0.clone(), g0.clone(), q0.clone());
                if avx {
                    sr_reduce(&mut a, &mut g, &mut q, n);
                } else {
                    sr_reduce_body::<false>(&mut a, &mut g, &mut q, n);
                }
                for j in 0..n {
                    for i in j + 2..n {
                        assert_eq!(a[i + j * n], 0.0, "n={n}: W not Hessenberg at ({i}, {j})");
                    }
                }
                let w2: f64 = a.iter().map(|x| x * x).sum();
                let mut r2 = 0.0;
                for j in 0..n {
                    for i in 0..j {
                        r2 += 2.0 * g[i + j * n] * g[i + j * n];
                        assert_eq!(q[i + j * n], 0.0, "n={n}: Q not annihilated at ({i}, {j})");
                    }
                }
                let kept = (2.0 * w2 + r2).sqrt();
                assert!(
                    rel(kept, nnorm) < 1e-12,
                    "n={n}, avx={avx}: ‖N‖ {kept} vs {nnorm}"
                );
                let mut w = a.clone();
                let mu = hqr(&mut w, n).unwrap();
                let doubled: Vec<C64> = mu.iter().flat_map(|&m| [m, m]).collect();
                // a double eigenvalue of the dense N is resolved only to about √ε
                matches_as_sets(&doubled, &want, 1e-6 * nnorm);
                results.push(a);
            }
            let diff = results[0]
                .iter()
                .zip(&results[1])
                .map(|(x, y)| (x - y).abs())
                .fold(0.0, f64::max);
            assert!(
                diff <= 1e-10 * nnorm,
                "n={n}: the two builds differ by {diff}"
            );
        }
    }

    /// Hard cases for the structured eigenvalues: the Hamiltonian (3) of a lightly damped
    /// resonance at levels just below and above its norm, where a pair of imaginary-axis
    /// eigenvalues `±jω` approaches coalescence (below) or has just left the axis (above).
    /// The square-reduced `μ` must match the squares of the dense eigenvalues to the error
    /// bound the iteration assumes, `err = 10³·2n·ε‖H²‖_F`.
    #[test]
    fn square_reduced_near_the_norm() {
        let (zeta, wn) = (1e-2, 3.0f64);
        let res = siso(
            &[wn * wn],
            &[1.0, 2.0 * zeta * wn, wn * wn],
            TimeDomain::Continuous,
        );
        let first = siso(&[2.0], &[1.0, 4.0], TimeDomain::Continuous);
        let s = res.append(&first).unwrap();
        let norm = s.hinf_norm().unwrap().value;
        let prep = prepare(&s).unwrap();
        let ce =
            ContinuousEquivalent::new(&prep.a, &prep.b, &prep.c, s.d(), s.domain(), &prep.poles)
                .unwrap();
        for f in [1.0 - 1e-2, 1.0 - 1e-6, 1.0 + 1e-6, 1.0 + 1e-2] {
            let hf = ce.hamiltonian(f * norm).unwrap();
            let (mu, nnorm) = hamiltonian_eigs_sr(&hf).unwrap();
            let dense = linalg::eigenvalues(hf.dense().as_ref()).unwrap();
            // each μ is the square of a ± pair of dense eigenvalues (a pair about to coalesce,
            // γ within 1e-6 of the norm, agrees to about 3e-10 here)
            let sq: Vec<C64> = dense.iter().map(|l| l * l).collect();
            let doubled: Vec<C64> = mu.iter().flat_map(|&m| [m, m]).collect();
            let err = 1e3 * (2 * hf.f.nrows()) as f64 * f64::EPSILON * nnorm;
            let big = mu.iter().map(|m| m.norm()).fold(0.0, f64::max);
            matches_as_sets(&doubled, &sq, err + 1e-9 * big);
            // below the norm there are crossings (μ on the negative axis), above none
            let crossing = mu
                .iter()
                .any(|m| near_negative_axis(*m, err) && m.norm() > 10.0 * err);
            assert_eq!(crossing, f < 1.0, "level {f}·‖G‖: μ = {mu:?}");
        }
    }

    #[test]
    fn parity_certificate_rules() {
        let err = 1e-8;
        let c = |re: f64, im: f64| C64::new(re, im);
        // one unresolved μ (either sign) and the rest clearly off the negative axis: certified
        assert!(certified_by_parity(
            &[c(3e-8, 0.0), c(4.0, 0.0), c(-1.0, 3.0)],
            err
        ));
        assert!(certified_by_parity(&[c(-5e-8, 0.0), c(-2.0, 1.0)], err));
        assert!(certified_by_parity(&[c(1.0, 0.0)], err));
        // two unresolved μ could be the two ends of a narrow interval above γ
        assert!(!certified_by_parity(
            &[c(3e-8, 0.0), c(-2e-8, 0.0), c(4.0, 0.0)],
            err
        ));
        // a resolved μ on the negative axis is a crossing candidate
        assert!(!certified_by_parity(&[c(-4.0, 0.0)], err));
        assert!(!certified_by_parity(&[c(1e-9, 0.0), c(-4.0, 1e-6)], err));
        // a coalescing pair (tiny relative imaginary part) near the negative axis
        assert!(!certified_by_parity(&[c(-4.0, 5e-5), c(-4.0, -5e-5)], err));
    }

    /// `G(s) = U diag(kᵢ/(s + aᵢ)) Vᵀ` in rotated coordinates: `σ̄(G(jω))` is
    /// `maxᵢ kᵢ/|jω + aᵢ|`, so the norm is `maxᵢ kᵢ/aᵢ`, attained at ω = 0. A peak at DC puts a
    /// pair `±δ`, `δ² ~ tol`, into `H(γ)`, which the square-reduced method cannot resolve; the
    /// bound is then certified by the parity argument (`certified_by_parity`).
    #[test]
    fn dc_peak_first_order_modes() {
        for (n, seed) in [(4usize, 1u64), (12, 2), (30, 3)] {
            let mut rng = SplitMix::new(seed);
            let a: Vec<f64> = (0..n)
                .map(|i| 10f64.powf(-1.0 + 3.0 * i as f64 / n as f64))
                .collect();
            let k: Vec<f64> = (0..n).map(|_| 1.5 + rng.next_f()).collect();
            let want = (0..n).map(|i| k[i] / a[i]).fold(0.0, f64::max);
            let t = rng.mat(n, n).qr().compute_Q();
            let u = rng.mat(n, n).qr().compute_Q();
            let v = rng.mat(n, n).qr().compute_Q();
            let da = Mat::from_fn(n, n, |i, j| if i == j { -a[i] } else { 0.0 });
            let sk = Mat::from_fn(n, n, |i, j| if i == j { k[i].sqrt() } else { 0.0 });
            let am = &t * &da * t.transpose();
            let bm = &t * &sk * v.transpose();
            let cm = &u * &sk * t.transpose();
            for dom in [TimeDomain::Continuous, TimeDomain::Discrete(0.05)] {
                let s = Ss::new(
                    am.clone(),
                    bm.clone(),
                    cm.clone(),
                    Mat::zeros(n, n),
                    TimeDomain::Continuous,
                )
                .unwrap();
                let s = if dom.is_continuous() {
                    s
                } else {
                    tustin(&s, 0.2, 0.05)
                };
                let prep = prepare(&s).unwrap();
                let (r, iters) = norm_core_counted(&s, prep, &HinfOptions::default()).unwrap();
                assert!(
                    rel(r.value, want) < 1e-12,
                    "n={n} {dom:?}: {r:?}, want {want}"
                );
                assert_eq!(r.peak_frequency, 0.0, "n={n} {dom:?}");
                assert_eq!(iters, 1, "n={n} {dom:?}");
            }
        }
    }

    /// Maximum of `σ̄` near `w0` by golden-section search on the independent dense evaluator
    /// (log-frequency bracket `w0·[1 − h, 1 + h]`).
    fn dense_peak(sys: &Ss, w0: f64, h: f64) -> f64 {
        let (mut a, mut b) = ((w0 * (1.0 - h)).ln(), (w0 * (1.0 + h)).ln());
        let g = 0.5 * (5f64.sqrt() - 1.0);
        let f = |x: f64| sigma_dense(sys, x.exp());
        let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
        let (mut fc, mut fd) = (f(c), f(d));
        for _ in 0..120 {
            if fc > fd {
                b = d;
                d = c;
                fd = fc;
                c = b - g * (b - a);
                fc = f(c);
            } else {
                a = c;
                c = d;
                fc = fd;
                d = a + g * (b - a);
                fd = f(d);
            }
        }
        fc.max(fd)
    }

    /// A resonance with ζ = 1e-4 at ω_n = 10⁻³·‖A‖-scale frequencies, beside a DC gain that it
    /// exceeds (peak at the resonance) or not (peak at DC, the resonance a close second): the
    /// result is within the tolerance of the true peak, continuous and sampled.
    /// `G = 1/(s + 1) + k·ωn²/(s² + 2ζωn s + ωn²)·(s + 50)/50` (continuous, 4 states):
    /// `G(0) = 1 + k`, a resonance at ωn of relative width ≈ ζ.
    fn dc_plus_resonance(wn: f64, zeta: f64, k: f64) -> Ss {
        let a = Mat::from_fn(4, 4, |i, j| {
            [
                [-1.0, 0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0, 0.0],
                [0.0, -wn * wn, -2.0 * zeta * wn, 0.0],
                [0.0, 0.0, 0.0, -50.0],
            ][i][j]
        });
        let b = Mat::from_fn(4, 1, |i, _| [1.0, 0.0, 1.0, 0.0][i]);
        let c = Mat::from_fn(1, 4, |_, j| [1.0, k * wn * wn, k * wn * wn / 50.0, 0.0][j]);
        Ss::new(a, b, c, Mat::zeros(1, 1), TimeDomain::Continuous).unwrap()
    }

    #[test]
    fn low_frequency_light_resonance_beside_dc_gain() {
        let (zeta, wn) = (1e-4, 2e-3);
        // G = 1/(s + 1) + k·ωn²/(s² + 2ζωn s + ωn²)·(s + 50)/50: G(0) = 1 + k, and at the
        // resonance G ≈ 1 − jk/(2ζ), |G| ≈ 1 + k²/(8ζ²); k = 1e-7 puts the peak at the resonance
        // 2.5e-8 above G(0), k = 6e-8 at DC 1.5e-8 above the resonance
        for k in [1e-3, 1e-7, 6e-8] {
            let s = dc_plus_resonance(wn, zeta, k);
            // sampled: Tustin step 20 s with T = 1 s puts the resonance at 0.04 rad/sample, where
            // the reference evaluator's e^{jωT}I − A still keeps ten digits
            for dom in [TimeDomain::Continuous, TimeDomain::Discrete(1.0)] {
                let s = if dom.is_continuous() {
                    s.clone()
                } else {
                    tustin(&s, 20.0, 1.0)
                };
                let r = s.hinf_norm().unwrap();
                check_consistent(&s, &r);
                let w_res = match dom {
                    TimeDomain::Continuous => wn,
                    TimeDomain::Discrete(dt) => 2.0 * (wn * 20.0 / 2.0).atan() / dt,
                };
                let want = dense_peak(&s, w_res, 1e-3).max(sigma_dense(&s, 0.0));
                assert!(
                    r.value <= want * (1.0 + 1e-12) && r.value >= want * (1.0 - 2e-10),
                    "k={k} {dom:?}: {r:?}, true peak {want}"
                );
            }
        }
    }

    /// Trying to break `certified_by_parity` (review question): a DC gain `1 + k` beside a
    /// resonance with ζ from 1e-3 to 1e-7 at a low frequency ωn (2e-3 and 1e-5 rad/s, far
    /// below ‖A‖ = 50), whose peak `≈ 1 + k²/(8ζ²)` exceeds the DC gain by 1e-6 or 1e-8
    /// (barely; a narrow peak of relative width ≈ ζ that no pole-based sample hits exactly)
    /// or stays below it by a factor 2 in `k/(8ζ²)` (the peak at DC, the resonance a close
    /// second). If the parity certificate ever accepted a level γ below the resonance peak
    /// because its two crossings had coalesced into the unresolved disk, the norm would be
    /// under-reported by the excess (≥ 1e-8 ≫ the tolerance 2e-10). Checked against a dense
    /// golden-section search on the dense complex solve, continuous and sampled (Tustin, as in
    /// the test above).
    #[test]
    fn parity_certificate_with_narrow_low_frequency_peaks() {
        let mut worst: f64 = 0.0;
        for wn in [2e-3, 1e-5] {
            for zeta in [1e-3, 1e-4, 1e-5, 1e-6, 1e-7] {
                // poles closer to the axis than ≈ 1e-9 (2e-11 ‖A‖) are on it to working
                // precision, and the norm is then reported infinite (by design)
                if zeta * wn < 1e-9 {
                    continue;
                }
                // k for a resonance excess E over the DC gain: k²/(8ζ²) − k = E
                let ks: Vec<f64> = [1e-6, 1e-8]
                    .iter()
                    .map(|&e: &f64| {
                        let z8 = 8.0 * zeta * zeta;
                        0.5 * (z8 + (z8 * z8 + 4.0 * z8 * e).sqrt())
                    })
                    .chain([4.0 * zeta * zeta])
                    .collect();
                for k in ks {
                    let s = dc_plus_resonance(wn, zeta, k);
                    // Tustin with step h maps ωn to 2 atan(ωn h/2)/T: h = 0.04/ωn puts the
                    // resonance at 0.04 rad/sample for T = 1 s
                    let h = 0.04 / wn;
                    for dom in [TimeDomain::Continuous, TimeDomain::Discrete(1.0)] {
                        let s = if dom.is_continuous() {
                            s.clone()
                        } else {
                            tustin(&s, h, 1.0)
                        };
                        let r = s.hinf_norm().unwrap();
                        check_consistent(&s, &r);
                        let w_res = match dom {
                            TimeDomain::Continuous => wn * (1.0 - 2.0 * zeta * zeta).sqrt(),
                            TimeDomain::Discrete(dt) => 2.0 * (wn * h / 2.0).atan() / dt,
                        };
                        let want = dense_peak(&s, w_res, 50.0 * zeta).max(sigma_dense(&s, 0.0));
                        let low = (want - r.value) / want;
                        worst = worst.max(low);
                        assert!(
                            r.value <= want * (1.0 + 1e-12) && low <= 2e-10,
                            "wn={wn} zeta={zeta} k={k} {dom:?}: {r:?}, true peak {want} (low by {low:e})"
                        );
                    }
                }
            }
        }
        eprintln!("largest under-report {worst:e}");
    }

    /// Tustin images of `ωn²/(s² + 2ζωn s + ωn²)` with ζ = 1e-4: the bilinear map keeps the
    /// L∞ norm, `1/(2ζ√(1 − ζ²))`, whatever the warping of the frequency axis.
    #[test]
    fn discrete_lightly_damped_exact() {
        for (wn, h, dt) in [(3.0, 0.1, 0.1), (0.01, 0.5, 1e-3), (30.0, 0.01, 0.01)] {
            let zeta = 1e-4;
            let s = siso(
                &[wn * wn],
                &[1.0, 2.0 * zeta * wn, wn * wn],
                TimeDomain::Continuous,
            );
            let sd = tustin(&s, h, dt);
            let r = sd.hinf_norm().unwrap();
            let want = 1.0 / (2.0 * zeta * (1.0 - zeta * zeta).sqrt());
            assert!(rel(r.value, want) < 1e-9, "wn={wn}: {r:?} want {want}");
            check_consistent(&sd, &r);
        }
    }

    #[test]
    fn few_hamiltonian_iterations() {
        // The local refinement should leave (at most) one or two eigenvalue computations.
        for (n, seed) in [(10usize, 10u64), (50, 50), (60, 60), (100, 100)] {
            let s = gen_system(n, 2, 2, seed);
            let prep = prepare(&s).unwrap();
            let (r, iters) = norm_core_counted(&s, prep, &HinfOptions::default()).unwrap();
            assert!(iters <= 2, "n={n}: {iters} iterations, {r:?}");
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]
        #[test]
        fn norm_bounds_grid_and_is_attained(
            seed in any::<u64>(),
            n in 1usize..10,
            m in 1usize..4,
            p in 1usize..4,
            kind in 0u8..8,
        ) {
            let sys = random_stable(seed, n, m, p, kind);
            let r = sys.hinf_norm().unwrap();
            prop_assert!(r.value.is_finite() && r.value > 0.0);
            let at_peak = sigma_dense(&sys, r.peak_frequency);
            prop_assert!(rel(at_peak, r.value) < 1e-9, "peak {} value {} dense {}", r.peak_frequency, r.value, at_peak);
            let top = match sys.domain() {
                TimeDomain::Continuous => 1e4,
                TimeDomain::Discrete(dt) => PI / dt,
            };
            let mut grid_max = 0.0f64;
            for k in 0..=600 {
                let w = 1e-4 * (top / 1e-4f64).powf(k as f64 / 600.0);
                grid_max = grid_max.max(sigma_dense(&sys, w));
            }
            grid_max = grid_max.max(sigma_dense(&sys, 0.0));
            prop_assert!(
                r.value * (1.0 + 1e-9) >= grid_max,
                "norm {} < grid max {}", r.value, grid_max
            );
        }
    }
}
