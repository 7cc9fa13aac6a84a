//! Time simulation of state-space systems and of systems with internal delays.
//!
//! - [`lsim`]: response of an [`Ss`] to a sampled input `u_k = u(k·dt)` from `x(0) = x0`. A
//!   continuous system is discretised exactly for a zero-order-hold input
//!   (`x_{k+1} = e^{A dt} x_k + ∫₀^{dt} e^{Aσ} dσ B u_k`, [`Ss::c2d`] with
//!   [`Discretization::Zoh`]); a sampled system is iterated as it is.
//! - [`DelaySim`] and [`DelaySs::simulate`]: a continuous [`DelaySs`] with its delay lines
//!   `w_i(t) = z_i(t − τ_i)` held in ring buffers of past samples of `z_i`. The inner system is
//!   discretised exactly for a piecewise-*linear* (first-order-hold, triangle) input
//!   `v = [u; w]` (G. F. Franklin, J. D. Powell, M. Workman, *Digital Control of Dynamic Systems*,
//!   3rd ed., 1998, the triangle-hold equivalent):
//!
//!   ```text
//!   x_{k+1} = Φ x_k + Γ₀ v_k + Γ₁ (v_{k+1} − v_k),
//!   exp([[A, B, 0], [0, 0, I], [0, 0, 0]] dt) = [[Φ, Γ₀, dt·Γ₁], …],
//!   ```
//!
//!   and a delayed sample between grid points is the linear interpolation
//!   `w_i(t_k) = (1 − f) z_i[k − j] + f z_i[k − j − 1]` with `τ_i/dt = j + f`. Every delay must be
//!   at least one step (`τ_i ≥ dt`, so `w_{k+1}` only needs samples already computed).
//!   **Error order:** both the hold and the interpolation are exact for linear signals, so for a
//!   solution whose delayed signals are `C²` the global error is `O(dt²)`; a discontinuity of a
//!   delayed signal (a step input, or a zero history against a nonzero `z(0)`, see [`History`])
//!   is smeared over one step and costs `O(dt)` once.
//!
//! The step of [`DelaySim`] does not allocate.

use crate::delay::DelaySs;
use crate::discretize::Discretization;
use crate::domain::TimeDomain;
use crate::error::{LtiError, Result};
use crate::expm::expm;
use crate::ss::Ss;
use faer::Mat;

/// The result of a simulation: sample times and the output and state trajectories.
#[derive(Debug, Clone)]
pub struct SimResult {
    /// Sample times `t_k = k·dt` (s).
    pub t: Vec<f64>,
    /// Outputs, one row per sample (`nt × p`).
    pub y: Mat<f64>,
    /// States, one row per sample (`nt × n`).
    pub x: Mat<f64>,
    /// Names of the output columns.
    pub output_names: Vec<String>,
    /// Names of the state columns.
    pub state_names: Vec<String>,
}

fn check_step(dt: f64) -> Result<()> {
    if dt.is_finite() && dt > 0.0 {
        Ok(())
    } else {
        Err(LtiError::InvalidArgument {
            name: "dt".into(),
            reason: format!("the time step must be positive and finite, got {dt}"),
        })
    }
}

fn check_sizes(u: &Mat<f64>, m: usize, x0: &[f64], n: usize) -> Result<()> {
    if u.ncols() != m {
        return Err(LtiError::Dimension {
            what: "columns of the input sequence u (one per input)".into(),
            expected: m,
            got: u.ncols(),
        });
    }
    if x0.len() != n {
        return Err(LtiError::Dimension {
            what: "initial state x0".into(),
            expected: n,
            got: x0.len(),
        });
    }
    for j in 0..u.ncols() {
        for i in 0..u.nrows() {
            if !u[(i, j)].is_finite() {
                return Err(LtiError::NonFinite {
                    what: format!("input sequence u at sample {i}, input {j}"),
                });
            }
        }
    }
    if x0.iter().any(|v| !v.is_finite()) {
        return Err(LtiError::NonFinite {
            what: "initial state x0".into(),
        });
    }
    Ok(())
}

