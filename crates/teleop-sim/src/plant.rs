//! Exactly discretised LTI plants and sampled controllers with zero-order hold.
//!
//! **Plant.** A continuous block `ẋ = A x + B u, y = C x + D u` driven by an input that is held
//! constant over each base step `[t_k, t_k + Δt)` (the simulator's inputs are piecewise constant:
//! they are computed once per step) evolves *exactly* as
//!
//! ```text
//! x_{k+1} = A_d x_k + B_d u_k,   y_k = C x_k + D u_k,
//! A_d = e^{AΔt},   B_d = ∫₀^{Δt} e^{Aσ} dσ B,
//! ```
//!
//! the zero-order-hold equivalent (Franklin, Powell & Workman, *Digital Control of Dynamic
//! Systems*, 3rd ed., §4.3.3, eq. (4.58)), computed by [`teleop_lti::Ss::c2d`] with
//! [`Discretization::Zoh`] from `exp([[A, B], [0, 0]]Δt)`. There is no integration error: the
//! only error is the rounding of the matrix exponential (≈ 1e-15 relative).
//!
//! **Sampled controller.** A discrete controller `ξ_{j+1} = A_c ξ_j + B_c e_j, u_j = C_c ξ_j +
//! D_c e_j` with period `T = N·Δt` reads its input at the base steps `k = jN` and holds its output
//! `u_j` for the following `N` base steps (ZOH, Franklin et al. §4.3). With `N = 1` it runs at
//! the base rate. Its input is sampled at `t = jT` without anti-aliasing, like a real
//! controller.
//!
//! Both objects pre-allocate their state and output buffers; their per-step methods do not
//! allocate.

use crate::error::{positive, Result, SimError};
use teleop_lti::discretize::Discretization;
use teleop_lti::{Mat, Ss, TimeDomain};

/// Row-major dense copy of a faer matrix (the step loops below read it contiguously).
fn row_major(m: &Mat<f64>) -> Vec<f64> {
    let mut v = Vec::with_capacity(m.nrows() * m.ncols());
    for i in 0..m.nrows() {
        for j in 0..m.ncols() {
            v.push(m[(i, j)]);
        }
    }
    v
}

/// `out = M₁ x + M₂ u` with row-major `M₁` (rows × n) and `M₂` (rows × m).
#[inline]
fn affine(out: &mut [f64], m1: &[f64], x: &[f64], m2: &[f64], u: &[f64]) {
    let (n, m) = (x.len(), u.len());
    for (i, o) in out.iter_mut().enumerate() {
        let r1 = &m1[i * n..(i + 1) * n];
        let r2 = &m2[i * m..(i + 1) * m];
        let mut acc = 0.0;
        for (a, b) in r1.iter().zip(x) {
            acc += a * b;
        }
        for (a, b) in r2.iter().zip(u) {
            acc += a * b;
        }
        *o = acc;
    }
}

/// A sampled LTI system `x_{k+1} = A_d x_k + B_d u_k, y_k = C x_k + D u_k` with its state,
/// stepped without allocation. Input and output names are those of the source [`Ss`].
#[derive(Debug, Clone)]
pub struct DiscretePlant {
    ad: Vec<f64>,
    bd: Vec<f64>,
    c: Vec<f64>,
    d: Vec<f64>,
    n: usize,
    m: usize,
    p: usize,
    dt: f64,
    x: Vec<f64>,
    x_next: Vec<f64>,
    y: Vec<f64>,
    inputs: Vec<String>,
    outputs: Vec<String>,
}

impl DiscretePlant {
    /// The exact ZOH discretisation of the continuous system `sys` at step `dt` (s), with zero
    /// initial state.
    ///
    /// Errors: [`SimError::Parameter`] for `dt ≤ 0`; [`SimError::Lti`] if `sys` is sampled or
    /// `e^{AΔt}` overflows.
    pub fn from_continuous(sys: &Ss, dt: f64) -> Result<Self> {
        positive("dt", dt)?;
        let sd = sys.c2d(dt, Discretization::Zoh)?;
        Self::from_discrete(&sd)
    }

    /// A sampled system stepped as it is (its period is the step).
    ///
    /// Errors: [`SimError::Invalid`] if `sys` is continuous.
    pub fn from_discrete(sys: &Ss) -> Result<Self> {
        let dt =
            match sys.domain() {
                TimeDomain::Discrete(dt) => dt,
                TimeDomain::Continuous => return Err(SimError::Invalid(
                    "DiscretePlant::from_discrete needs a sampled system, got a continuous one \
                     (use from_continuous)"
                        .into(),
                )),
            };
        let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
        Ok(DiscretePlant {
            ad: row_major(sys.a()),
            bd: row_major(sys.b()),
            c: row_major(sys.c()),
            d: row_major(sys.d()),
            n,
            m,
            p,
            dt,
            x: vec![0.0; n],
            x_next: vec![0.0; n],
            y: vec![0.0; p],
            inputs: sys.input_names().to_vec(),
            outputs: sys.output_names().to_vec(),
        })
    }

