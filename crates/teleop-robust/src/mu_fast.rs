//! The fast complex μ upper bound: quasi-Newton minimisation of σ̄(T_z M T_w⁻¹) over the
//! block-diagonal scalings.
//!
//! For a structure without G scalings the D-scaling bound is
//! `inf_D σ̄(D_z^{1/2} M D_w^{-1/2})` (Packard & Doyle 1993, Automatica 29(1), the D-scaling
//! upper bound), and `ln σ̄(e^X M e^{−X})` is convex in the logarithms X of diagonal scalings
//! (Sezginer & Overton 1990, "The largest singular value of e^X A e^{−X} is convex on convex
//! sets of commuting matrices", IEEE TAC 35(2)). Any factor T with D = TᴴT gives the same
//! value, so the unknowns are, per block,
//!
//! * a full block: `T_i = e^{x_i}` (x_i real; e^{x_i} I_q on the z-side, e^{x_i} I_p on the
//!   w-side),
//! * a repeated scalar block of size r: an upper-triangular `T_i` with diagonal `e^{y_p}` and
//!   complex entries above it (r² real unknowns), the same on both sides,
//!
//! and `f = ln σ̄(A)`, `A = T_z M T_w⁻¹`. With the top singular triplet (σ, u, v) of A,
//! `dA = dT_z T_z⁻¹ A − A dT_w T_w⁻¹` gives `dσ = σ Re(uᴴ dT_z a − vᴴ dT_w b)` with
//! `a = T_z⁻¹ u`, `b = T_w⁻¹ v`: for a full block `∂f/∂x_i = ‖u_i‖² − ‖v_i‖²` (the
//! Osborne-type balance condition), for an entry t_pq of a scalar block
//! `∂f/∂t_pq = ū_p a_q − v̄_p b_q` (real and imaginary parts). f is not differentiable where
//! σ̄ is multiple, which is typical at the optimum; BFGS with a weak Wolfe line search still
//! converges there in practice (Lewis & Overton 2013, "Nonsmooth optimization via quasi-Newton
//! methods", Math. Program. 141), and the value returned is σ̄ at the final scalings, which is
//! an upper bound on μ whatever the accuracy of the minimisation: the caller re-verifies it
//! ([`crate::mu::verify_scalings`]).

use crate::blocks::BlockStructure;
use crate::herm::HermEig;
use faer::{Mat, MatRef};
use num_complex::Complex64 as C64;
use std::cell::RefCell;

/// The unknowns' layout: per block its first index and whether it is a full block.
struct Layout {
    start: Vec<usize>,
    size: Vec<usize>,
    full: Vec<bool>,
    len: usize,
}

impl Layout {
    fn new(s: &BlockStructure) -> Layout {
        let (mut start, mut size, mut full) = (Vec::new(), Vec::new(), Vec::new());
        let mut len = 0;
        for b in s.blocks() {
            start.push(len);
            if b.is_scalar() {
                size.push(b.rows);
                full.push(false);
                len += b.rows * b.rows;
            } else {
                size.push(1);
                full.push(true);
                len += 1;
            }
        }
        Layout {
            start,
            size,
            full,
            len,
        }
    }

    /// T_i of block i from θ (upper triangular r × r, or 1 × 1 for a full block).
    fn t_block(&self, i: usize, th: &[f64]) -> Mat<C64> {
        let r = self.size[i];
        let mut t = Mat::<C64>::zeros(r, r);
        self.t_block_into(i, th, &mut t);
        t
    }

    /// T_i of block i from θ into `t` (r × r, its strict lower triangle left untouched).
    fn t_block_into(&self, i: usize, th: &[f64], t: &mut Mat<C64>) {
        let r = self.size[i];
        let o = self.start[i];
        let mut k = o + r;
        for p in 0..r {
            t[(p, p)] = C64::new(th[o + p].exp(), 0.0);
            for q in p + 1..r {
                t[(p, q)] = C64::new(th[k], th[k + 1]);
                k += 2;
            }
        }
    }
}

/// X = T⁻¹ for an upper-triangular T, into `x` (r × r, zero below the diagonal).
fn inv_upper_into(t: &Mat<C64>, x: &mut Mat<C64>) {
    let r = t.nrows();
    for c in 0..r {
        for p in (0..=c).rev() {
            let mut s = if p == c {
                C64::new(1.0, 0.0)
            } else {
                C64::new(0.0, 0.0)
            };
            for q in p + 1..=c {
                s -= t[(p, q)] * x[(q, c)];
            }
            x[(p, c)] = s / t[(p, p)];
        }
    }
}

