//! Systems with internal delays: a delay-free partitioned system closed through a diagonal
//! block of pure delays.
//!
//! A [`DelaySs`] is a delay-free state space `P` (the *inner* system) with inputs `[u; w]` and
//! outputs `[y; z]`, where the last `k` inputs `w` and outputs `z` are delay channels closed by
//!
//! ```text
//! w_i(t) = z_i(t − τ_i),   i = 1 … k,
//! ```
//!
//! i.e. the lower linear fractional transformation `F_l(P, Δ)` with `Δ(s) = diag(e^{−sτ_i})`:
//!
//! ```text
//! H(s) = P₁₁(s) + P₁₂(s) Δ(s) (I − P₂₂(s) Δ(s))⁻¹ P₂₁(s).
//! ```
//!
//! This is the representation of MATLAB's internal-delay `ss` models (P. Gahinet and
//! L. F. Shampine, *Software for modeling and analysis of linear systems with delays*, Proc.
//! ACC 2004, eq. (2)) and of Julia ControlSystems' `DelayLtiSystem`. It is closed under
//! series, parallel and feedback interconnection (the inner systems are combined and the delay
//! channels stacked), which is why a delayed feedback loop is represented exactly, while a
//! transfer function with a delay is not.
//!
//! For sampled inner systems the delays must be integer multiples `τ_i = n_i T` of the period and
//! `e^{−sτ_i}` becomes `z^{−n_i}`, which a shift register realises exactly
//! ([`DelaySs::to_ss_exact`]). For continuous systems [`DelaySs::pade`] replaces each delay by
//! its Padé approximant ([`crate::pade::pade_ss`]).
//!
//! The inner system keeps signal names: external inputs/outputs are the first `m`/`p` names of
//! the inner system; delay channels get generated names (`"delay_w0"`, `"delay_z0"`, … made
//! unique). A named interconnection of delay systems is an interconnection of inner systems in
//! which the delay channels are extra external signals: see
//! [`DelayInterconnect`](crate::delay_connect::DelayInterconnect) and [`DelaySs::connect`].
//!
//! The exact response is computed by [`DelayFreqResp`] (the inner system reduced to Hessenberg
//! form once, [`crate::freq::FreqResp`], then a `k × k` solve per point); [`DelaySs::eval`]
//! and [`DelaySs::freqresp`] are its allocating shorthands.

use crate::connect::close_static;
use crate::domain::TimeDomain;
use crate::error::{LtiError, Result};
use crate::freq::FreqResp;
use crate::interconnect::append_all;
use crate::pade::{check_delay, pade_ss};
use crate::ss::Ss;
use faer::Mat;
use num_complex::Complex64 as C64;

/// A system with internal delays, `F_l(P, diag(e^{−sτ_i}))` (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct DelaySs {
    inner: Ss,
    delays: Vec<f64>,
}

/// Add `scale · I_k` into `mat` at `(r0, c0)`.
fn place(mat: &mut Mat<f64>, r0: usize, c0: usize, k: usize, scale: f64) {
    for i in 0..k {
        mat[(r0 + i, c0 + i)] += scale;
    }
}

/// `count` names `prefix0, prefix1, …`, each made unique against `taken` by appending `_`.
pub(crate) fn fresh_names(prefix: &str, count: usize, taken: &[String]) -> Vec<String> {
    let mut out: Vec<String> = Vec::with_capacity(count);
    for i in 0..count {
        let mut name = format!("{prefix}{i}");
        while taken.contains(&name) || out.contains(&name) {
            name.push('_');
        }
        out.push(name);
    }
    out
}

/// How the appended system `diag(P₁, P₂)` is wired in [`DelaySs::combine`].
#[derive(Clone, Copy)]
enum Op {
    Series,
    Parallel,
    Feedback(f64),
}

impl DelaySs {
    /// A delay system from its inner delay-free system and the delays `τ_i ≥ 0` (s) of its last
    /// `k = delays.len()` input/output channels: `w_i(t) = z_i(t − τ_i)`.
    ///
    /// Errors: [`LtiError::InvalidDelay`] for a negative or non-finite delay;
    /// [`LtiError::Dimension`] when `k` exceeds the number of inputs or outputs; for a sampled
    /// inner system, [`LtiError::InvalidArgument`] when a delay is not an integer multiple of the
    /// period (within `10⁻⁹` relative).
    pub fn new(inner: Ss, delays: Vec<f64>) -> Result<Self> {
        let k = delays.len();
        for (what, have) in [
            ("inputs of the inner system", inner.ninputs()),
            ("outputs of the inner system", inner.noutputs()),
        ] {
            if k > have {
                return Err(LtiError::Dimension {
                    what: format!("number of delays (at most the number of {what})"),
                    expected: have,
                    got: k,
                });
            }
        }
        for &t in &delays {
            check_delay(t)?;
        }
        if let TimeDomain::Discrete(dt) = inner.domain() {
            for &t in &delays {
                samples_of(t, dt)?;
            }
        }
        Ok(DelaySs { inner, delays })
    }

    /// A delay-free system viewed as a delay system with no delay channels.
    pub fn from_ss(sys: Ss) -> Self {
        DelaySs {
            inner: sys,
            delays: vec![],
        }
    }

    /// `sys` with the same delay `tau` (s) on every input: `y(t) = G u(t − τ)`.
    pub fn with_input_delay(sys: Ss, tau: f64) -> Result<Self> {
        let taus = vec![tau; sys.ninputs()];
        Self::with_input_delays(sys, &taus)
    }

    /// `sys` with delay `taus[j]` (s) on input `j` (`taus.len()` = number of inputs):
    /// `H(s) = G(s) diag(e^{−sτ_j})`, the series connection of [`Self::pure_delay`] and `sys`.
    /// Names are those of `sys`.
    pub fn with_input_delays(sys: Ss, taus: &[f64]) -> Result<Self> {
        if taus.len() != sys.ninputs() {
            return Err(LtiError::Dimension {
                what: "number of input delays (must equal the number of inputs)".into(),
                expected: sys.ninputs(),
                got: taus.len(),
            });
        }
        let (ins, outs) = (sys.input_names().to_vec(), sys.output_names().to_vec());
        let domain = sys.domain();
        Self::pure_delay(taus, domain)?
            .series(&DelaySs::from_ss(sys))?
            .renamed(&ins, &outs)
    }

    /// `sys` with the same delay `tau` (s) on every output: `y(t) = (G u)(t − τ)`.
    pub fn with_output_delay(sys: Ss, tau: f64) -> Result<Self> {
        let taus = vec![tau; sys.noutputs()];
        Self::with_output_delays(sys, &taus)
    }