    /// The step (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Number of states.
    pub fn nstates(&self) -> usize {
        self.n
    }

    /// Number of inputs.
    pub fn ninputs(&self) -> usize {
        self.m
    }

    /// Number of outputs.
    pub fn noutputs(&self) -> usize {
        self.p
    }

    /// Index of the input called `name`.
    pub fn input_index(&self, name: &str) -> Result<usize> {
        index_of(&self.inputs, name, "input")
    }

    /// Index of the output called `name`.
    pub fn output_index(&self, name: &str) -> Result<usize> {
        index_of(&self.outputs, name, "output")
    }

    /// The state `x_k`.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Set the state. Panics if `x0` has the wrong length (an internal contract).
    #[track_caller]
    pub fn set_state(&mut self, x0: &[f64]) {
        assert_eq!(x0.len(), self.n, "state length");
        self.x.copy_from_slice(x0);
    }

    /// The output `y_k = C x_k + D u_k` at the current step (stored, also returned).
    /// Panics if `u` has the wrong length.
    #[track_caller]
    pub fn output(&mut self, u: &[f64]) -> &[f64] {
        assert_eq!(u.len(), self.m, "input length");
        affine(&mut self.y, &self.c, &self.x, &self.d, u);
        &self.y
    }

    /// The last output computed by [`output`](Self::output) or [`step`](Self::step).
    pub fn last_output(&self) -> &[f64] {
        &self.y
    }

    /// Advance the state, `x_{k+1} = A_d x_k + B_d u_k`. Panics if `u` has the wrong length.
    #[track_caller]
    pub fn advance(&mut self, u: &[f64]) {
        assert_eq!(u.len(), self.m, "input length");
        affine(&mut self.x_next, &self.ad, &self.x, &self.bd, u);
        std::mem::swap(&mut self.x, &mut self.x_next);
    }

    /// One step: computes `y_k` from `x_k` and `u_k`, advances to `x_{k+1}`, returns `y_k`.
    #[track_caller]
    pub fn step(&mut self, u: &[f64]) -> &[f64] {
        assert_eq!(u.len(), self.m, "input length");
        affine(&mut self.y, &self.c, &self.x, &self.d, u);
        affine(&mut self.x_next, &self.ad, &self.x, &self.bd, u);
        std::mem::swap(&mut self.x, &mut self.x_next);
        &self.y
    }
}

fn index_of(names: &[String], name: &str, what: &str) -> Result<usize> {
    names.iter().position(|s| s == name).ok_or_else(|| {
        SimError::Invalid(format!(
            "no {what} called {name:?}; the {what}s are {}",
            names.join(", ")
        ))
    })
}

/// A discrete controller run every `N` base steps with its output held in between (ZOH).
#[derive(Debug, Clone)]
pub struct SampledController {
    sys: DiscretePlant,
    ratio: usize,
    phase: usize,
    held: Vec<f64>,
}

impl SampledController {
    /// A sampled controller `ctrl` (period `T`) on a simulation with base step `base_dt`;
    /// `T` must be a whole multiple `N ≥ 1` of `base_dt` (to 1e-9 relative). Output held at zero
    /// until the first sample.
    ///
    /// Errors: [`SimError::Invalid`] for a continuous `ctrl`; [`SimError::Parameter`] when `T` is
    /// not a whole multiple of `base_dt`.
    pub fn new(ctrl: &Ss, base_dt: f64) -> Result<Self> {
        positive("base_dt", base_dt)?;
        let sys = DiscretePlant::from_discrete(ctrl)?;
        let ratio = crate::error::whole_steps("controller period", sys.dt(), base_dt)?;
        if ratio == 0 {
            return Err(SimError::Parameter {
                key: "controller period".into(),
                value: sys.dt(),
                problem: format!(
                    "must be at least the base step {} s",
                    teleop_lti::error::compact(base_dt)
                ),
            });
        }
        let held = vec![0.0; sys.noutputs()];
        Ok(SampledController {
            sys,
            ratio,
            phase: 0,
            held,
        })
    }