struct Eval {
    f: f64,
    g: Vec<f64>,
    /// σ̄ at the point (an upper bound on μ whatever f is).
    sigma: f64,
}

struct Problem<'a> {
    m: MatRef<'a, C64>,
    s: &'a BlockStructure,
    lay: Layout,
    work: RefCell<Work>,
}

/// Preallocated workspace of one evaluation: A = T_z M T_w⁻¹, T_z M, AᴴA, its eigenvectors and
/// eigenvalues, and the eigensolver's scratch memory (so that an evaluation does not allocate
/// for the eigenproblem, and runs it sequentially: at these sizes threads only cost).
struct Work {
    t: Vec<Mat<C64>>,
    ti: Vec<Mat<C64>>,
    a: Mat<C64>,
    tm: Mat<C64>,
    x: Mat<C64>,
    eig: HermEig,
    /// Eigenvectors of AᴴA for the largest eigenvalues (as many as carry weight).
    vecs: Vec<Vec<C64>>,
    /// The singular values, the smoothing weights, a left singular vector, and T_i⁻¹u_i,
    /// T_i⁻¹v_i of a scalar block.
    sv: Vec<f64>,
    wts: Vec<(usize, f64)>,
    u: Vec<C64>,
    av: Vec<C64>,
    bv: Vec<C64>,
}

impl Work {
    fn new(lay: &Layout, nz: usize, nw: usize) -> Work {
        let sq = |&r: &usize| Mat::<C64>::zeros(r, r);
        Work {
            t: lay.size.iter().map(sq).collect(),
            ti: lay.size.iter().map(sq).collect(),
            a: Mat::zeros(nz, nw),
            tm: Mat::zeros(nz, nw),
            x: Mat::zeros(nw, nw),
            eig: HermEig::new(nw),
            vecs: vec![Vec::with_capacity(nw); nw],
            sv: Vec::with_capacity(nw),
            wts: Vec::with_capacity(nw),
            u: vec![C64::new(0.0, 0.0); nz],
            av: Vec::with_capacity(nw),
            bv: Vec::with_capacity(nw),
        }
    }
}