    /// `sys` with delay `taus[i]` (s) on output `i`: `H(s) = diag(e^{−sτ_i}) G(s)`, the series
    /// connection of `sys` and [`Self::pure_delay`]. Names are those of `sys`.
    pub fn with_output_delays(sys: Ss, taus: &[f64]) -> Result<Self> {
        if taus.len() != sys.noutputs() {
            return Err(LtiError::Dimension {
                what: "number of output delays (must equal the number of outputs)".into(),
                expected: sys.noutputs(),
                got: taus.len(),
            });
        }
        let (ins, outs) = (sys.input_names().to_vec(), sys.output_names().to_vec());
        let domain = sys.domain();
        DelaySs::from_ss(sys)
            .series(&Self::pure_delay(taus, domain)?)?
            .renamed(&ins, &outs)
    }

    /// The pure delay `y_i(t) = u_i(t − τ_i)`, `H(s) = diag(e^{−sτ_i})`: no states, inner
    /// feedthrough `[[0, I], [I, 0]]` from `[u; w]` to `[y; z]` (`y = w`, `z = u`).
    pub fn pure_delay(taus: &[f64], domain: TimeDomain) -> Result<Self> {
        let k = taus.len();
        let mut d = Mat::zeros(2 * k, 2 * k);
        place(&mut d, 0, k, k, 1.0);
        place(&mut d, k, 0, k, 1.0);
        let inner = Ss::gain(d, domain)?;
        let ins = fresh_names("u", k, &[]);
        let outs = fresh_names("y", k, &[]);
        DelaySs::new(name_inner(inner, &ins, &outs, &[])?, taus.to_vec())
    }

    /// The inner delay-free system `P` (inputs `[u; w]`, outputs `[y; z]`).
    pub fn inner(&self) -> &Ss {
        &self.inner
    }

    /// The delays `τ_i` (s) of the delay channels, in channel order.
    pub fn delays(&self) -> &[f64] {
        &self.delays
    }

    /// Decompose into the inner system and the delays.
    pub fn into_parts(self) -> (Ss, Vec<f64>) {
        (self.inner, self.delays)
    }

    /// Number of delay channels `k`.
    pub fn ndelays(&self) -> usize {
        self.delays.len()
    }

    /// Number of external inputs `m` (inner inputs minus delay channels).
    pub fn ninputs(&self) -> usize {
        self.inner.ninputs() - self.ndelays()
    }

    /// Number of external outputs `p`.
    pub fn noutputs(&self) -> usize {
        self.inner.noutputs() - self.ndelays()
    }

    /// Number of states of the delay-free part.
    pub fn nstates(&self) -> usize {
        self.inner.nstates()
    }

    /// Time domain.
    pub fn domain(&self) -> TimeDomain {
        self.inner.domain()
    }

    /// Names of the external inputs.
    pub fn input_names(&self) -> &[String] {
        &self.inner.input_names()[..self.ninputs()]
    }

    /// Names of the external outputs.
    pub fn output_names(&self) -> &[String] {
        &self.inner.output_names()[..self.noutputs()]
    }

    /// Names of the delay-channel inputs `w` of the inner system.
    pub fn delay_input_names(&self) -> &[String] {
        &self.inner.input_names()[self.ninputs()..]
    }

    /// Names of the delay-channel outputs `z` of the inner system.
    pub fn delay_output_names(&self) -> &[String] {
        &self.inner.output_names()[self.noutputs()..]
    }

    /// Index of the external input called `name` ([`LtiError::UnknownSignal`] for a delay
    /// channel or an unknown name).
    pub fn input_index(&self, name: &str) -> Result<usize> {
        external(self.inner.input_index(name), self.input_names(), name)
    }

    /// Index of the external output called `name`.
    pub fn output_index(&self, name: &str) -> Result<usize> {
        external(self.inner.output_index(name), self.output_names(), name)
    }

    /// Rename the external inputs (delay channels keep their names, regenerated if they clash).
    pub fn with_input_names<S: AsRef<str>>(self, names: &[S]) -> Result<Self> {
        let outs: Vec<String> = self.output_names().to_vec();
        let names: Vec<String> = names.iter().map(|s| s.as_ref().to_string()).collect();
        self.renamed(&names, &outs)
    }

    /// Rename the external outputs.
    pub fn with_output_names<S: AsRef<str>>(self, names: &[S]) -> Result<Self> {
        let ins: Vec<String> = self.input_names().to_vec();
        let names: Vec<String> = names.iter().map(|s| s.as_ref().to_string()).collect();
        self.renamed(&ins, &names)
    }

    fn renamed(self, ins: &[String], outs: &[String]) -> Result<Self> {
        let (m, p) = (self.ninputs(), self.noutputs());
        for (what, want, got) in [
            ("external inputs", m, ins.len()),
            ("external outputs", p, outs.len()),
        ] {
            if want != got {
                return Err(LtiError::Dimension {
                    what: format!("number of names for {what}"),
                    expected: want,
                    got,
                });
            }
        }
        let states = self.inner.state_names().to_vec();
        let inner = name_inner(self.inner, ins, outs, &states)?;
        Ok(DelaySs {
            inner,
            delays: self.delays,
        })
    }

    /// For a sampled system, the delays in samples `n_i = τ_i / T`; `None` when continuous.
    pub fn delay_samples(&self) -> Option<Vec<usize>> {
        let dt = self.domain().dt()?;
        self.delays
            .iter()
            .map(|&t| samples_of(t, dt).ok())
            .collect()
    }

    /// Exact transfer matrix (`p × m`) at the complex point `s` (continuous) or `z` (sampled):
    /// `H = P₁₁ + P₁₂ Δ (I − P₂₂ Δ)⁻¹ P₂₁` with `Δ = diag(e^{−sτ_i})`, or `diag(z^{−n_i})` when
    /// sampled (Gahinet & Shampine 2004, eq. (2)). Builds a [`DelayFreqResp`] (a Hessenberg
    /// reduction of the inner system); for many points use [`Self::freqresp`] or the workspace.
    ///
    /// Errors: [`LtiError::Singular`] when `s` is a pole of the inner system or `I − P₂₂Δ` is
    /// singular (`s` is then a pole of the delay system); [`LtiError::NonFinite`] for a
    /// non-finite `s` or `e^{−sτ_i}`.
    pub fn eval(&self, s: C64) -> Result<Mat<C64>> {
        let mut ws = DelayFreqResp::new(self)?;
        let mut out = ws.new_output();
        ws.eval_into(s, &mut out)?;
        Ok(out)
    }