/// Simulate `sys` for the input samples `u` (one row per sample `t_k = k·dt`, one column per
/// input) from the initial state `x0`: `x_{k+1} = Φ x_k + Γ u_k`, `y_k = C x_k + D u_k`.
///
/// Continuous systems use the exact zero-order-hold discretisation at step `dt` (exact when the
/// input is constant between samples); a sampled system must have period `dt` (within `10⁻⁹`
/// relative).
pub fn lsim(sys: &Ss, u: &Mat<f64>, dt: f64, x0: &[f64]) -> Result<SimResult> {
    check_step(dt)?;
    let (n, m, p) = (sys.nstates(), sys.ninputs(), sys.noutputs());
    check_sizes(u, m, x0, n)?;
    let disc = match sys.domain() {
        TimeDomain::Continuous => sys.c2d(dt, Discretization::Zoh)?,
        TimeDomain::Discrete(period) => {
            if (period - dt).abs() > 1e-9 * period {
                return Err(LtiError::InvalidArgument {
                    name: "dt".into(),
                    reason: format!("the system is sampled with period {period} s, got dt = {dt}"),
                });
            }
            sys.clone()
        }
    };
    let nt = u.nrows();
    let (a, b, c, d) = (disc.a(), disc.b(), disc.c(), disc.d());
    let mut xs = Mat::zeros(nt, n);
    let mut ys = Mat::zeros(nt, p);
    let mut x = x0.to_vec();
    let mut xn = vec![0.0; n];
    for k in 0..nt {
        for i in 0..n {
            xs[(k, i)] = x[i];
        }
        for i in 0..p {
            let mut acc = 0.0;
            for j in 0..n {
                acc += c[(i, j)] * x[j];
            }
            for j in 0..m {
                acc += d[(i, j)] * u[(k, j)];
            }
            ys[(k, i)] = acc;
        }
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..n {
                acc += a[(i, j)] * x[j];
            }
            for j in 0..m {
                acc += b[(i, j)] * u[(k, j)];
            }
            xn[i] = acc;
        }
        std::mem::swap(&mut x, &mut xn);
    }
    Ok(SimResult {
        t: (0..nt).map(|k| k as f64 * dt).collect(),
        y: ys,
        x: xs,
        output_names: sys.output_names().to_vec(),
        state_names: sys.state_names().to_vec(),
    })
}

/// The past of the delay lines before `t = 0`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum History {
    /// `z(t) = 0` for `t < 0` (the delayed signals are zero until `t = τ_i`).
    Zero,
    /// `z(t) = z_c` for `t ≤ 0`, with `z_c = C_z x0 + D_zu u_0 + D_zw z_c` (continuous at
    /// `t = 0`; the loop as if it had rested at `x0`): no discontinuity enters the delay lines.
    #[default]
    Constant,
}

/// Allocation-free simulator of a continuous [`DelaySs`] (see the [module docs](self)).
#[derive(Debug, Clone)]
pub struct DelaySim {
    n: usize,
    m: usize,
    p: usize,
    phi: Mat<f64>,
    g0: Mat<f64>,
    g1: Mat<f64>,
    c: Mat<f64>,
    d: Mat<f64>,
    /// Per channel: integer and fractional part of `τ_i / dt`.
    lag: Vec<(usize, f64)>,
    /// Ring buffers of past `z_i` samples (sample `j` at position `j mod len`, `len = ⌊τ_i/dt⌋ + 2`).
    buf: Vec<Vec<f64>>,
    x: Vec<f64>,
    xn: Vec<f64>,
    v: Vec<f64>,
    vn: Vec<f64>,
    out: Vec<f64>,
    dt: f64,
    k: usize,
}