impl Problem<'_> {
    fn eval(&self, th: &[f64], tau: f64) -> Option<Eval> {
        let s = self.s;
        let (nz, nw) = (s.delta_cols(), s.delta_rows());
        let mut work = self.work.borrow_mut();
        let Work {
            t,
            ti,
            a,
            tm,
            x,
            eig,
            vecs,
            sv,
            wts,
            u,
            av,
            bv,
        } = &mut *work;
        // the block factors T_i and their inverses
        for i in 0..s.len() {
            self.lay.t_block_into(i, th, &mut t[i]);
            inv_upper_into(&t[i], &mut ti[i]);
        }
        // A = T_z M T_w⁻¹, applied block by block (every entry of tm and a is written)
        // rows: T_z M
        for (i, b) in s.blocks().iter().enumerate() {
            let zo = s.z_offset(i);
            if self.lay.full[i] {
                let c = t[i][(0, 0)].re;
                for r in 0..b.cols {
                    for j in 0..nw {
                        tm[(zo + r, j)] = self.m[(zo + r, j)] * c;
                    }
                }
            } else {
                let r = b.rows;
                for p in 0..r {
                    for j in 0..nw {
                        let mut v = C64::new(0.0, 0.0);
                        for q in p..r {
                            v += t[i][(p, q)] * self.m[(zo + q, j)];
                        }
                        tm[(zo + p, j)] = v;
                    }
                }
            }
        }
        for (i, b) in s.blocks().iter().enumerate() {
            let wo = s.w_offset(i);
            if self.lay.full[i] {
                let c = ti[i][(0, 0)].re;
                for r in 0..b.rows {
                    for row in 0..nz {
                        a[(row, wo + r)] = tm[(row, wo + r)] * c;
                    }
                }
            } else {
                let r = b.rows;
                for q in 0..r {
                    for row in 0..nz {
                        let mut v = C64::new(0.0, 0.0);
                        for p in 0..=q {
                            v += tm[(row, wo + p)] * ti[i][(p, q)];
                        }
                        a[(row, wo + q)] = v;
                    }
                }
            }
        }
        // the singular triplets from the Hermitian eigenproblem of AᴴA (cheaper than an SVD;
        // only the leading triplets, computed accurately this way, carry weight below)
        // (its lower triangle only: all that the eigensolver reads)
        for j in 0..nw {
            let aj = a.col(j);
            for i in j..nw {
                let ai = a.col(i);
                let mut acc = C64::new(0.0, 0.0);
                for r in 0..nz {
                    acc += ai[r].conj() * aj[r];
                }
                x[(i, j)] = acc;
            }
        }
        if !eig.eigenvalues(x.as_ref()) {
            return None;
        }
        sv.clear();
        sv.extend(eig.values.iter().map(|l| l.max(0.0).sqrt()));
        let sig = sv[0];
        if !(sig.is_finite() && sig > 0.0) {
            return None;
        }
        // f = τ ln Σ σ_k^{1/τ} (τ > 0, a log-sum-exp smoothing of ln σ̄ with
        // ln σ̄ ≤ f ≤ ln σ̄ + τ ln n) or ln σ̄ (τ = 0); its gradient is the weighted mean of the
        // gradients of ln σ_k with weights σ_k^{1/τ}/Σ
        let lmax = sig.ln();
        wts.clear();
        wts.push((0, 1.0));
        let mut f = lmax;
        if tau > 0.0 {
            wts.clear();
            let mut tot = 0.0;
            for (k, &sk) in sv.iter().enumerate() {
                if sk > 0.0 {
                    let e = ((sk.ln() - lmax) / tau).exp();
                    if e > 1e-16 {
                        wts.push((k, e));
                        tot += e;
                    }
                }
            }
            wts.iter_mut().for_each(|w| w.1 /= tot);
            f = lmax + tau * tot.ln();
        }
        // the weights are on a prefix of the decreasing σ_k: eigenvectors for those only
        eig.top_vectors(wts.len(), vecs);
        let mut g = vec![0.0; self.lay.len];
        for &(kk, wk) in wts.iter() {
            let v = &vecs[kk];
            for (i, ui) in u.iter_mut().enumerate() {
                *ui = (0..nw).map(|j| a[(i, j)] * v[j]).sum::<C64>() / sv[kk];
            }
            for (i, b) in s.blocks().iter().enumerate() {
                let (zo, wo) = (s.z_offset(i), s.w_offset(i));
                let o = self.lay.start[i];
                if self.lay.full[i] {
                    let nu: f64 = (0..b.cols).map(|k| u[zo + k].norm_sqr()).sum();
                    let nv: f64 = (0..b.rows).map(|k| v[wo + k].norm_sqr()).sum();
                    g[o] += wk * (nu - nv);
                } else {
                    let r = b.rows;
                    // a = T⁻¹ u_i, b = T⁻¹ v_i
                    av.clear();
                    av.extend(
                        (0..r).map(|p| (p..r).map(|q| ti[i][(p, q)] * u[zo + q]).sum::<C64>()),
                    );
                    bv.clear();
                    bv.extend(
                        (0..r).map(|p| (p..r).map(|q| ti[i][(p, q)] * v[wo + q]).sum::<C64>()),
                    );
                    let c =
                        |p: usize, q: usize| u[zo + p].conj() * av[q] - v[wo + p].conj() * bv[q];
                    let mut k = o + r;
                    for p in 0..r {
                        g[o + p] += wk * (c(p, p) * t[i][(p, p)]).re;
                        for q in p + 1..r {
                            let cv = c(p, q);
                            g[k] += wk * cv.re;
                            g[k + 1] -= wk * cv.im;
                            k += 2;
                        }
                    }
                }
            }
        }
        Some(Eval { f, g, sigma: sig })
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// θ of the LMI scalings D_i (Hermitian positive definite; T_i = chol(D_i)ᴴ).
fn theta_of(lay: &Layout, d: &[Mat<C64>]) -> Option<Vec<f64>> {
    let mut th = vec![0.0; lay.len];
    for (i, di) in d.iter().enumerate() {
        let o = lay.start[i];
        let r = lay.size[i];
        if lay.full[i] {
            let v = di[(0, 0)].re;
            if !(v.is_finite() && v > 0.0) {
                return None;
            }
            th[o] = 0.5 * v.ln();
        } else {
            let l = crate::herm::chol(di.as_ref())?;
            // T = Lᴴ: T_pq = conj(L_qp)
            let mut k = o + r;
            for p in 0..r {
                th[o + p] = l[(p, p)].re.ln();
                for q in p + 1..r {
                    let z = l[(q, p)].conj();
                    th[k] = z.re;
                    th[k + 1] = z.im;
                    k += 2;
                }
            }
        }
    }
    Some(th)
}

/// The LMI scalings D_i = T_iᴴ T_i of θ.
fn scalings_of(lay: &Layout, th: &[f64], n: usize) -> Vec<Mat<C64>> {
    (0..n)
        .map(|i| {
            let t = lay.t_block(i, th);
            if lay.full[i] {
                let v = t[(0, 0)].re;
                Mat::from_fn(1, 1, |_, _| C64::new(v * v, 0.0))
            } else {
                let r = t.nrows();
                Mat::from_fn(r, r, |a, b| {
                    (0..r).map(|k| t[(k, a)].conj() * t[(k, b)]).sum::<C64>()
                })
            }
        })
        .collect()
}

/// The result of [`fast_complex_upper`].
pub(crate) struct FastUpper {
    /// The LMI scalings D_i = T_iᴴT_i of the best point by σ̄.
    pub d: Vec<Mat<C64>>,
    /// σ̄ at the start `d0` (the caller's value when given, else evaluated).
    pub sigma0: f64,
    /// Whether the result differs from `d0` (a better warm start or a BFGS step).
    pub improved: bool,
}

/// Minimise σ̄(T_z M T_w⁻¹) from the scalings `d0` (or a warm start, when better) by BFGS on
/// the smoothed objective with τ = 3e-3 then 1e-4 (continuation: each stage starts from the
/// last; τ = 1e-4 costs at most τ ln n ≈ 2e-4 relative in the bound), then on ln σ̄ itself;
/// from a warm start (a neighbouring frequency's optimum, already close) only the τ = 1e-4
/// stage runs, ending at a gain of 1e-6 over three iterations: on the 1000-frequency benchmark
/// sweep the nonsmooth τ = 0 stage cost a third of the σ̄ evaluations and its removal moves the
/// sum of the upper bounds by 4e-6 relative (the peak went down by 1e-7 relative: the smoothed
/// minimiser is as good a point). Whatever the stage, the σ̄ reported is evaluated exactly.
/// Returns the scalings of the best point by σ̄, σ̄ at `d0` and whether the best point differs
/// from `d0` (not yet verified).
/// `stop_at`: stop as soon as σ̄ ≤ stop_at (e.g. the lower bound: nothing to gain).
/// `sigma0`: σ̄ at `d0` (or an upper bound on it, such as the caller's verified value), so that
/// it is not evaluated again; `None`: evaluated here. `None` if the start is not positive
/// definite or σ̄ cannot be evaluated there.
pub(crate) fn fast_complex_upper(
    m: MatRef<'_, C64>,
    s: &BlockStructure,
    d0: &[Mat<C64>],
    warm: Option<&[Mat<C64>]>,
    max_iter: usize,
    stop_at: f64,
    sigma0: Option<f64>,
) -> Option<FastUpper> {
    let lay = Layout::new(s);
    let mut th = theta_of(&lay, d0)?;
    let work = RefCell::new(Work::new(&lay, s.delta_cols(), s.delta_rows()));
    let pb = Problem { m, s, lay, work };
    let sigma0 = match sigma0 {
        Some(v) => v,
        None => pb.eval(&th, 0.0)?.sigma,
    };
    let mut best_sigma = sigma0;
    // the warm start (e.g. a neighbouring frequency's scalings) when it is better
    let mut warmed = false;
    if let Some(tw) = warm.and_then(|w| theta_of(&pb.lay, w)) {
        if let Some(ew) = pb.eval(&tw, 0.0) {
            if ew.sigma < best_sigma {
                th = tw;
                best_sigma = ew.sigma;
                warmed = true;
            }
        }
    }
    let mut best_th = th.clone();
    // the inverse Hessian estimate, carried from stage to stage (empty: start from I)
    let mut hess: Vec<f64> = Vec::new();
    // (τ, relative gain over three iterations below which the stage ends, first step length)
    let st = |tau, gain, step| Stage { tau, gain, step };
    let cold = [
        st(3e-3, 1e-5, 0.5),
        st(1e-4, 1e-7, 0.05),
        st(0.0, 1e-7, 0.01),
    ];
    let hot = [st(1e-4, 1e-6, 0.02)];
    for stage in if warmed { &hot[..] } else { &cold[..] } {
        if best_sigma <= stop_at {
            break;
        }
        let (t, sig) = bfgs(&pb, th, stage, max_iter, stop_at, &mut hess)?;
        th = t;
        if sig < best_sigma {
            best_sigma = sig;
            best_th = th.clone();
        }
    }
    let d = scalings_of(&pb.lay, &best_th, s.len());
    Some(FastUpper {
        d,
        sigma0,
        improved: best_sigma < sigma0,
    })
}

/// One stage of the continuation: the smoothing τ, the relative gain over three iterations
/// below which it ends, and the length (in log scale) of its first step.
struct Stage {
    tau: f64,
    gain: f64,
    step: f64,
}

/// BFGS with a weak Wolfe line search (Lewis & Overton 2013, Sec. 4) on the objective of
/// smoothing τ (0: none), from the inverse Hessian estimate `h` (n² entries, or empty for the
/// identity; updated in place); returns the last point and σ̄ there.
fn bfgs(
    pb: &Problem<'_>,
    mut th: Vec<f64>,
    stage: &Stage,
    max_iter: usize,
    stop_at: f64,
    h: &mut Vec<f64>,
) -> Option<(Vec<f64>, f64)> {
    let Stage { tau, gain, step } = *stage;
    let n = th.len();
    let mut cur = pb.eval(&th, tau)?;
    let mut first = h.len() != n * n;
    if first {
        h.clear();
        h.resize(n * n, 0.0);
        for i in 0..n {
            h[i * n + i] = 1.0;
        }
    }
    let mut stalls = 0;
    let mut hist: Vec<f64> = Vec::with_capacity(max_iter);
    for _ in 0..max_iter {
        let gn = dot(&cur.g, &cur.g).sqrt();
        if gn < 1e-10 || cur.sigma <= stop_at {
            break;
        }
        let mut dir: Vec<f64> = (0..n)
            .map(|i| -(0..n).map(|j| h[i * n + j] * cur.g[j]).sum::<f64>())
            .collect();
        let mut slope = dot(&dir, &cur.g);
        if slope >= 0.0 {
            // not a descent direction: restart from the gradient
            for i in 0..n {
                for j in 0..n {
                    h[i * n + j] = if i == j { 1.0 } else { 0.0 };
                }
            }
            dir = cur.g.iter().map(|x| -x).collect();
            slope = -gn * gn;
            first = true;
        }
        if first {
            // a first step of the given length in log scale
            let sc = step / dot(&dir, &dir).sqrt().max(1e-300);
            dir.iter_mut().for_each(|x| *x *= sc);
            slope *= sc;
        }
        let (c1, c2) = (1e-4, 0.9);
        let (mut lo, mut hi) = (0.0f64, f64::INFINITY);
        let mut t = 1.0;
        let mut found: Option<(Vec<f64>, Eval)> = None;
        let mut wolfe = false;
        for _ in 0..24 {
            let trial: Vec<f64> = th.iter().zip(&dir).map(|(x, d)| x + t * d).collect();
            match pb.eval(&trial, tau) {
                Some(e) if e.f <= cur.f + c1 * t * slope => {
                    let curv = dot(&e.g, &dir) >= c2 * slope;
                    if curv || found.as_ref().is_none_or(|f| e.f < f.1.f) {
                        found = Some((trial, e));
                    }
                    if curv {
                        wolfe = true;
                        break;
                    }
                    lo = t;
                }
                _ => hi = t,
            }
            t = if hi.is_finite() {
                0.5 * (lo + hi)
            } else {
                2.0 * lo.max(0.5)
            };
            if hi.is_finite() && hi - lo < 1e-12 {
                break;
            }
        }
        let Some((thn, en)) = found else { break };
        let sv: Vec<f64> = thn.iter().zip(&th).map(|(a, b)| a - b).collect();
        let yv: Vec<f64> = en.g.iter().zip(&cur.g).map(|(a, b)| a - b).collect();
        let sy = dot(&sv, &yv);
        let df = cur.f - en.f;
        th = thn;
        cur = en;
        if wolfe && sy > 1e-16 * dot(&sv, &sv).sqrt() * dot(&yv, &yv).sqrt() {
            if first {
                // scale the initial inverse Hessian (Nocedal & Wright 2006, eq. 6.20)
                let sc = sy / dot(&yv, &yv);
                h.iter_mut().for_each(|x| *x *= sc);
                first = false;
            }
            // H ← (I − ρ s yᵀ) H (I − ρ y sᵀ) + ρ s sᵀ
            let rho = 1.0 / sy;
            let hy: Vec<f64> = (0..n)
                .map(|i| (0..n).map(|j| h[i * n + j] * yv[j]).sum())
                .collect();
            let yhy = dot(&yv, &hy);
            for i in 0..n {
                for j in 0..n {
                    h[i * n + j] += -rho * (sv[i] * hy[j] + hy[i] * sv[j])
                        + (rho * rho * yhy + rho) * sv[i] * sv[j];
                }
            }
        }
        // f is a logarithm, so differences are relative decreases: stop after two tiny steps
        // in a row, or when three iterations gained less than `gain`
        if df < 1e-12 {
            stalls += 1;
            if stalls >= 2 {
                break;
            }
        } else {
            stalls = 0;
        }
        hist.push(cur.f);
        if hist.len() > 3 && hist[hist.len() - 4] - cur.f < gain {
            break;
        }
    }
    Some((th, cur.sigma))
}