    /// Exact frequency response at the angular frequencies `w` (rad/s): `H(jω)`, or `H(e^{jωT})`
    /// when sampled (one `p × m` matrix per frequency). The inner system is reduced to
    /// Hessenberg form once ([`DelayFreqResp`]); each frequency then costs O(n²(1 + min(m + k,
    /// p + k))) for the inner response plus O(k³ + k²m + pkm) for the LFT.
    pub fn freqresp(&self, w: &[f64]) -> Result<Vec<Mat<C64>>> {
        let mut ws = DelayFreqResp::new(self)?;
        let mut out = Vec::with_capacity(w.len());
        for &wk in w {
            let mut h = ws.new_output();
            ws.freq_into(wk, &mut h)?;
            out.push(h);
        }
        Ok(out)
    }

    /// A finite-dimensional state space with each delay replaced by its `[order/order]` Padé
    /// approximant ([`pade_ss`], `order` states per delay channel), closing the LFT
    /// `F_l(P, Δ_pade)` in state space. States: those of the inner system, then `order` per
    /// channel named `"<channel>_pade<j>"`.
    ///
    /// For a sampled system the delays are exact shifts and this returns [`Self::to_ss_exact`]
    /// whatever the order.
    ///
    /// Errors: [`LtiError::AlgebraicLoop`] when `I − D_Δ P₂₂(∞)` is singular.
    pub fn pade(&self, order: usize) -> Result<Ss> {
        if !self.domain().is_continuous() {
            return self.to_ss_exact();
        }
        let mut blocks = Vec::with_capacity(self.ndelays());
        for &t in &self.delays {
            blocks.push(pade_ss(t, order)?);
        }
        self.close_with(&blocks, "pade")
    }

    /// For a sampled system, the exact delay-free state space: each delay of `n_i` samples is a
    /// shift register `ξ⁺ = S ξ + e₁ z_i`, `w_i = e_{n_i}ᵀ ξ` (`n_i` states, `w_i = z_i` when
    /// `n_i = 0`), and the LFT is closed in state space.
    ///
    /// Errors: [`LtiError::WrongDomain`] for a continuous system with a nonzero delay (use
    /// [`Self::pade`]); [`LtiError::AlgebraicLoop`] when a zero delay closes an algebraic loop.
    pub fn to_ss_exact(&self) -> Result<Ss> {
        let domain = self.domain();
        let mut blocks = Vec::with_capacity(self.ndelays());
        for &t in &self.delays {
            let n = match domain {
                TimeDomain::Discrete(dt) => samples_of(t, dt)?,
                TimeDomain::Continuous if t == 0.0 => 0,
                TimeDomain::Continuous => {
                    return Err(LtiError::WrongDomain {
                        operation: "exact delay-free realisation (to_ss_exact)".into(),
                        expected: "sampled".into(),
                        got: domain,
                    })
                }
            };
            let a = Mat::from_fn(n, n, |i, j| if i == j + 1 { 1.0 } else { 0.0 });
            let b = Mat::from_fn(n, 1, |i, _| if i == 0 { 1.0 } else { 0.0 });
            let c = Mat::from_fn(1, n, |_, j| if j + 1 == n { 1.0 } else { 0.0 });
            let d = Mat::from_fn(1, 1, |_, _| if n == 0 { 1.0 } else { 0.0 });
            blocks.push(Ss::new(a, b, c, d, domain)?);
        }
        self.close_with(&blocks, "shift")
    }

    /// Close the delay channels with the SISO systems `blocks[i]` (`w_i = blocks[i] z_i`); the
    /// states of `blocks[i]` are named `"<channel>_<tag><j>"`.
    fn close_with(&self, blocks: &[Ss], tag: &str) -> Result<Ss> {
        let (m, p, k) = (self.ninputs(), self.noutputs(), self.ndelays());
        let mut parts = Vec::with_capacity(k + 1);
        parts.push(self.inner.clone());
        for (blk, chan) in blocks.iter().zip(self.delay_output_names()) {
            let names: Vec<String> = (0..blk.nstates())
                .map(|j| format!("{chan}_{tag}{j}"))
                .collect();
            parts.push(blk.clone().with_state_names(&names)?);
        }
        let appended = appended_with_names(&parts)?;
        // appended inputs [u (m); w (k); zδ (k)], outputs [y (p); z (k); wδ (k)]
        let (nv, nr) = (m + 2 * k, p + 2 * k);
        let mut kk = Mat::zeros(nv, nr);
        place(&mut kk, m, p + k, k, 1.0); // w ← wδ
        place(&mut kk, m + k, p, k, 1.0); // zδ ← z
        let mut e = Mat::zeros(nv, m);
        place(&mut e, 0, 0, m, 1.0);
        let mut f = Mat::zeros(p, nr);
        place(&mut f, 0, 0, p, 1.0);
        close_static(&appended, &kk, &e, &f, &Mat::zeros(p, m))?
            .with_input_names(self.input_names())?
            .with_output_names(self.output_names())
    }

    /// Series connection `next ∘ self` (`self` first): `H = H_next · H_self`. The outputs of
    /// `self` feed the inputs of `next` in order; external inputs are those of `self`, outputs
    /// those of `next`; the delay channels of both are kept (`self`'s first).
    ///
    /// Errors: [`LtiError::DomainMismatch`], [`LtiError::Dimension`] when the outputs of `self`
    /// do not match the inputs of `next`.
    pub fn series(&self, next: &DelaySs) -> Result<DelaySs> {
        if self.noutputs() != next.ninputs() {
            return Err(LtiError::Dimension {
                what: "inputs of the second system in series (must equal outputs of the first)"
                    .into(),
                expected: self.noutputs(),
                got: next.ninputs(),
            });
        }
        self.combine(next, Op::Series)
    }

    /// Parallel connection `H = H_self + H_other` (same inputs, outputs summed); names are those
    /// of `self`.
    ///
    /// Errors: [`LtiError::DomainMismatch`], [`LtiError::Dimension`] when sizes differ.
    pub fn parallel(&self, other: &DelaySs) -> Result<DelaySs> {
        for (what, a, b) in [
            (
                "inputs of the parallel systems",
                self.ninputs(),
                other.ninputs(),
            ),
            (
                "outputs of the parallel systems",
                self.noutputs(),
                other.noutputs(),
            ),
        ] {
            if a != b {
                return Err(LtiError::Dimension {
                    what: what.into(),
                    expected: a,
                    got: b,
                });
            }
        }
        self.combine(other, Op::Parallel)
    }