impl DelaySim {
    /// A simulator of `sys` with step `dt` from `x(0) = x0`, with the delay-line past `history`
    /// evaluated at the first input `u0`.
    ///
    /// Errors: [`LtiError::WrongDomain`] for a sampled system (iterate [`DelaySs::to_ss_exact`]
    /// with [`lsim`] instead); [`LtiError::InvalidArgument`] for `dt ≤ 0` or a delay shorter than
    /// `dt`; [`LtiError::Dimension`] for sizes; [`LtiError::Singular`] when the constant history
    /// needs `I − D_zw` inverted and it is singular.
    pub fn new(sys: &DelaySs, dt: f64, x0: &[f64], u0: &[f64], history: History) -> Result<Self> {
        check_step(dt)?;
        if !sys.domain().is_continuous() {
            return Err(LtiError::WrongDomain {
                operation: "delay-line simulation".into(),
                expected: "continuous".into(),
                got: sys.domain(),
            });
        }
        let inner = sys.inner();
        let (n, m, p, k) = (sys.nstates(), sys.ninputs(), sys.noutputs(), sys.ndelays());
        let u0m = Mat::from_fn(1, m, |_, j| u0.get(j).copied().unwrap_or(f64::NAN));
        if u0.len() != m {
            return Err(LtiError::Dimension {
                what: "first input sample u0".into(),
                expected: m,
                got: u0.len(),
            });
        }
        check_sizes(&u0m, m, x0, n)?;
        let mut lag = Vec::with_capacity(k);
        for &tau in sys.delays() {
            if tau < dt * (1.0 - 1e-12) {
                return Err(LtiError::InvalidArgument {
                    name: "dt".into(),
                    reason: format!(
                        "every delay must be at least one step: delay {tau} s < dt = {dt} s"
                    ),
                });
            }
            let q = tau / dt;
            if crate::limits::steps(q, crate::limits::MAX_DELAY_STEPS).is_none() {
                return Err(LtiError::InvalidArgument {
                    name: "delay".into(),
                    reason: crate::limits::steps_message(tau, dt, crate::limits::MAX_DELAY_STEPS),
                });
            }
            let mut j = q.floor();
            let mut f = q - j;
            if f > 1.0 - 1e-9 {
                j += 1.0;
                f = 0.0;
            } else if f < 1e-9 {
                f = 0.0;
            }
            lag.push((j as usize, f));
        }
        // First-order-hold discretisation of the inner system (inputs v = [u; w]).
        let q = m + k;
        let size = n + 2 * q;
        let mut big = Mat::zeros(size, size);
        for j in 0..n {
            for i in 0..n {
                big[(i, j)] = inner.a()[(i, j)] * dt;
            }
        }
        for j in 0..q {
            for i in 0..n {
                big[(i, n + j)] = inner.b()[(i, j)] * dt;
            }
            big[(n + j, n + q + j)] = dt;
        }
        let e = expm(big.as_ref())?;
        let phi = Mat::from_fn(n, n, |i, j| e[(i, j)]);
        let g0 = Mat::from_fn(n, q, |i, j| e[(i, n + j)]);
        let g1 = Mat::from_fn(n, q, |i, j| e[(i, n + q + j)] / dt);
        let c = inner.c().clone();
        let d = inner.d().clone();
        // History value of z.
        let zc: Vec<f64> = match history {
            History::Zero => vec![0.0; k],
            History::Constant => {
                let lhs =
                    Mat::from_fn(k, k, |i, j| f64::from(u8::from(i == j)) - d[(p + i, m + j)]);
                let rhs = Mat::from_fn(k, 1, |i, _| {
                    (0..n).map(|j| c[(p + i, j)] * x0[j]).sum::<f64>()
                        + (0..m).map(|j| d[(p + i, j)] * u0[j]).sum::<f64>()
                });
                let z = crate::linalg::solve(lhs.as_ref(), rhs.as_ref(), "I - D_zw (history)")?;
                (0..k).map(|i| z[(i, 0)]).collect()
            }
        };
        let buf: Vec<Vec<f64>> = lag
            .iter()
            .zip(&zc)
            .map(|(&(j, _), &z)| vec![z; j + 2])
            .collect();
        Ok(DelaySim {
            n,
            m,
            p,
            phi,
            g0,
            g1,
            c,
            d,
            lag,
            buf,
            x: x0.to_vec(),
            xn: vec![0.0; n],
            v: vec![0.0; q],
            vn: vec![0.0; q],
            out: vec![0.0; p + k],
            dt,
            k: 0,
        })
    }

    /// The sample `z_i[j]` (`j` may be negative: the history) from its ring buffer, where
    /// sample `j` lives at position `j mod len`.
    fn sample(&self, i: usize, j: isize) -> f64 {
        let b = &self.buf[i];
        b[j.rem_euclid(b.len() as isize) as usize]
    }

    /// The delayed inputs `w_i(t_at)` into `dst[offset..]`:
    /// `(1 − f) z_i[at − j] + f z_i[at − j − 1]` with `τ_i/dt = j + f`.
    fn delayed(&self, at: isize, offset: usize, dst: &mut [f64]) {
        for (i, &(j, f)) in self.lag.iter().enumerate() {
            let a = self.sample(i, at - j as isize);
            dst[offset + i] = if f == 0.0 {
                a
            } else {
                (1.0 - f) * a + f * self.sample(i, at - j as isize - 1)
            };
        }
    }