    /// A continuous controller discretised at period `period` by `method` (Tustin is the usual
    /// choice for emulation design, ZOH keeps the step response), then as [`new`](Self::new).
    pub fn from_continuous(
        ctrl: &Ss,
        period: f64,
        method: Discretization,
        base_dt: f64,
    ) -> Result<Self> {
        positive("controller period", period)?;
        Self::new(&ctrl.c2d(period, method)?, base_dt)
    }

    /// Base steps per controller period, `N`.
    pub fn ratio(&self) -> usize {
        self.ratio
    }

    /// The controller's period `T = N·Δt` (s).
    pub fn period(&self) -> f64 {
        self.sys.dt()
    }

    /// The underlying discrete system (state, names).
    pub fn system(&self) -> &DiscretePlant {
        &self.sys
    }

    /// Called once per base step with the current input `e_k`: on a sampling step (`k ≡ 0 mod N`)
    /// computes `u_j = C_c ξ_j + D_c e_k`, advances `ξ`, and holds `u_j`; returns the held output.
    #[track_caller]
    pub fn step(&mut self, e: &[f64]) -> &[f64] {
        if self.phase == 0 {
            let y = self.sys.step(e);
            self.held.copy_from_slice(y);
        }
        self.phase += 1;
        if self.phase == self.ratio {
            self.phase = 0;
        }
        &self.held
    }

    /// The output currently held.
    pub fn held(&self) -> &[f64] {
        &self.held
    }

    /// True if the next call to [`step`](Self::step) samples.
    pub fn samples_next(&self) -> bool {
        self.phase == 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn first_order(k: f64, tau: f64) -> Ss {
        Ss::from_rows(
            &[vec![-1.0 / tau]],
            &[vec![k / tau]],
            &[vec![1.0]],
            &[],
            TimeDomain::Continuous,
        )
        .unwrap()
    }

    /// `ω²/(s² + 2ζω s + ω²)` in controllable form, output the position.
    fn second_order(w: f64, zeta: f64) -> Ss {
        Ss::from_rows(
            &[vec![0.0, 1.0], vec![-w * w, -2.0 * zeta * w]],
            &[vec![0.0], vec![w * w]],
            &[vec![1.0, 0.0]],
            &[],
            TimeDomain::Continuous,
        )
        .unwrap()
    }

    /// Closed-form unit-step response of `ω²/(s² + 2ζωs + ω²)` for 0 < ζ < 1
    /// (Ogata, *Modern Control Engineering*, 5th ed., eq. (5-12)).
    fn step2(w: f64, zeta: f64, t: f64) -> f64 {
        if t <= 0.0 {
            return 0.0;
        }
        let wd = w * (1.0 - zeta * zeta).sqrt();
        1.0 - (-zeta * w * t).exp()
            * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin())
    }

    fn step1(k: f64, tau: f64, t: f64) -> f64 {
        if t <= 0.0 {
            0.0
        } else {
            k * (1.0 - (-t / tau).exp())
        }
    }

    #[test]
    fn first_order_step_matches_closed_form() {
        let (k, tau, dt) = (2.5, 0.05, 1e-3);
        let mut p = DiscretePlant::from_continuous(&first_order(k, tau), dt).unwrap();
        for i in 0..2000 {
            let y = p.step(&[1.0])[0];
            assert!((y - step1(k, tau, i as f64 * dt)).abs() < 1e-9, "step {i}");
        }
    }

    #[test]
    fn second_order_step_matches_closed_form() {
        let (w, zeta, dt) = (2.0 * std::f64::consts::PI * 3.0, 0.2, 1e-3);
        let mut p = DiscretePlant::from_continuous(&second_order(w, zeta), dt).unwrap();
        for i in 0..3000 {
            let y = p.step(&[1.0])[0];
            assert!((y - step2(w, zeta, i as f64 * dt)).abs() < 1e-9, "step {i}");
        }
    }