    /// Feedback connection: `u_self = u + sign · y_k`, `u_k = y_self`, output `y_self`, so that
    /// `H = (I − sign · H_self H_k)⁻¹ H_self` (`sign = −1` for negative feedback, as
    /// python-control `feedback`). `k` maps the outputs of `self` to its inputs.
    ///
    /// Errors: [`LtiError::DomainMismatch`], [`LtiError::Dimension`], and
    /// [`LtiError::AlgebraicLoop`] when `I − sign · D_self D_k` is singular.
    pub fn feedback(&self, k: &DelaySs, sign: f64) -> Result<DelaySs> {
        if !sign.is_finite() {
            return Err(LtiError::NonFinite {
                what: "feedback sign".into(),
            });
        }
        for (what, a, b) in [
            (
                "inputs of the feedback system (must equal outputs of the forward system)",
                self.noutputs(),
                k.ninputs(),
            ),
            (
                "outputs of the feedback system (must equal inputs of the forward system)",
                self.ninputs(),
                k.noutputs(),
            ),
        ] {
            if a != b {
                return Err(LtiError::Dimension {
                    what: what.into(),
                    expected: a,
                    got: b,
                });
            }
        }
        self.combine(k, Op::Feedback(sign))
    }

    /// Append `diag(P_self, P_other)` and wire it: new inputs `[u; w₁; w₂]`, outputs
    /// `[y; z₁; z₂]`, delays `[τ₁; τ₂]`.
    fn combine(&self, other: &DelaySs, op: Op) -> Result<DelaySs> {
        self.domain().join(other.domain())?;
        let (m1, k1, p1) = (self.ninputs(), self.ndelays(), self.noutputs());
        let (m2, k2, p2) = (other.ninputs(), other.ndelays(), other.noutputs());
        let appended = appended_with_names(&[self.inner.clone(), other.inner.clone()])?;
        // offsets in the appended system
        let (v_u1, v_w1, v_u2, v_w2) = (0, m1, m1 + k1, m1 + k1 + m2);
        let (r_y1, r_z1, r_y2, r_z2) = (0, p1, p1 + k1, p1 + k1 + p2);
        let (nv, nr) = (m1 + k1 + m2 + k2, p1 + k1 + p2 + k2);
        let (m_ext, p_ext) = match op {
            Op::Series => (m1, p2),
            Op::Parallel | Op::Feedback(_) => (m1, p1),
        };
        let nnu = m_ext + k1 + k2;
        let npo = p_ext + k1 + k2;
        // u_appended = mm · y_appended + nn · ν, η = rr · y_appended
        let mut mm = Mat::zeros(nv, nr);
        let mut nn = Mat::zeros(nv, nnu);
        let mut rr = Mat::zeros(npo, nr);
        // delay channels pass through: ν = [u; w1; w2], η = [y; z1; z2]
        place(&mut nn, v_w1, m_ext, k1, 1.0);
        place(&mut nn, v_w2, m_ext + k1, k2, 1.0);
        place(&mut rr, p_ext, r_z1, k1, 1.0);
        place(&mut rr, p_ext + k1, r_z2, k2, 1.0);
        place(&mut nn, v_u1, 0, m1, 1.0);
        match op {
            Op::Series => {
                place(&mut mm, v_u2, r_y1, m2, 1.0);
                place(&mut rr, 0, r_y2, p2, 1.0);
            }
            Op::Parallel => {
                place(&mut nn, v_u2, 0, m2, 1.0);
                place(&mut rr, 0, r_y1, p1, 1.0);
                place(&mut rr, 0, r_y2, p2, 1.0);
            }
            Op::Feedback(sign) => {
                place(&mut mm, v_u1, r_y2, m1, sign);
                place(&mut mm, v_u2, r_y1, m2, 1.0);
                place(&mut rr, 0, r_y1, p1, 1.0);
            }
        }
        let closed = close_static(&appended, &mm, &nn, &rr, &Mat::zeros(npo, nnu))?;
        let ins = self.input_names().to_vec();
        let outs = match op {
            Op::Series => other.output_names().to_vec(),
            _ => self.output_names().to_vec(),
        };
        let states = closed.state_names().to_vec();
        let inner = name_inner(closed, &ins, &outs, &states)?;
        let mut delays = self.delays.clone();
        delays.extend_from_slice(&other.delays);
        DelaySs::new(inner, delays)
    }
}

/// `diag(parts)` ([`append_all`]) with the parts' output names (prefixed `"<part>."` where they
/// clash), so that an algebraic loop found by [`close_static`] is reported by signal name.
fn appended_with_names(parts: &[Ss]) -> Result<Ss> {
    let refs: Vec<&Ss> = parts.iter().collect();
    let lists: Vec<&[String]> = parts.iter().map(|s| s.output_names()).collect();
    let names = crate::interconnect::unique_concat(&lists).unwrap_or_else(|| {
        parts
            .iter()
            .enumerate()
            .flat_map(|(k, s)| s.output_names().iter().map(move |y| format!("{k}.{y}")))
            .collect()
    });
    append_all(&refs)?.with_output_names(&names)
}

impl From<Ss> for DelaySs {
    fn from(sys: Ss) -> Self {
        DelaySs::from_ss(sys)
    }
}

/// Name an inner system: external inputs/outputs `ins`/`outs`, delay channels fresh
/// `delay_w<i>` / `delay_z<i>` (made unique against the external names), states `states`.
pub(crate) fn name_inner(
    inner: Ss,
    ins: &[String],
    outs: &[String],
    states: &[String],
) -> Result<Ss> {
    let kw = inner.ninputs() - ins.len();
    let kz = inner.noutputs() - outs.len();
    let mut all_in: Vec<String> = ins.to_vec();
    all_in.extend(fresh_names("delay_w", kw, ins));
    let mut all_out: Vec<String> = outs.to_vec();
    all_out.extend(fresh_names("delay_z", kz, outs));
    inner
        .with_input_names(&all_in)?
        .with_output_names(&all_out)?
        .with_state_names(states)
}

/// Keep an inner index only if it is an external signal.
fn external(found: Result<usize>, names: &[String], name: &str) -> Result<usize> {
    match found {
        Ok(i) if i < names.len() => Ok(i),
        _ => Err(LtiError::UnknownSignal {
            name: name.into(),
            known: names.join(", "),
        }),
    }
}