    /// Current sample time `t_k` (s).
    pub fn time(&self) -> f64 {
        self.k as f64 * self.dt
    }

    /// Current state `x_k`.
    pub fn state(&self) -> &[f64] {
        &self.x
    }

    /// Advance one step: with `u` = `u_k` and `u_next` = `u_{k+1}` (the first-order hold ramps
    /// between them; pass `u` twice for a held input), write `y_k` into `y` and move to
    /// `x_{k+1}`. Panics (`assert!`) on wrong slice lengths, a broken internal contract.
    #[track_caller]
    pub fn step(&mut self, u: &[f64], u_next: &[f64], y: &mut [f64]) {
        assert!(u.len() == self.m && u_next.len() == self.m && y.len() == self.p);
        let (n, m, p) = (self.n, self.m, self.p);
        let k = self.lag.len();
        let mut v = std::mem::take(&mut self.v);
        let mut vn = std::mem::take(&mut self.vn);
        v[..m].copy_from_slice(u);
        let kk = self.k as isize;
        self.delayed(kk, m, &mut v);
        // Outputs [y; z] = C x + D v.
        for i in 0..p + k {
            let mut acc = 0.0;
            for j in 0..n {
                acc += self.c[(i, j)] * self.x[j];
            }
            for (j, vj) in v.iter().enumerate() {
                acc += self.d[(i, j)] * vj;
            }
            self.out[i] = acc;
        }
        y.copy_from_slice(&self.out[..p]);
        // Push z_k at position k mod len (overwriting z[k − len], no longer needed).
        for i in 0..k {
            let len = self.buf[i].len();
            self.buf[i][self.k % len] = self.out[p + i];
        }
        vn[..m].copy_from_slice(u_next);
        self.delayed(kk + 1, m, &mut vn);
        for i in 0..n {
            let mut acc = 0.0;
            for j in 0..n {
                acc += self.phi[(i, j)] * self.x[j];
            }
            for j in 0..v.len() {
                acc += self.g0[(i, j)] * v[j] + self.g1[(i, j)] * (vn[j] - v[j]);
            }
            self.xn[i] = acc;
        }
        std::mem::swap(&mut self.x, &mut self.xn);
        self.v = v;
        self.vn = vn;
        self.k += 1;
    }
}

impl DelaySs {
    /// Simulate the delay system for the input samples `u` (one row per sample `t_k = k·dt`,
    /// one column per external input) from `x(0) = x0` with the delay-line past `history`
    /// ([`DelaySim`]: first-order hold, linearly interpolated delays, `O(dt²)` for smooth
    /// signals). The input is ramped linearly between samples (held after the last).
    pub fn simulate(
        &self,
        u: &Mat<f64>,
        dt: f64,
        x0: &[f64],
        history: History,
    ) -> Result<SimResult> {
        let (n, m, p) = (self.nstates(), self.ninputs(), self.noutputs());
        check_sizes(u, m, x0, n)?;
        let nt = u.nrows();
        let row = |k: usize| -> Vec<f64> {
            (0..m)
                .map(|j| u[(k.min(nt.saturating_sub(1)), j)])
                .collect()
        };
        let u0 = if nt > 0 { row(0) } else { vec![0.0; m] };
        let mut sim = DelaySim::new(self, dt, x0, &u0, history)?;
        let mut xs = Mat::zeros(nt, n);
        let mut ys = Mat::zeros(nt, p);
        let mut y = vec![0.0; p];
        let mut cur = u0;
        for k in 0..nt {
            let next = row(k + 1);
            for i in 0..n {
                xs[(k, i)] = sim.state()[i];
            }
            sim.step(&cur, &next, &mut y);
            for i in 0..p {
                ys[(k, i)] = y[i];
            }
            cur = next;
        }
        Ok(SimResult {
            t: (0..nt).map(|k| k as f64 * dt).collect(),
            y: ys,
            x: xs,
            output_names: self.output_names().to_vec(),
            state_names: self.inner().state_names().to_vec(),
        })
    }
}