    /// lsim equivalent: a staircase input held over each step is the superposition of shifted
    /// steps, `y(t) = Σ_j (u_j − u_{j−1}) s(t − t_j)`, with the closed-form step response `s`.
    #[test]
    fn staircase_input_matches_superposed_step_responses() {
        let dt = 2e-3;
        let (w, zeta) = (20.0, 0.35);
        let (k, tau) = (0.7, 0.03);
        let u: Vec<f64> = (0..400)
            .map(|i| ((i as f64) * 0.37).sin() + if i % 50 < 25 { 0.5 } else { -0.2 })
            .collect();
        let mut p2 = DiscretePlant::from_continuous(&second_order(w, zeta), dt).unwrap();
        let mut p1 = DiscretePlant::from_continuous(&first_order(k, tau), dt).unwrap();
        for i in 0..u.len() {
            let t = i as f64 * dt;
            let (mut r1, mut r2) = (0.0, 0.0);
            for j in 0..i {
                let du = u[j] - if j == 0 { 0.0 } else { u[j - 1] };
                r1 += du * step1(k, tau, t - j as f64 * dt);
                r2 += du * step2(w, zeta, t - j as f64 * dt);
            }
            let y1 = p1.step(&[u[i]])[0];
            let y2 = p2.step(&[u[i]])[0];
            assert!(
                (y1 - r1).abs() < 1e-9,
                "first order, step {i}: {y1} vs {r1}"
            );
            assert!(
                (y2 - r2).abs() < 1e-9,
                "second order, step {i}: {y2} vs {r2}"
            );
        }
    }

    #[test]
    fn feedthrough_and_names() {
        let sys = Ss::from_rows(
            &[vec![-1.0]],
            &[vec![1.0, 0.0]],
            &[vec![1.0], vec![0.0]],
            &[vec![0.0, 0.0], vec![3.0, 0.0]],
            TimeDomain::Continuous,
        )
        .unwrap()
        .with_input_names(&["f", "g"])
        .unwrap()
        .with_output_names(&["x", "y"])
        .unwrap();
        let mut p = DiscretePlant::from_continuous(&sys, 0.01).unwrap();
        assert_eq!(p.input_index("g").unwrap(), 1);
        assert_eq!(p.output_index("y").unwrap(), 1);
        assert!(p
            .output_index("z")
            .unwrap_err()
            .to_string()
            .contains("x, y"));
        assert_eq!(p.output(&[2.0, 0.0])[1], 6.0);
        assert!(DiscretePlant::from_continuous(&sys, 0.0).is_err());
    }

    /// A proportional controller sampled every N base steps on the first-order plant must equal
    /// the sampled closed loop computed at the controller period:
    /// `x_{j+1} = a x_j + (1 − a)K k_c (r − x_j)`, `a = e^{−T/τ}`.
    #[test]
    fn sampled_controller_holds_and_matches_sampled_closed_loop() {
        let (k, tau, base) = (1.0, 0.05, 1e-3);
        let n = 10;
        let period = n as f64 * base;
        let kc = 3.0;
        let ctrl = Ss::gain(Mat::from_fn(1, 1, |_, _| kc), TimeDomain::Discrete(period)).unwrap();
        let mut c = SampledController::new(&ctrl, base).unwrap();
        assert_eq!(c.ratio(), n);
        let mut p = DiscretePlant::from_continuous(&first_order(k, tau), base).unwrap();
        let a = (-period / tau).exp();
        let (r, mut xj) = (1.0, 0.0);
        let mut last_u = f64::NAN;
        for i in 0..500 {
            let x = p.output(&[0.0])[0];
            if i % n == 0 {
                assert!((x - xj).abs() < 1e-12, "sample {}: {x} vs {xj}", i / n);
            }
            let u = c.step(&[r - x])[0];
            if i % n != 0 {
                assert_eq!(u, last_u, "output must be held between samples");
            } else {
                xj = a * xj + (1.0 - a) * k * kc * (r - xj);
            }
            last_u = u;
            p.advance(&[u]);
        }
        // Period not a multiple of the base step.
        let bad = Ss::gain(Mat::from_fn(1, 1, |_, _| 1.0), TimeDomain::Discrete(2.5e-3)).unwrap();
        let e = SampledController::new(&bad, 1e-3).unwrap_err();
        assert!(e.to_string().contains("whole number of steps"), "{e}");
    }

    #[test]
    fn continuous_controller_discretised() {
        let pi = Ss::from_rows(
            &[vec![0.0]],
            &[vec![1.0]],
            &[vec![2.0]],
            &[vec![1.0]],
            TimeDomain::Continuous,
        )
        .unwrap();
        let mut c =
            SampledController::from_continuous(&pi, 0.01, Discretization::TUSTIN, 1e-3).unwrap();
        assert!((c.period() - 0.01).abs() < 1e-15);
        // Tustin PI 1 + 2/s on a unit step: u_j = 1 + 2·T·(j + ½) after the first sample.
        let mut outs = Vec::new();
        for _ in 0..50 {
            outs.push(c.step(&[1.0])[0]);
        }
        for j in 0..5 {
            let expect = 1.0 + 2.0 * 0.01 * (j as f64 + 0.5);
            assert!(
                (outs[j * 10] - expect).abs() < 1e-12,
                "{} vs {expect}",
                outs[j * 10]
            );
        }
    }
}