/// The number of samples `n = τ/T`, failing unless `τ` is an integer multiple of `T` to `10⁻⁹`
/// relative and at most [`MAX_DELAY_STEPS`](crate::limits::MAX_DELAY_STEPS) (so the count
/// converts to an integer exactly).
pub(crate) fn samples_of(tau: f64, dt: f64) -> Result<usize> {
    let r = tau / dt;
    if crate::limits::steps(r, crate::limits::MAX_DELAY_STEPS).is_none() {
        return Err(LtiError::InvalidArgument {
            name: "delay".into(),
            reason: crate::limits::steps_message(tau, dt, crate::limits::MAX_DELAY_STEPS),
        });
    }
    let n = r.round();
    if (r - n).abs() > 1e-9 * r.max(1.0) {
        return Err(LtiError::InvalidArgument {
            name: "delay".into(),
            reason: format!(
                "{} s is not an integer multiple of the sampling period {} s ({} samples)",
                crate::error::compact(tau),
                crate::error::compact(dt),
                crate::error::compact(r)
            ),
        });
    }
    Ok(n as usize)
}

/// Allocation-free exact frequency response of a [`DelaySs`] (the second tier of
/// [`DelaySs::eval`] / [`DelaySs::freqresp`], for frequency sweeps in hot loops).
///
/// Built once per system: the inner system `P` gets a [`FreqResp`] workspace (balancing and a
/// Hessenberg reduction, Laub 1981), and buffers for the LFT are allocated. At each point `s`
///
/// 1. `P(s)` (`(p + k) × (m + k)`) is evaluated by the Hessenberg solver;
/// 2. `Δ = diag(e^{−sτ_i})` (sampled: `z^{−n_i}`);
/// 3. `X = (I − P₂₂ Δ)⁻¹ P₂₁` by Gaussian elimination with partial pivoting on the `k × k`
///    matrix, in place;
/// 4. `H = P₁₁ + (P₁₂ Δ) X` (Gahinet & Shampine 2004, eq. (2)).
///
/// `I − P₂₂Δ` is declared singular ([`LtiError::Singular`], `s` is a pole of the delay system)
/// when a pivot is at most `k ε ‖ |I| + |P₂₂Δ| ‖_∞` (the size of the terms that cancel, so the
/// test is relative to the rounding errors in forming `I − P₂₂Δ`); the reported `rcond` is the
/// smallest pivot over that norm.
///
/// ```
/// use teleop_lti::{delay::DelayFreqResp, DelaySs, Ss, TimeDomain, Complex64};
/// // G(s) = e^{−0.5 s} / (s + 2)
/// let g = Ss::from_rows(&[vec![-2.0]], &[vec![1.0]], &[vec![1.0]], &[],
///                       TimeDomain::Continuous).unwrap();
/// let d = DelaySs::with_input_delay(g, 0.5).unwrap();
/// let mut ws = DelayFreqResp::new(&d).unwrap();
/// let mut h = ws.new_output();
/// for w in [0.1, 1.0, 10.0] {
///     ws.freq_into(w, &mut h).unwrap(); // no allocation here
///     let jw = Complex64::new(0.0, w);
///     assert!((h[(0, 0)] - (-0.5 * jw).exp() / (jw + 2.0)).norm() < 1e-15);
/// }
/// ```
#[derive(Debug, Clone)]
pub struct DelayFreqResp {
    inner: FreqResp,
    /// External inputs, outputs and delay channels.
    m: usize,
    p: usize,
    k: usize,
    domain: TimeDomain,
    /// Delays in seconds (continuous) and in samples (sampled).
    delays: Vec<f64>,
    samples: Vec<i32>,
    // scratch
    pv: Mat<C64>,
    delta: Vec<C64>,
    lu: Mat<C64>,
    x: Mat<C64>,
}

impl DelayFreqResp {
    /// Build the workspace of `sys` (O(n³) once, for the Hessenberg reduction of the inner
    /// system).
    pub fn new(sys: &DelaySs) -> Result<Self> {
        let (m, p, k) = (sys.ninputs(), sys.noutputs(), sys.ndelays());
        let inner = FreqResp::new(&sys.inner)?;
        let samples = match sys.domain() {
            TimeDomain::Continuous => vec![],
            TimeDomain::Discrete(dt) => sys
                .delays
                .iter()
                .map(|&t| samples_of(t, dt).map(|n| n as i32))
                .collect::<Result<_>>()?,
        };
        Ok(DelayFreqResp {
            pv: inner.new_output(),
            inner,
            m,
            p,
            k,
            domain: sys.domain(),
            delays: sys.delays.clone(),
            samples,
            delta: vec![C64::new(0.0, 0.0); k],
            lu: Mat::zeros(k, k),
            x: Mat::zeros(k, m),
        })
    }

    /// Number of external outputs p (rows of the result).
    pub fn noutputs(&self) -> usize {
        self.p
    }

    /// Number of external inputs m (columns of the result).
    pub fn ninputs(&self) -> usize {
        self.m
    }

    /// A zero `p × m` matrix of the right size for [`Self::eval_into`].
    pub fn new_output(&self) -> Mat<C64> {
        Mat::zeros(self.p, self.m)
    }

    /// Exact response at `w` rad/s into `out` (`p × m`): `H(jω)`, or `H(e^{jωT})` when sampled.
    /// Does not allocate on success; a non-finite `w` is [`LtiError::NonFinite`].
    pub fn freq_into(&mut self, w: f64, out: &mut Mat<C64>) -> Result<()> {
        self.eval_into(self.domain.frequency_point(w), out)
    }

    /// Exact transfer matrix at the complex point `s` (`z` when sampled) into `out` (`p × m`).
    /// Does not allocate on success. Errors: [`LtiError::Dimension`] for a wrongly sized `out`;
    /// [`LtiError::NonFinite`] for a non-finite `s` or delay factor `e^{−sτ}`;
    /// [`LtiError::Singular`] at a pole of the inner system or of the delay system. `out` is
    /// unspecified after an error.
    pub fn eval_into(&mut self, s: C64, out: &mut Mat<C64>) -> Result<()> {
        let (m, p, k) = (self.m, self.p, self.k);
        if out.nrows() != p || out.ncols() != m {
            let (expected, got) = if out.nrows() != p {
                (p, out.nrows())
            } else {
                (m, out.ncols())
            };
            return Err(LtiError::Dimension {
                what: "size of the output matrix of DelayFreqResp::eval_into (p × m)".into(),
                expected,
                got,
            });
        }
        self.inner.eval_into(s, &mut self.pv)?;
        let pv = &self.pv;
        for i in 0..p {
            for j in 0..m {
                out[(i, j)] = pv[(i, j)];
            }
        }
        if k == 0 {
            return Ok(());
        }
        for (i, d) in self.delta.iter_mut().enumerate() {
            *d = match self.domain {
                TimeDomain::Continuous => (-s * self.delays[i]).exp(),
                TimeDomain::Discrete(_) if self.samples[i] == 0 => C64::new(1.0, 0.0),
                TimeDomain::Discrete(_) => s.powi(-self.samples[i]),
            };
            if !(d.re.is_finite() && d.im.is_finite()) {
                return Err(LtiError::NonFinite {
                    what: format!("delay factor of channel {i} at s = {}{:+}j", s.re, s.im),
                });
            }
        }
        // lu = I − P22 Δ, x = P21; the scale of the singularity test is the row-sum norm of
        // the two terms, ‖ |I| + |P22 Δ| ‖_∞ (what cancels when s is a pole)
        let mut norm = 0.0f64;
        for i in 0..k {
            let mut row = 1.0;
            for j in 0..k {
                let one = if i == j { 1.0 } else { 0.0 };
                let pd = pv[(p + i, m + j)] * self.delta[j];
                self.lu[(i, j)] = C64::new(one, 0.0) - pd;
                row += pd.norm();
            }
            norm = norm.max(row);
            for j in 0..m {
                self.x[(i, j)] = pv[(p + i, j)];
            }
        }
        solve_in_place(&mut self.lu, &mut self.x, norm)?;
        // H = P11 + (P12 Δ) X
        for c in 0..k {
            for i in 0..p {
                let a = pv[(i, m + c)] * self.delta[c];
                if a == C64::new(0.0, 0.0) {
                    continue;
                }
                for j in 0..m {
                    out[(i, j)] += a * self.x[(c, j)];
                }
            }
        }
        Ok(())
    }
}

/// Solve `lu · X = x` in place (`x ← lu⁻¹ x`, `lu` overwritten by its LU factors) by Gaussian
/// elimination with partial pivoting; [`LtiError::Singular`] when a pivot is at most
/// `k ε norm`.
fn solve_in_place(lu: &mut Mat<C64>, x: &mut Mat<C64>, norm: f64) -> Result<()> {
    let (k, m) = (lu.nrows(), x.ncols());
    let tol = k as f64 * f64::EPSILON * norm;
    let mut min_pivot = f64::INFINITY;
    for c in 0..k {
        let piv = (c..k)
            .max_by(|&a, &b| lu[(a, c)].norm().total_cmp(&lu[(b, c)].norm()))
            .unwrap_or(c);
        let pn = lu[(piv, c)].norm();
        min_pivot = min_pivot.min(pn);
        if pn.is_nan() || pn <= tol {
            return Err(LtiError::Singular {
                what: "I − P22(s)Δ(s) (s is a pole of the delay system)".into(),
                rcond: if norm > 0.0 { min_pivot / norm } else { 0.0 },
            });
        }
        if piv != c {
            for j in 0..k {
                let t = lu[(c, j)];
                lu[(c, j)] = lu[(piv, j)];
                lu[(piv, j)] = t;
            }
            for j in 0..m {
                let t = x[(c, j)];
                x[(c, j)] = x[(piv, j)];
                x[(piv, j)] = t;
            }
        }
        let inv = lu[(c, c)].inv();
        for r in c + 1..k {
            let l = lu[(r, c)] * inv;
            if l == C64::new(0.0, 0.0) {
                continue;
            }
            for j in c + 1..k {
                let u = lu[(c, j)];
                lu[(r, j)] -= l * u;
            }
            for j in 0..m {
                let u = x[(c, j)];
                x[(r, j)] -= l * u;
            }
        }
    }
    for c in (0..k).rev() {
        let inv = lu[(c, c)].inv();
        for j in 0..m {
            let mut v = x[(c, j)];
            for t in c + 1..k {
                v -= lu[(c, t)] * x[(t, j)];
            }
            x[(c, j)] = v * inv;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::tf::Tf;

    fn lag2() -> Ss {
        // G(s) = 2 / (s² + 0.6 s + 1)
        Ss::from_rows(
            &[vec![0.0, 1.0], vec![-1.0, -0.6]],
            &[vec![0.0], vec![2.0]],
            &[vec![1.0, 0.0]],
            &[],
            TimeDomain::Continuous,
        )
        .unwrap()
    }

    fn gain(k: f64, domain: TimeDomain) -> DelaySs {
        DelaySs::from_ss(Ss::gain(Mat::from_fn(1, 1, |_, _| k), domain).unwrap())
    }

    #[test]
    fn input_delay_response_is_exact() {
        let g = lag2();
        let tau = 0.35;
        let d = DelaySs::with_input_delay(g.clone(), tau).unwrap();
        assert_eq!((d.ninputs(), d.noutputs(), d.ndelays()), (1, 1, 1));
        let w = [0.0, 0.1, 1.0, 3.0, 30.0];
        let h = d.freqresp(&w).unwrap();
        for (hk, &wk) in h.iter().zip(&w) {
            let jw = C64::new(0.0, wk);
            let want = g.eval(jw).unwrap()[(0, 0)] * (-jw * tau).exp();
            assert!(
                (hk[(0, 0)] - want).norm() < 1e-14 * want.norm().max(1.0),
                "{wk}"
            );
        }
        let o = DelaySs::with_output_delay(g.clone(), tau).unwrap();
        for wk in w {
            let s = C64::new(0.0, wk);
            assert!((o.eval(s).unwrap()[(0, 0)] - d.eval(s).unwrap()[(0, 0)]).norm() < 1e-14);
        }
    }

    #[test]
    fn mimo_delay_vectors() {
        // 2×2 static-plus-dynamics system, input delays (0.1, 0.5), output delays (0.2, 0.0)
        let g = Ss::from_rows(
            &[vec![-1.0, 0.0], vec![0.0, -3.0]],
            &[vec![1.0, 0.5], vec![0.0, 2.0]],
            &[vec![1.0, 1.0], vec![0.0, 1.0]],
            &[vec![0.0, 0.1], vec![0.2, 0.0]],
            TimeDomain::Continuous,
        )
        .unwrap();
        let ti = [0.1, 0.5];
        let to = [0.2, 0.0];
        let di = DelaySs::with_input_delays(g.clone(), &ti).unwrap();
        let dout = DelaySs::with_output_delays(g.clone(), &to).unwrap();
        let s = C64::new(0.3, 2.0);
        let gv = g.eval(s).unwrap();
        let hi = di.eval(s).unwrap();
        let ho = dout.eval(s).unwrap();
        for i in 0..2 {
            for j in 0..2 {
                let wi = gv[(i, j)] * (-s * ti[j]).exp();
                let wo = gv[(i, j)] * (-s * to[i]).exp();
                assert!((hi[(i, j)] - wi).norm() < 1e-14);
                assert!((ho[(i, j)] - wo).norm() < 1e-14);
            }
        }
        assert!(DelaySs::with_input_delays(g, &[0.1]).is_err());
    }

    #[test]
    fn delayed_feedback_loop_matches_closed_form() {
        // T(s) = G e^{−sτ} / (1 + G e^{−sτ})
        let g = lag2();
        let tau = 0.2;
        let l = DelaySs::with_input_delay(g.clone(), tau).unwrap();
        let cl = l
            .feedback(&gain(1.0, TimeDomain::Continuous), -1.0)
            .unwrap();
        assert_eq!(cl.ndelays(), 1);
        for wk in [0.0, 0.3, 1.0, 1.7, 5.0, 40.0] {
            let jw = C64::new(0.0, wk);
            let ge = g.eval(jw).unwrap()[(0, 0)] * (-jw * tau).exp();
            let want = ge / (1.0 + ge);
            let got = cl.eval(jw).unwrap()[(0, 0)];
            assert!(
                (got - want).norm() < 1e-13 * want.norm().max(1e-3),
                "w={wk}: {got} vs {want}"
            );
        }
        // positive feedback: G e / (1 − G e) with a small gain
        let pf = l.feedback(&gain(0.1, TimeDomain::Continuous), 1.0).unwrap();
        let jw = C64::new(0.0, 0.7);
        let ge = g.eval(jw).unwrap()[(0, 0)] * (-jw * tau).exp();
        assert!((pf.eval(jw).unwrap()[(0, 0)] - ge / (1.0 - 0.1 * ge)).norm() < 1e-13);
    }

    #[test]
    fn pade_error_shrinks_with_order() {
        let g = lag2();
        let tau = 0.5;
        let cl = DelaySs::with_input_delay(g, tau)
            .unwrap()
            .feedback(&gain(1.0, TimeDomain::Continuous), -1.0)
            .unwrap();
        let w: Vec<f64> = (0..40)
            .map(|i| 0.05 * 1.12f64.powi(i))
            .filter(|&x| x < 4.0)
            .collect();
        let exact = cl.freqresp(&w).unwrap();
        let mut last = f64::INFINITY;
        for order in 1..=7 {
            let approx = cl.pade(order).unwrap();
            assert_eq!(approx.nstates(), 2 + order);
            let mut e = 0.0f64;
            for (wk, ex) in w.iter().zip(&exact) {
                let a = approx.eval(C64::new(0.0, *wk)).unwrap();
                e = e.max((a[(0, 0)] - ex[(0, 0)]).norm());
            }
            assert!(e < last, "order {order}: error {e} ≥ {last}");
            last = e;
        }
        assert!(last < 1e-8, "order 7 error {last}");
        // order 0 replaces the delay by 1
        let p0 = cl.pade(0).unwrap();
        assert_eq!(p0.nstates(), 2);
    }

    #[test]
    fn series_and_parallel_multiply_and_add() {
        let g = lag2();
        let h = Ss::from_rows(
            &[vec![-4.0]],
            &[vec![4.0]],
            &[vec![1.0]],
            &[vec![0.5]],
            TimeDomain::Continuous,
        )
        .unwrap();
        let a = DelaySs::with_input_delay(g.clone(), 0.1).unwrap();
        let b = DelaySs::with_output_delay(h.clone(), 0.25).unwrap();
        let ser = a.series(&b).unwrap();
        let par = a.parallel(&b).unwrap();
        assert_eq!(ser.delays(), &[0.1, 0.25]);
        for wk in [0.2, 2.0, 9.0] {
            let s = C64::new(0.0, wk);
            let av = g.eval(s).unwrap()[(0, 0)] * (-s * 0.1).exp();
            let bv = h.eval(s).unwrap()[(0, 0)] * (-s * 0.25).exp();
            assert!((ser.eval(s).unwrap()[(0, 0)] - av * bv).norm() < 1e-14);
            assert!((par.eval(s).unwrap()[(0, 0)] - (av + bv)).norm() < 1e-14);
        }
        // the Padé realisation of a series has all states and the right names
        let ps = ser.pade(3).unwrap();
        assert_eq!(ps.nstates(), 2 + 1 + 3 + 3);
        let mut names = ps.state_names().to_vec();
        names.sort();
        names.dedup();
        assert_eq!(names.len(), ps.nstates());
    }

    #[test]
    fn sampled_delays_are_shift_registers() {
        let dt = 0.1;
        let g = Tf::discrete(&[0.5], &[1.0, -0.5], dt).unwrap();
        let gs = g.to_ss().unwrap();
        let d = DelaySs::with_input_delay(gs.clone(), 0.3).unwrap();
        assert_eq!(d.delay_samples(), Some(vec![3]));
        let ex = d.to_ss_exact().unwrap();
        assert_eq!(ex.nstates(), 1 + 3);
        let cl = d
            .feedback(&gain(0.5, TimeDomain::Discrete(dt)), -1.0)
            .unwrap();
        let cle = cl.to_ss_exact().unwrap();
        for wk in [0.1, 1.0, 10.0, 31.0] {
            let z = C64::from_polar(1.0, wk * dt);
            let ge = g.eval(z) * z.powi(-3);
            assert!((ex.eval(z).unwrap()[(0, 0)] - ge).norm() < 1e-14);
            assert!((d.eval(z).unwrap()[(0, 0)] - ge).norm() < 1e-14);
            let want = ge / (1.0 + 0.5 * ge);
            assert!((cle.eval(z).unwrap()[(0, 0)] - want).norm() < 1e-13);
            assert!((cl.freqresp(&[wk]).unwrap()[0][(0, 0)] - want).norm() < 1e-13);
        }
        // pade on a sampled system is the exact realisation
        assert_eq!(cl.pade(1).unwrap().nstates(), cle.nstates());
        // a zero-sample delay is a direct connection
        let d0 = DelaySs::with_input_delay(gs.clone(), 0.0).unwrap();
        assert_eq!(d0.to_ss_exact().unwrap().nstates(), 1);
        let e = DelaySs::with_input_delay(gs, 0.15).unwrap_err();
        assert!(e.to_string().contains("integer multiple"), "{e}");
    }

    #[test]
    fn errors_and_names() {
        let g = lag2()
            .with_input_names(&["f"])
            .unwrap()
            .with_output_names(&["x"])
            .unwrap();
        assert!(matches!(
            DelaySs::with_input_delay(g.clone(), -0.1),
            Err(LtiError::InvalidDelay(_))
        ));
        assert!(matches!(
            DelaySs::new(g.clone(), vec![0.1, 0.2]),
            Err(LtiError::Dimension { .. })
        ));
        let d = DelaySs::with_input_delay(g.clone(), 0.1).unwrap();
        assert_eq!(d.input_names(), &["f".to_string()]);
        assert_eq!(d.output_names(), &["x".to_string()]);
        assert_eq!(d.delay_input_names(), &["delay_w0".to_string()]);
        assert_eq!(d.input_index("f").unwrap(), 0);
        assert!(d.input_index("delay_w0").is_err());
        let r = d.clone().with_input_names(&["delay_w0"]).unwrap();
        assert_eq!(r.delay_input_names(), &["delay_w0_".to_string()]);
        let sampled = gain(1.0, TimeDomain::Discrete(0.1));
        assert!(matches!(
            d.series(&sampled),
            Err(LtiError::DomainMismatch { .. })
        ));
        assert!(matches!(d.to_ss_exact(), Err(LtiError::WrongDomain { .. })));
        let two = DelaySs::from_ss(Ss::gain(Mat::identity(2, 2), TimeDomain::Continuous).unwrap());
        assert!(matches!(d.series(&two), Err(LtiError::Dimension { .. })));
        assert!(matches!(d.parallel(&two), Err(LtiError::Dimension { .. })));
        // an algebraic loop through feedthrough: 1 − (−1)(1)(−1) = 0
        let one = gain(1.0, TimeDomain::Continuous);
        assert!(matches!(
            one.feedback(&one, 1.0),
            Err(LtiError::AlgebraicLoop { .. })
        ));
        // a pole of the delay-free part
        assert!(matches!(
            DelaySs::from_ss(lag2()).eval(C64::new(-0.3, (1.0f64 - 0.09).sqrt())),
            Err(LtiError::Singular { .. })
        ));
    }

    /// `P₁₁ + P₁₂Δ(I − P₂₂Δ)⁻¹P₂₁` by a dense evaluation of `P` and a full-pivoting LU (the
    /// route used before the Hessenberg workspace).
    fn dense_lft(d: &DelaySs, s: C64) -> Mat<C64> {
        use faer::linalg::solvers::Solve;
        let pv = crate::realize::testutil::eval(d.inner(), s);
        let (m, p, k) = (d.ninputs(), d.noutputs(), d.ndelays());
        let delta: Vec<C64> = d.delays().iter().map(|&t| (-s * t).exp()).collect();
        let lhs = Mat::from_fn(k, k, |i, j| {
            let one = if i == j { 1.0 } else { 0.0 };
            C64::new(one, 0.0) - pv[(p + i, m + j)] * delta[j]
        });
        let x = lhs.full_piv_lu().solve(pv.as_ref().submatrix(p, 0, k, m));
        let p12d = Mat::from_fn(p, k, |i, j| pv[(i, m + j)] * delta[j]);
        pv.as_ref().submatrix(0, 0, p, m).to_owned() + p12d * x
    }

    #[test]
    fn workspace_matches_the_dense_lft() {
        let mut rng = crate::realize::testutil::SeededRng::new(11);
        for trial in 0..6 {
            // 2 external inputs and outputs, 3 delay channels; a large P22 feedthrough forces
            // row interchanges in the k × k elimination
            let base = crate::realize::testutil::random_ss(&mut rng, 5, 5, 5);
            let (a, b, c, mut dd) = base.into_matrices();
            for i in 2..5 {
                for j in 2..5 {
                    dd[(i, j)] = 3.0 * rng.range(-1.0, 1.0);
                }
            }
            let inner = Ss::new(a, b, c, dd, TimeDomain::Continuous).unwrap();
            let d = DelaySs::new(inner, vec![0.1, 0.25 + 0.1 * trial as f64, 0.4]).unwrap();
            let mut ws = DelayFreqResp::new(&d).unwrap();
            assert_eq!((ws.noutputs(), ws.ninputs()), (2, 2));
            let mut h = ws.new_output();
            for s in [
                C64::new(0.0, 0.3),
                C64::new(0.0, 2.0),
                C64::new(0.2, -7.0),
                C64::new(-0.1, 40.0),
            ] {
                ws.eval_into(s, &mut h).unwrap();
                let want = dense_lft(&d, s);
                let scale = (0..2)
                    .flat_map(|i| (0..2).map(move |j| (i, j)))
                    .map(|ij| want[ij].norm())
                    .fold(0.0, f64::max);
                for i in 0..2 {
                    for j in 0..2 {
                        let e = (h[(i, j)] - want[(i, j)]).norm() / scale;
                        assert!(e < 1e-12, "trial {trial} s {s}: {e}");
                    }
                }
                assert_eq!(d.eval(s).unwrap(), h);
            }
            let w = [0.5, 5.0];
            let fr = d.freqresp(&w).unwrap();
            for (wk, f) in w.iter().zip(&fr) {
                ws.freq_into(*wk, &mut h).unwrap();
                assert_eq!(f, &h);
            }
        }
    }

    #[test]
    fn workspace_errors() {
        // a(t) = r(t) + a(t − τ): inner [a; z] = [[1, 1], [1, 1]] [r; w], H = 1/(1 − e^{−sτ})
        let tau = 0.1;
        let inner = Ss::gain(Mat::from_fn(2, 2, |_, _| 1.0), TimeDomain::Continuous).unwrap();
        let d = DelaySs::new(inner, vec![tau]).unwrap();
        let mut ws = DelayFreqResp::new(&d).unwrap();
        let mut h = ws.new_output();
        ws.freq_into(1.0, &mut h).unwrap();
        let jw = C64::new(0.0, 1.0);
        assert!((h[(0, 0)] - 1.0 / (1.0 - (-jw * tau).exp())).norm() < 1e-13);
        // poles at s = 2πj n/τ
        for w in [0.0, 2.0 * std::f64::consts::PI / tau] {
            let e = ws.freq_into(w, &mut h).unwrap_err();
            assert!(matches!(e, LtiError::Singular { .. }), "{w}: {e}");
            assert!(e.to_string().contains("pole of the delay system"), "{e}");
        }
        assert!(matches!(
            ws.freq_into(f64::NAN, &mut h),
            Err(LtiError::NonFinite { .. })
        ));
        assert!(matches!(
            ws.eval_into(C64::new(-1e5, 0.0), &mut h),
            Err(LtiError::NonFinite { .. })
        ));
        let mut wrong = Mat::zeros(2, 1);
        assert!(matches!(
            ws.eval_into(jw, &mut wrong),
            Err(LtiError::Dimension { .. })
        ));
        // the workspace is still usable after errors
        ws.freq_into(1.0, &mut h).unwrap();
        assert!((h[(0, 0)] - 1.0 / (1.0 - (-jw * tau).exp())).norm() < 1e-13);
    }
}
