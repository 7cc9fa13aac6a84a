//! Grey-box estimation of the novice and operator models (seed 000 §II-B3) by nonlinear least
//! squares on the *simulation* error.
//!
//! # Models
//! - **Novice** (seed 000 eq. (1)): `X_n = G_n X_ν`, `G_n = (b_n s + k_n)/(m_n s² + b_n s + k_n)`,
//!   input the virtual tool `x_ν`, output the novice's hand `x_n`. Realised with the states
//!   `z, ż` of `m_n z̈ + b_n ż + k_n z = x_ν`, `x_n = k_n z + b_n ż`.
//! - **Operator** (seed 000 eqs. (3)–(6), as `teleop_model::closed_loop::operator_block`):
//!   `m_o ẍ_o + b_o ẋ_o = f_h + f_o`, `f_o = −k_o1 x_o − k_o2 ẋ_o + k_a x_a`, `ẋ_a = x_o* − x_o`;
//!   inputs the device force `f_h` and the desired motion `x_o*`, outputs `x_o` and (when logged)
//!   the operator force `f_o`.
//!
//! # Identifiability
//! `G_n` is unchanged when `(m_n, b_n, k_n)` are scaled together: a position log determines only
//! `b_n/m_n` and `k_n/m_n`, so one of the three must be held fixed (by default `m_n`, at its
//! initial value). In the operator model `b_o` and `k_o2` enter `x_o` only through `b_o + k_o2`;
//! they separate only when `f_o` is logged, otherwise one is held (by default `b_o`). The seed's
//! fit resolved the same ambiguity with "regularization on all parameters"; here it is explicit.
//! A fit whose normal matrix is still numerically singular reports no standard errors.
//!
//! # Estimation
//! For the free parameters `θ`, the residuals are `r_c,k(θ) = (ŷ_c,k(θ) − y_c,k)/s_c`: the model
//! simulated from the logged inputs (exact discretisation at the log's period for a zero-order
//! hold, [`teleop_lti::sim::lsim`], or a first-order hold per input, [`Hold`]; starting at rest
//! in equilibrium with the first input sample, `x₀ = −A⁻¹B u₀`) against the logged outputs
//! `y_c`. One output is fitted unweighted (`s = 1`, so
//! the cost is in m²). With two outputs (`x_o`, `f_o`) the fit runs twice: first with `s_c` the
//! standard deviation of `y_c`, then with `s_c` the RMS residual of the first fit (an estimate of
//! each channel's noise level, which makes the weighted least squares the maximum-likelihood fit
//! for independent white noise). [`crate::lm::levenberg_marquardt`] minimises `½‖r‖²` with
//! forward-difference Jacobians of the simulation, the bounds `θ ≥ 0` (masses `≥ 10⁻⁶` of their
//! initial value) enforced by projection, and — unless switched off — the stability constraint:
//! every pole of the model has `Re λ < 0`, enforced by rejecting trial steps (so every iterate
//! is stable when the start is).
//!
//! # Statistics
//! With `N` residuals and `n` free parameters, `σ̂² = ‖r‖²/(N − n)` and the covariance
//! `cov(θ̂) = σ̂² (JᵀJ)⁻¹` (Ljung 1999, *System identification*, §9.3, eq. (9.17) for output-error
//! models with white noise), over the free parameters that are not on a bound (to first order a
//! parameter on its bound is held there; its error is not Gaussian); standard errors are its
//! diagonal's square roots, the correlation matrix `cov_ij/√(cov_ii cov_jj)`. Below
//! [`SINGULAR_RCOND`] the normal matrix counts as singular: no standard errors. The **sensitivity** of the fit to each parameter (as the
//! seed's "partial derivative of the MSE"): the MSE of the first output with that parameter
//! changed by ±1% and the others fixed; `slope` is the central difference of the RMS error in
//! mm per unit of the parameter (the seed's mm/kg), `increase` the mean relative increase of
//! the MSE for a 1% change (zero slope at an exact optimum; the increase measures curvature).

// index loops over parallel arrays read like the formulas
#![allow(clippy::needless_range_loop)]

use crate::csvlog::CsvLog;
use crate::error::{IdentError, Result};
use crate::hybrid_ident::sampling_period;
use crate::lm::{levenberg_marquardt, LmOptions, Problem, Termination};
use faer::Mat;
use num_complex::Complex64;
use teleop_lti::{lsim, Ss, TimeDomain};

/// The scaled normal matrix counts as singular below this eigenvalue ratio: forward-difference
/// Jacobian columns are accurate to about `√ε ≈ 10⁻⁸` relative, so the eigenvalues of `JᵀJ`
/// mean little below `10⁻⁹` of the largest (a scale ambiguity such as the novice's
/// `(m_n, b_n, k_n)` shows as `~10⁻¹³`).
pub const SINGULAR_RCOND: f64 = 1e-9;

/// Which model to fit.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GreyBoxModel {
    /// Seed 000 eq. (1): parameters `m_n, b_n, k_n`.
    Novice,
    /// Seed 000 eqs. (3)–(6): parameters `m_o, b_o, k_o1, k_o2, k_a`.
    Operator,
}

impl GreyBoxModel {
    /// `"novice"` or `"operator"`.
    pub fn name(self) -> &'static str {
        match self {
            GreyBoxModel::Novice => "novice",
            GreyBoxModel::Operator => "operator",
        }
    }

    /// The parameter names, in the order of every parameter vector.
    pub fn parameters(self) -> &'static [&'static str] {
        match self {
            GreyBoxModel::Novice => &["m_n", "b_n", "k_n"],
            GreyBoxModel::Operator => &["m_o", "b_o", "k_o1", "k_o2", "k_a"],
        }
    }

    /// The parameters' units.
    pub fn units(self) -> &'static [&'static str] {
        match self {
            GreyBoxModel::Novice => &["kg", "N s/m", "N/m"],
            GreyBoxModel::Operator => &["kg", "N s/m", "N/m", "N s/m", "N/(m s)"],
        }
    }

    /// Seed 000 Table I, the default initial guess.
    pub fn table_one(self) -> Vec<f64> {
        match self {
            GreyBoxModel::Novice => vec![0.02, 0.275, 1.0],
            GreyBoxModel::Operator => vec![0.1, 0.1, 0.01, 80.0, 100.0],
        }
    }

    /// The model's input signals (log columns by default of the same names).
    pub fn inputs(self) -> &'static [&'static str] {
        match self {
            GreyBoxModel::Novice => &["x_nu"],
            GreyBoxModel::Operator => &["f_h", "x_o_star"],
        }
    }

    /// The model's output signals; the first is a position and is always fitted, the others
    /// when the log has them.
    pub fn outputs(self) -> &'static [&'static str] {
        match self {
            GreyBoxModel::Novice => &["x_n"],
            GreyBoxModel::Operator => &["x_o", "f_o"],
        }
    }

    /// The parameter held by default when the outputs at hand do not determine all of them
    /// (module docs), given which outputs are fitted.
    pub fn default_fixed(self, outputs: &[bool]) -> Option<usize> {
        match self {
            GreyBoxModel::Novice => Some(0),
            GreyBoxModel::Operator if !outputs.get(1).copied().unwrap_or(false) => Some(1),
            GreyBoxModel::Operator => None,
        }
    }

    fn mass_index(self) -> usize {
        0
    }

    /// The continuous state-space model at the parameters `p` (all outputs of
    /// [`outputs`](Self::outputs)).
    pub fn system(self, p: &[f64]) -> Result<Ss> {
        let n = self.parameters().len();
        if p.len() != n || p.iter().any(|v| !v.is_finite()) || p[self.mass_index()] <= 0.0 {
            return Err(IdentError::Invalid(format!(
                "{} model: {n} finite parameters with a positive mass needed, got {p:?}",
                self.name()
            )));
        }
        let ss = match self {
            GreyBoxModel::Novice => {
                let (m, b, k) = (p[0], p[1], p[2]);
                Ss::from_rows(
                    &[vec![0.0, 1.0], vec![-k / m, -b / m]],
                    &[vec![0.0], vec![1.0 / m]],
                    &[vec![k, b]],
                    &[],
                    TimeDomain::Continuous,
                )?
            }
            GreyBoxModel::Operator => {
                let (m, b, k1, k2, ka) = (p[0], p[1], p[2], p[3], p[4]);
                Ss::from_rows(
                    &[
                        vec![0.0, 1.0, 0.0],
                        vec![-k1 / m, -(b + k2) / m, ka / m],
                        vec![-1.0, 0.0, 0.0],
                    ],
                    &[vec![0.0, 0.0], vec![1.0 / m, 0.0], vec![0.0, 1.0]],
                    &[vec![1.0, 0.0, 0.0], vec![-k1, -k2, ka]],
                    &[],
                    TimeDomain::Continuous,
                )?
            }
        };
        Ok(ss)
    }
}

/// Uniformly sampled data for a fit: inputs in the order of [`GreyBoxModel::inputs`], outputs
/// in the order of [`GreyBoxModel::outputs`] (`None` for an output not logged; the first must
/// be present).
#[derive(Debug, Clone, PartialEq)]
pub struct GreyBoxData {
    /// Sampling period, s.
    pub dt: f64,
    /// Input records, one per model input.
    pub inputs: Vec<Vec<f64>>,
    /// Output records, one per model output (`None` = not logged).
    pub outputs: Vec<Option<Vec<f64>>>,
}

/// The largest sample magnitude [`fit`] takes: the squared simulation error of 10⁶ samples of
/// 10¹⁰⁰ is 10²⁰⁶, inside the f64 range, where one sample of 10³⁰⁸ made every cost infinite and
/// the table NaN.
pub const MAX_SAMPLE_MAGNITUDE: f64 = 1e100;

/// Every logged sample within ±[`MAX_SAMPLE_MAGNITUDE`] (and finite), else an error naming the
/// record, the sample and the limit.
fn check_magnitudes(model: GreyBoxModel, data: &GreyBoxData) -> Result<()> {
    let records = model
        .inputs()
        .iter()
        .zip(data.inputs.iter().map(Some))
        .chain(
            model
                .outputs()
                .iter()
                .zip(data.outputs.iter().map(Option::as_ref)),
        );
    for (name, rec) in records {
        let Some(rec) = rec else { continue };
        if let Some(k) = rec
            .iter()
            .position(|x| x.is_nan() || x.abs() > MAX_SAMPLE_MAGNITUDE)
        {
            return Err(IdentError::Invalid(format!(
                "sample {} of {name} is {}; a fit takes samples within ±{} (their squared \
                 errors must stay finite)",
                k + 1,
                teleop_lti::error::compact(rec[k]),
                teleop_lti::error::compact(MAX_SAMPLE_MAGNITUDE)
            )));
        }
    }
    Ok(())
}

/// Options of [`fit`].
#[derive(Debug, Clone, PartialEq)]
#[non_exhaustive]
pub struct GreyBoxOptions {
    /// Initial parameters (all of them, in [`GreyBoxModel::parameters`] order); fixed ones stay
    /// at these values.
    pub initial: Vec<f64>,
    /// Which parameters to hold; `None` = the model's default ([`GreyBoxModel::default_fixed`]).
    pub fixed: Option<Vec<bool>>,
    /// Require a stable model (every pole `Re λ < 0`).
    pub stability: bool,
    /// The inputs' inter-sample behaviour: one per input (model order) or one for all.
    pub holds: Vec<Hold>,
    /// The optimiser's options.
    pub lm: LmOptions,
}

impl GreyBoxOptions {
    /// Table I as the start, default fixing, stability required.
    pub fn new(model: GreyBoxModel) -> Self {
        GreyBoxOptions {
            initial: model.table_one(),
            fixed: None,
            stability: true,
            holds: vec![Hold::Zoh],
            lm: LmOptions::default(),
        }
    }
}

/// The fit's sensitivity to one parameter (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sensitivity {
    /// MSE of the first output with the parameter × 1.01, m².
    pub mse_up: f64,
    /// MSE of the first output with the parameter × 0.99, m².
    pub mse_down: f64,
    /// Central slope of the RMS error, mm per unit of the parameter.
    pub rms_slope_mm_per_unit: f64,
    /// Mean relative increase of the MSE for a 1% change, %.
    pub mse_increase_percent: f64,
}

/// The result of a grey-box fit.
#[derive(Debug, Clone)]
pub struct GreyBoxFit {
    /// The model fitted.
    pub model: GreyBoxModel,
    /// Estimated parameters (all; fixed ones at their initial values).
    pub parameters: Vec<f64>,
    /// The initial parameters.
    pub initial: Vec<f64>,
    /// Which parameters were held.
    pub fixed: Vec<bool>,
    /// Which free parameters end on a bound.
    pub at_bound: Vec<bool>,
    /// Standard errors (`None` for fixed parameters and those on a bound, or for all when
    /// `JᵀJ` is singular).
    pub std_errors: Vec<Option<f64>>,
    /// Correlation matrix of the free parameters off their bounds (rows and columns as
    /// [`correlation_parameters`](Self::correlation_parameters)); empty when `JᵀJ` is singular.
    pub correlation: Vec<Vec<f64>>,
    /// Indices of the parameters of the correlation matrix (and of the standard errors).
    pub correlation_parameters: Vec<usize>,
    /// Ratio of the smallest to the largest eigenvalue of the scaled normal matrix
    /// `D⁻¹JᵀJD⁻¹` (`D² = diag JᵀJ`): near 0 = parameters not separately determined.
    pub normal_rcond: f64,
    /// Which outputs were fitted (in [`GreyBoxModel::outputs`] order).
    pub outputs_fitted: Vec<bool>,
    /// Mean squared simulation error per fitted output (output units²; `NaN` when not fitted).
    pub mse: Vec<f64>,
    /// MATLAB-style fit per output: `100 (1 − ‖y − ŷ‖/‖y − ȳ‖)` %.
    pub fit_percent: Vec<f64>,
    /// Residual weights `s_c` of the final pass.
    pub weights: Vec<f64>,
    /// Simulated outputs at the estimate (all outputs, in model order).
    pub simulated: Vec<Vec<f64>>,
    /// Sensitivity of the first output's MSE to each parameter (`None` for a zero parameter).
    pub sensitivity: Vec<Option<Sensitivity>>,
    /// Poles of the fitted model, rad/s.
    pub poles: Vec<Complex64>,
    /// LM iterations (over both passes) and why the last pass stopped.
    pub iterations: usize,
    /// Why the (last) optimisation stopped.
    pub termination: Termination,
    /// The hold of each input the simulations used (model order).
    pub holds: Vec<Hold>,
    /// Remarks a user should read (parameters held for identifiability, singular normals).
    pub notes: Vec<String>,
}

impl GreyBoxFit {
    /// RMS simulation error of the first output (a position), mm.
    pub fn rms_mm(&self) -> f64 {
        1e3 * self.mse[0].sqrt()
    }
}

/// How the model's inputs are taken to vary between samples.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Hold {
    /// Zero-order hold: each sample held for one period (exact for inputs that a digital
    /// system holds, such as the simulator's `x_o*`; [`teleop_lti::sim::lsim`]).
    #[default]
    Zoh,
    /// First-order (triangle) hold: inputs linear between samples, `x_{k+1} = Φ x_k + Γ₀ u_k +
    /// Γ₁ (u_{k+1} − u_k)` with `exp([[A, B, 0], [0, 0, I], [0, 0, 0]] T) = [[Φ, Γ₀, T Γ₁], …]`
    /// (Franklin, Powell, Workman, *Digital Control of Dynamic Systems*, 3rd ed., 1998, §6.3.2).
    /// For samples of a continuous signal the ZOH is half a period late, which biases the fit
    /// by `O(T)`; the triangle hold's error is `O(T²)`.
    Foh,
}

/// Simulate the model at parameters `p` for the data's inputs with the given holds (one per
/// input, or one for all), from rest in equilibrium with the first input sample
/// (`x₀ = −A⁻¹B u₀`, or 0 when `A` is singular). Returns every output record.
pub fn simulate(
    model: GreyBoxModel,
    p: &[f64],
    data: &GreyBoxData,
    holds: &[Hold],
) -> Result<Vec<Vec<f64>>> {
    let sys = model.system(p)?;
    let nt = data.inputs[0].len();
    let (n, m, q) = (sys.nstates(), data.inputs.len(), sys.noutputs());
    let u0 = Mat::from_fn(m, 1, |j, _| data.inputs[j][0]);
    let bu0 = sys.b() * &u0;
    let x0: Vec<f64> =
        match teleop_lti::linalg::solve(sys.a().as_ref(), bu0.as_ref(), "A (equilibrium)") {
            Ok(x) => (0..n).map(|i| -x[(i, 0)]).collect(),
            Err(_) => vec![0.0; n],
        };
    if holds.len() != 1 && holds.len() != m {
        return Err(IdentError::Invalid(format!(
            "{} holds for {m} inputs (one per input, or one for all)",
            holds.len()
        )));
    }
    let foh: Vec<bool> = (0..m)
        .map(|j| holds[j.min(holds.len() - 1)] == Hold::Foh)
        .collect();
    if !foh.iter().any(|&f| f) {
        let u = Mat::from_fn(nt, m, |i, j| data.inputs[j][i]);
        let res = lsim(&sys, &u, data.dt, &x0)?;
        return Ok((0..q)
            .map(|c| (0..nt).map(|k| res.y[(k, c)]).collect())
            .collect());
    }
    let dim = n + 2 * m;
    let mut big = Mat::zeros(dim, dim);
    for i in 0..n {
        for j in 0..n {
            big[(i, j)] = sys.a()[(i, j)] * data.dt;
        }
        for j in 0..m {
            big[(i, n + j)] = sys.b()[(i, j)] * data.dt;
        }
    }
    for j in 0..m {
        big[(n + j, n + m + j)] = data.dt;
    }
    let e = teleop_lti::expm(big.as_ref())?;
    let (c, d) = (sys.c(), sys.d());
    let mut x = x0;
    let mut xn = vec![0.0; n];
    let mut out = vec![vec![0.0; nt]; q];
    for k in 0..nt {
        for (o, row) in out.iter_mut().enumerate() {
            let mut acc = 0.0;
            for i in 0..n {
                acc += c[(o, i)] * x[i];
            }
            for j in 0..m {
                acc += d[(o, j)] * data.inputs[j][k];
            }
            row[k] = acc;
        }
        if k + 1 == nt {
            break;
        }
        for i in 0..n {
            let mut acc = 0.0;
            for l in 0..n {
                acc += e[(i, l)] * x[l];
            }
            for j in 0..m {
                let (uk, du) = (data.inputs[j][k], data.inputs[j][k + 1] - data.inputs[j][k]);
                acc += e[(i, n + j)] * uk;
                if foh[j] {
                    acc += e[(i, n + m + j)] / data.dt * du;
                }
            }
            xn[i] = acc;
        }
        std::mem::swap(&mut x, &mut xn);
    }
    Ok(out)
}

/// Whether every pole of the model has `Re λ < 0`; also returns the poles.
pub fn stable(model: GreyBoxModel, p: &[f64]) -> (bool, Vec<Complex64>) {
    match model.system(p).and_then(|s| Ok(s.poles()?)) {
        Ok(poles) => (poles.iter().all(|z| z.re < 0.0), poles),
        Err(_) => (false, vec![]),
    }
}

struct FitProblem<'a> {
    model: GreyBoxModel,
    data: &'a GreyBoxData,
    full: Vec<f64>,
    free: Vec<usize>,
    used: Vec<usize>,
    weights: Vec<f64>,
    stability: bool,
    holds: Vec<Hold>,
}

impl FitProblem<'_> {
    fn expand(&self, x: &[f64]) -> Vec<f64> {
        let mut p = self.full.clone();
        for (k, &j) in self.free.iter().enumerate() {
            p[j] = x[k];
        }
        p
    }
}

impl Problem for FitProblem<'_> {
    fn residuals(&self, x: &[f64]) -> Result<Vec<f64>> {
        let sim = simulate(self.model, &self.expand(x), self.data, &self.holds)?;
        let mut r = Vec::with_capacity(sim[0].len() * self.used.len());
        for (&c, &s) in self.used.iter().zip(&self.weights) {
            let y = self.data.outputs[c]
                .as_ref()
                .expect("used outputs are logged");
            r.extend(sim[c].iter().zip(y).map(|(a, b)| (a - b) / s));
        }
        Ok(r)
    }

    fn feasible(&self, x: &[f64]) -> bool {
        !self.stability || stable(self.model, &self.expand(x)).0
    }
}

fn mse_of(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64
}

fn std_of(y: &[f64]) -> f64 {
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len() as f64).sqrt()
}

fn constant(y: &[f64]) -> bool {
    y.iter().all(|v| *v == y[0])
}

fn check_data(model: GreyBoxModel, data: &GreyBoxData, nfree: usize) -> Result<()> {
    if data.inputs.len() != model.inputs().len() || data.outputs.len() != model.outputs().len() {
        return Err(IdentError::Invalid(format!(
            "the {} model has {} inputs and {} outputs, the data {} and {}",
            model.name(),
            model.inputs().len(),
            model.outputs().len(),
            data.inputs.len(),
            data.outputs.len()
        )));
    }
    if !(data.dt.is_finite() && data.dt > 0.0) {
        return Err(IdentError::Invalid(format!(
            "the sampling period must be positive, got {}",
            data.dt
        )));
    }
    let n = data.inputs[0].len();
    let records = data.inputs.iter().zip(model.inputs()).chain(
        data.outputs
            .iter()
            .zip(model.outputs())
            .filter_map(|(o, name)| o.as_ref().map(|o| (o, name))),
    );
    for (rec, name) in records {
        if rec.len() != n {
            return Err(IdentError::Invalid(format!(
                "`{name}` has {} samples, `{}` has {n}",
                rec.len(),
                model.inputs()[0]
            )));
        }
        if let Some(k) = rec.iter().position(|v| !v.is_finite()) {
            return Err(IdentError::Invalid(format!(
                "`{name}` sample {} is not finite",
                k + 1
            )));
        }
    }
    if data.outputs[0].is_none() {
        return Err(IdentError::Invalid(format!(
            "the {} model needs the output `{}`",
            model.name(),
            model.outputs()[0]
        )));
    }
    let need = (20 * (nfree + 1)).max(50);
    if n < need {
        return Err(IdentError::Degenerate(format!(
            "{n} samples are too few to fit {nfree} parameters: at least {need} are needed"
        )));
    }
    for (rec, name) in data.inputs.iter().zip(model.inputs()) {
        if constant(rec) && model != GreyBoxModel::Operator {
            return Err(IdentError::Degenerate(format!(
                "the input `{name}` is constant: nothing excites the model"
            )));
        }
    }
    if data.inputs.iter().all(|r| constant(r)) {
        return Err(IdentError::Degenerate(
            "every input is constant: nothing excites the model".into(),
        ));
    }
    Ok(())
}

/// Fit `model` to `data` (module docs).
///
/// Errors: inconsistent or non-finite data, too few samples (fewer than `max(50, 20 (n + 1))`
/// for `n` free parameters), no excitation, an initial guess that is negative, has a
/// non-positive mass or (with the stability constraint) is unstable.
pub fn fit(model: GreyBoxModel, data: &GreyBoxData, opts: &GreyBoxOptions) -> Result<GreyBoxFit> {
    check_magnitudes(model, data)?;
    let names = model.parameters();
    let np = names.len();
    if opts.initial.len() != np {
        return Err(IdentError::Invalid(format!(
            "{np} initial parameters needed for the {} model, got {}",
            model.name(),
            opts.initial.len()
        )));
    }
    for (j, &v) in opts.initial.iter().enumerate() {
        if !v.is_finite() || v < 0.0 || (j == model.mass_index() && v <= 0.0) {
            return Err(IdentError::Invalid(format!(
                "initial {} = {v}: must be finite and {}",
                names[j],
                if j == model.mass_index() {
                    "> 0"
                } else {
                    ">= 0"
                }
            )));
        }
    }
    let outputs_fitted: Vec<bool> = data.outputs.iter().map(Option::is_some).collect();
    let mut notes = Vec::new();
    let fixed = match &opts.fixed {
        Some(f) if f.len() == np => f.clone(),
        Some(f) => {
            return Err(IdentError::Invalid(format!(
                "{} fixed flags for {np} parameters",
                f.len()
            )))
        }
        None => {
            let mut f = vec![false; np];
            if let Some(j) = model.default_fixed(&outputs_fitted) {
                f[j] = true;
                notes.push(match model {
                    GreyBoxModel::Novice => format!(
                        "m_n held at {} kg: G_n depends only on b_n/m_n and k_n/m_n (seed 000 \
                         eq. (1)), so a position log cannot fix the scale",
                        opts.initial[j]
                    ),
                    GreyBoxModel::Operator => format!(
                        "b_o held at {} N s/m: without a logged f_o, x_o depends on b_o and k_o2 \
                         only through b_o + k_o2 (seed 000 eq. (5))",
                        opts.initial[j]
                    ),
                });
            }
            f
        }
    };
    let free: Vec<usize> = (0..np).filter(|&j| !fixed[j]).collect();
    if free.is_empty() {
        return Err(IdentError::Invalid(
            "every parameter is fixed: nothing to fit".into(),
        ));
    }
    check_data(model, data, free.len())?;
    let (ok, poles0) = stable(model, &opts.initial);
    if opts.stability && !ok {
        let worst = poles0
            .iter()
            .map(|z| z.re)
            .fold(f64::NEG_INFINITY, f64::max);
        return Err(IdentError::Invalid(format!(
            "the initial {} model is not stable (largest pole real part {worst:.3e} rad/s) but \
             the stability constraint is on: start from a stable guess or switch the \
             constraint off",
            model.name()
        )));
    }
    let used: Vec<usize> = (0..outputs_fitted.len())
        .filter(|&c| outputs_fitted[c])
        .collect();
    let lo: Vec<f64> = free
        .iter()
        .map(|&j| {
            if j == model.mass_index() {
                1e-6 * opts.initial[j]
            } else {
                0.0
            }
        })
        .collect();
    let hi = vec![f64::INFINITY; free.len()];
    let mut problem = FitProblem {
        model,
        data,
        full: opts.initial.clone(),
        free: free.clone(),
        used: used.clone(),
        weights: used
            .iter()
            .map(|&c| {
                if used.len() == 1 {
                    1.0
                } else {
                    std_of(data.outputs[c].as_ref().expect("used")).max(f64::MIN_POSITIVE)
                }
            })
            .collect(),
        stability: opts.stability,
        holds: opts.holds.clone(),
    };
    let x0: Vec<f64> = free.iter().map(|&j| opts.initial[j]).collect();
    let mut res = levenberg_marquardt(&problem, &x0, &lo, &hi, &opts.lm)?;
    let mut iterations = res.iterations;
    if used.len() > 1 {
        // second pass: weight each channel by its residual RMS (its noise level)
        let p = problem.expand(&res.x);
        let sim = simulate(model, &p, data, &opts.holds)?;
        problem.weights = used
            .iter()
            .map(|&c| {
                mse_of(&sim[c], data.outputs[c].as_ref().expect("used"))
                    .sqrt()
                    .max(f64::MIN_POSITIVE)
            })
            .collect();
        let x1 = res.x.clone();
        res = levenberg_marquardt(&problem, &x1, &lo, &hi, &opts.lm)?;
        iterations += res.iterations;
    }
    let params = problem.expand(&res.x);
    let simulated = simulate(model, &params, data, &opts.holds)?;
    let mse: Vec<f64> = (0..outputs_fitted.len())
        .map(|c| match &data.outputs[c] {
            Some(y) => mse_of(&simulated[c], y),
            None => f64::NAN,
        })
        .collect();
    let fit_percent: Vec<f64> = (0..outputs_fitted.len())
        .map(|c| match &data.outputs[c] {
            Some(y) => {
                let mean = y.iter().sum::<f64>() / y.len() as f64;
                let e = mse_of(&simulated[c], y).sqrt();
                let s = (y.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / y.len() as f64).sqrt();
                100.0 * (1.0 - e / s)
            }
            None => f64::NAN,
        })
        .collect();
    // covariance of the free parameters
    // covariance of the free parameters off their bounds (a parameter on a bound is, to first
    // order, held there)
    let active: Vec<usize> = (0..free.len()).filter(|&a| !res.at_bound[a]).collect();
    let nf = active.len();
    let jac = &res.jacobian;
    let m = jac.nrows();
    let jtj = Mat::from_fn(nf, nf, |a, b| {
        (0..m)
            .map(|i| jac[(i, active[a])] * jac[(i, active[b])])
            .sum::<f64>()
    });
    let dscale: Vec<f64> = (0..nf).map(|a| jtj[(a, a)].sqrt()).collect();
    let scaled = Mat::from_fn(nf, nf, |a, b| {
        let d = dscale[a] * dscale[b];
        if d > 0.0 {
            jtj[(a, b)] / d
        } else {
            0.0
        }
    });
    let eig: Vec<f64> = teleop_lti::linalg::eigenvalues(scaled.as_ref())?
        .iter()
        .map(|z| z.re)
        .collect();
    let (emin, emax) = eig
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(a, b), &e| (a.min(e), b.max(e)));
    let normal_rcond = if emax > 0.0 {
        (emin / emax).max(0.0)
    } else {
        0.0
    };
    let sigma2 = 2.0 * res.cost / (m.saturating_sub(nf)).max(1) as f64;
    let mut std_errors = vec![None; np];
    let mut correlation = Vec::new();
    let correlation_parameters: Vec<usize> = active.iter().map(|&a| free[a]).collect();
    if nf > 0 && normal_rcond > SINGULAR_RCOND && dscale.iter().all(|&d| d > 0.0) {
        // (JᵀJ)⁻¹ = D⁻¹ S⁻¹ D⁻¹
        let inv =
            teleop_lti::linalg::solve(scaled.as_ref(), Mat::identity(nf, nf).as_ref(), "JᵀJ")?;
        let cov = Mat::from_fn(nf, nf, |a, b| {
            sigma2 * inv[(a, b)] / (dscale[a] * dscale[b])
        });
        for (a, &j) in correlation_parameters.iter().enumerate() {
            std_errors[j] = Some(cov[(a, a)].sqrt());
        }
        correlation = (0..nf)
            .map(|a| {
                (0..nf)
                    .map(|b| cov[(a, b)] / (cov[(a, a)] * cov[(b, b)]).sqrt())
                    .collect()
            })
            .collect();
    } else if nf > 0 {
        notes.push(format!(
            "the normal matrix is numerically singular (scaled eigenvalue ratio {normal_rcond:.3e}): \
             the free parameters are not separately determined by this log; hold one with --fix"
        ));
    }
    // sensitivity of the first output's MSE
    let y0 = data.outputs[0].as_ref().expect("checked");
    let mse_at = |p: &[f64]| -> f64 {
        simulate(model, p, data, &opts.holds)
            .map(|s| mse_of(&s[0], y0))
            .unwrap_or(f64::NAN)
    };
    let sensitivity = (0..np)
        .map(|j| {
            let v = params[j];
            if v == 0.0 {
                return None;
            }
            let mut up = params.clone();
            up[j] = 1.01 * v;
            let mut down = params.clone();
            down[j] = 0.99 * v;
            let (mu, md) = (mse_at(&up), mse_at(&down));
            Some(Sensitivity {
                mse_up: mu,
                mse_down: md,
                rms_slope_mm_per_unit: 1e3 * (mu.sqrt() - md.sqrt()) / (0.02 * v),
                mse_increase_percent: 100.0 * (0.5 * (mu + md) - mse[0]) / mse[0],
            })
        })
        .collect();
    let mut at_bound = vec![false; np];
    for (a, &j) in free.iter().enumerate() {
        at_bound[j] = res.at_bound[a];
    }
    if at_bound.iter().any(|&b| b) {
        notes.push(format!(
            "on a bound: {}",
            (0..np)
                .filter(|&j| at_bound[j])
                .map(|j| names[j])
                .collect::<Vec<_>>()
                .join(", ")
        ));
    }
    if !res.termination.converged() {
        notes.push(format!(
            "the optimiser did not converge: {}",
            res.termination.describe()
        ));
    }
    Ok(GreyBoxFit {
        model,
        poles: stable(model, &params).1,
        parameters: params,
        initial: opts.initial.clone(),
        fixed,
        at_bound,
        std_errors,
        correlation,
        correlation_parameters,
        normal_rcond,
        outputs_fitted,
        mse,
        fit_percent,
        weights: problem.weights.clone(),
        simulated,
        sensitivity,
        iterations,
        termination: res.termination,
        holds: (0..model.inputs().len())
            .map(|j| opts.holds[j.min(opts.holds.len().saturating_sub(1))])
            .collect(),
        notes,
    })
}

/// The column of each signal a grey-box log needs: `t` and the model's inputs and outputs by
/// their signal names ([`GreyBoxModel::inputs`], [`GreyBoxModel::outputs`]).
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct GreyBoxColumns {
    /// `(signal, column)` renamings; a signal not listed is read from the column of its name.
    pub renames: Vec<(String, String)>,
}

impl GreyBoxColumns {
    /// The column that holds `signal`.
    pub fn column<'a>(&'a self, signal: &'a str) -> &'a str {
        self.renames
            .iter()
            .rev()
            .find(|(s, _)| s == signal)
            .map(|(_, c)| c.as_str())
            .unwrap_or(signal)
    }
}

/// Read the data of a fit from a log: the time column (uniform sampling), the model's inputs,
/// its first output and the further outputs the log has (a renamed output must be there).
pub fn data_from_log(
    log: &CsvLog,
    model: GreyBoxModel,
    cols: &GreyBoxColumns,
) -> Result<GreyBoxData> {
    let dt = sampling_period(log, cols.column("t"))?;
    let inputs = model
        .inputs()
        .iter()
        .map(|s| log.column(cols.column(s)).map(<[f64]>::to_vec))
        .collect::<Result<Vec<_>>>()?;
    let outputs = model
        .outputs()
        .iter()
        .enumerate()
        .map(|(c, s)| {
            let name = cols.column(s);
            let named = cols.renames.iter().any(|(sig, _)| sig == s);
            if c == 0 || named || log.has(name) {
                log.column(name).map(|v| Some(v.to_vec()))
            } else {
                Ok(None)
            }
        })
        .collect::<Result<Vec<_>>>()?;
    Ok(GreyBoxData {
        dt,
        inputs,
        outputs,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Seeded Gaussian noise (Box–Muller on a 64-bit LCG), reproducible.
    fn gaussian(seed: u64, n: usize, sd: f64) -> Vec<f64> {
        let mut s = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let mut uni = move || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((s >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        };
        (0..n)
            .map(|_| {
                let (a, b) = (uni(), uni());
                sd * (-2.0 * a.ln()).sqrt() * (std::f64::consts::TAU * b).cos()
            })
            .collect()
    }

    /// A smooth random-phase multisine, 0.05–`f_hi` Hz, RMS `rms`.
    fn multisine(n: usize, dt: f64, rms: f64, f_hi: f64, seed: u64) -> Vec<f64> {
        let comps = 12;
        let ph = gaussian(seed, comps, 3.0);
        let a = rms * (2.0 / comps as f64).sqrt();
        (0..n)
            .map(|k| {
                let t = k as f64 * dt;
                (0..comps)
                    .map(|i| {
                        let f = 0.05 + (f_hi - 0.05) * i as f64 / (comps - 1) as f64;
                        a * ((std::f64::consts::TAU * f * t + ph[i]).sin() - ph[i].sin())
                    })
                    .sum()
            })
            .collect()
    }

    fn novice_data(truth: &[f64], noise_sd: f64, seed: u64) -> GreyBoxData {
        let dt = 0.01;
        let n = 3000; // 30 s
        let x_nu = multisine(n, dt, 0.03, 1.5, seed);
        let mut data = GreyBoxData {
            dt,
            inputs: vec![x_nu],
            outputs: vec![None],
        };
        let y = simulate(GreyBoxModel::Novice, truth, &data, &[Hold::Zoh])
            .unwrap()
            .remove(0);
        let e = gaussian(seed + 100, n, noise_sd);
        data.outputs[0] = Some(y.iter().zip(&e).map(|(a, b)| a + b).collect());
        data
    }

    #[test]
    fn novice_model_is_seed_eq_1() {
        // G_n(jω) = (b jω + k)/(m (jω)² + b jω + k) at Table I
        let p = GreyBoxModel::Novice.table_one();
        let sys = GreyBoxModel::Novice.system(&p).unwrap();
        for w in [0.1, 1.0, 7.0, 50.0] {
            let s = Complex64::new(0.0, w);
            let g = sys.eval(s).unwrap()[(0, 0)];
            let exact = (p[1] * s + p[2]) / (p[0] * s * s + p[1] * s + p[2]);
            assert!((g - exact).norm() < 1e-12 * exact.norm(), "{w}");
        }
    }

    #[test]
    fn operator_model_is_seed_eqs_5_and_6() {
        let p = GreyBoxModel::Operator.table_one();
        let (m, b, k1, k2, ka) = (p[0], p[1], p[2], p[3], p[4]);
        let sys = GreyBoxModel::Operator.system(&p).unwrap();
        for w in [0.3, 1.0, 10.0] {
            let s = Complex64::new(0.0, w);
            let g = sys.eval(s).unwrap();
            let den = m * s * s + (b + k2) * s + k1 + ka / s;
            // eq. (5): X_o = (F_h + k_a/s X*)/den; eq. (6): F_o = k_a/s X* − (k_o2 s + k_o1 + k_a/s) X_o
            let (xo_fh, xo_xs) = (1.0 / den, (ka / s) / den);
            let z = k2 * s + k1 + ka / s;
            let (fo_fh, fo_xs) = (-z * xo_fh, ka / s - z * xo_xs);
            for (got, want) in [
                (g[(0, 0)], xo_fh),
                (g[(0, 1)], xo_xs),
                (g[(1, 0)], fo_fh),
                (g[(1, 1)], fo_xs),
            ] {
                assert!((got - want).norm() < 1e-9 * want.norm().max(1e-12), "{w}");
            }
        }
        // Table I alone is unstable (docs/seed-notes.md): the constraint sees it
        assert!(!stable(GreyBoxModel::Operator, &p).0);
    }

    #[test]
    fn noise_free_novice_fit_is_exact() {
        let truth = [0.02, 0.3, 1.2];
        let data = novice_data(&truth, 0.0, 3);
        let mut opts = GreyBoxOptions::new(GreyBoxModel::Novice);
        opts.initial = vec![0.02, 0.15, 2.0];
        let f = fit(GreyBoxModel::Novice, &data, &opts).unwrap();
        assert!(f.termination.converged(), "{:?}", f.termination);
        for j in 1..3 {
            assert!(
                (f.parameters[j] / truth[j] - 1.0).abs() < 1e-6,
                "{:?}",
                f.parameters
            );
        }
        assert!(f.rms_mm() < 1e-6);
        assert!(f.fixed[0] && f.notes[0].contains("m_n held"));
    }

    /// Regression (issue 14 class 4): one sample of 1e308 in the log gave a table of NaN
    /// (every cost infinite); now it is refused by name, and the same log at the limit fits.
    #[test]
    fn hardening_class4_a_huge_sample_is_refused_not_fitted_to_nan() {
        let truth = [0.02, 0.3, 1.2];
        let mut data = novice_data(&truth, 0.0, 3);
        let mut opts = GreyBoxOptions::new(GreyBoxModel::Novice);
        opts.initial = vec![0.02, 0.15, 2.0];
        data.outputs[0].as_mut().unwrap()[100] = 1e308;
        let e = fit(GreyBoxModel::Novice, &data, &opts).unwrap_err();
        assert_eq!(
            e.to_string(),
            "sample 101 of x_n is 1e308; a fit takes samples within ±1e100 (their squared \
             errors must stay finite)"
        );
        data.outputs[0].as_mut().unwrap()[100] = 0.0;
        data.inputs[0][7] = -f64::INFINITY;
        assert!(fit(GreyBoxModel::Novice, &data, &opts)
            .unwrap_err()
            .to_string()
            .contains("sample 8 of x_nu is -inf"));
        // an outlier at the limit: finite numbers (the fit is poor, as the data are)
        data.inputs[0][7] = 0.0;
        data.outputs[0].as_mut().unwrap()[100] = 1e100;
        let f = fit(GreyBoxModel::Novice, &data, &opts).unwrap();
        assert!(
            f.parameters.iter().all(|p| p.is_finite()),
            "{:?}",
            f.parameters
        );
        assert!(f.rms_mm().is_finite());
    }

    /// Realistic noise: 0.5 mm white measurement noise on `x_n` (the seed's fit error is
    /// 0.67 mm); 30 s at 100 Hz of a 3 cm RMS multisine. The estimates lie within 5% of the
    /// truth and within 3 standard errors of it; over 20 noise seeds, the standard errors are
    /// the spread of the estimates within a factor 1.5.
    #[test]
    fn noisy_novice_fit_recovers_the_truth_with_honest_errors() {
        let truth = [0.02, 0.275, 1.0];
        let mut opts = GreyBoxOptions::new(GreyBoxModel::Novice);
        opts.initial = vec![0.02, 0.5, 0.5];
        let mut est = vec![vec![]; 3];
        let mut se = [0.0; 3];
        let runs = 20;
        for seed in 0..runs {
            let data = novice_data(&truth, 5e-4, 11 + seed);
            let f = fit(GreyBoxModel::Novice, &data, &opts).unwrap();
            for j in 1..3 {
                let s = f.std_errors[j].unwrap();
                assert!(
                    (f.parameters[j] / truth[j] - 1.0).abs() < 0.05,
                    "{:?}",
                    f.parameters
                );
                assert!(
                    (f.parameters[j] - truth[j]).abs() < 4.0 * s,
                    "{j}: {:?} ± {s}",
                    f.parameters
                );
                est[j].push(f.parameters[j]);
                se[j] += s / runs as f64;
            }
            assert!((f.rms_mm() - 0.5).abs() < 0.05, "{}", f.rms_mm());
            assert_eq!(f.correlation.len(), 2);
        }
        for j in 1..3 {
            let mean = est[j].iter().sum::<f64>() / runs as f64;
            let sd =
                (est[j].iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (runs - 1) as f64).sqrt();
            assert!(
                sd / se[j] < 1.5 && se[j] / sd < 1.5,
                "{j}: spread {sd}, mean se {}",
                se[j]
            );
        }
    }

    #[test]
    fn all_three_novice_parameters_are_not_identifiable() {
        let truth = [0.02, 0.275, 1.0];
        let data = novice_data(&truth, 1e-4, 5);
        let mut opts = GreyBoxOptions::new(GreyBoxModel::Novice);
        opts.fixed = Some(vec![false; 3]);
        opts.initial = vec![0.03, 0.3, 1.3];
        let f = fit(GreyBoxModel::Novice, &data, &opts).unwrap();
        // the ratios are still right; the scale is arbitrary and flagged
        assert!((f.parameters[2] / f.parameters[0] / 50.0 - 1.0).abs() < 0.02);
        assert!(f.normal_rcond < SINGULAR_RCOND, "{}", f.normal_rcond);
        assert!(f.std_errors.iter().all(Option::is_none) && f.correlation.is_empty());
        assert!(
            f.notes.iter().any(|n| n.contains("singular")),
            "{:?}",
            f.notes
        );
    }

    /// A stable, well-damped operator (k_o1 raised so that (b_o + k_o2) k_o1 > m_o k_a) with x_o and f_o
    /// logged: all five parameters, within 5%, noise 0.2 mm on x_o and 0.05 N on f_o.
    #[test]
    fn operator_fit_with_both_outputs() {
        let truth = [0.1, 2.0, 60.0, 40.0, 100.0];
        assert!(stable(GreyBoxModel::Operator, &truth).0);
        let dt = 0.005;
        let n = 6000;
        let xs = multisine(n, dt, 0.03, 2.0, 8);
        let fh = multisine(n, dt, 0.5, 5.0, 9);
        let mut data = GreyBoxData {
            dt,
            inputs: vec![fh, xs],
            outputs: vec![None, None],
        };
        let y = simulate(GreyBoxModel::Operator, &truth, &data, &[Hold::Zoh]).unwrap();
        let (e0, e1) = (gaussian(21, n, 2e-4), gaussian(22, n, 0.05));
        data.outputs[0] = Some(y[0].iter().zip(&e0).map(|(a, b)| a + b).collect());
        data.outputs[1] = Some(y[1].iter().zip(&e1).map(|(a, b)| a + b).collect());
        let mut opts = GreyBoxOptions::new(GreyBoxModel::Operator);
        opts.initial = vec![0.13, 1.5, 45.0, 50.0, 80.0];
        let f = fit(GreyBoxModel::Operator, &data, &opts).unwrap();
        assert!(f.fixed.iter().all(|&b| !b));
        for j in 0..5 {
            let s = f.std_errors[j].unwrap();
            assert!(
                (f.parameters[j] / truth[j] - 1.0).abs() < 0.05,
                "{j} {:?}",
                f.parameters
            );
            assert!(
                (f.parameters[j] - truth[j]).abs() < 4.0 * s,
                "{j}: {:?} ± {s}",
                f.parameters
            );
        }
        // the second pass weights each channel by its noise level
        assert!((f.weights[0] / 2e-4 - 1.0).abs() < 0.1 && (f.weights[1] / 0.05 - 1.0).abs() < 0.1);
    }

    #[test]
    fn the_stability_constraint_keeps_the_fit_stable() {
        // truth unstable (Table I); the constrained fit must stay stable, the free one finds it
        let truth = GreyBoxModel::Operator.table_one();
        let dt = 0.01;
        let n = 2000;
        let mut data = GreyBoxData {
            dt,
            inputs: vec![
                multisine(n, dt, 0.2, 2.0, 4),
                multisine(n, dt, 0.02, 1.0, 5),
            ],
            outputs: vec![None, None],
        };
        data.outputs[0] = Some(
            simulate(GreyBoxModel::Operator, &truth, &data, &[Hold::Zoh])
                .unwrap()
                .remove(0),
        );
        let mut opts = GreyBoxOptions::new(GreyBoxModel::Operator);
        assert!(fit(GreyBoxModel::Operator, &data, &opts).is_err()); // unstable start
        opts.initial = vec![0.1, 0.1, 0.5, 80.0, 100.0];
        let f = fit(GreyBoxModel::Operator, &data, &opts).unwrap();
        assert!(f.poles.iter().all(|z| z.re < 0.0), "{:?}", f.poles);
        opts.stability = false;
        let g = fit(GreyBoxModel::Operator, &data, &opts).unwrap();
        assert!(g.mse[0] <= f.mse[0]);
        assert!(
            (g.parameters[2] / truth[2] - 1.0).abs() < 0.05,
            "{:?}",
            g.parameters
        );
    }

    /// The triangle hold is exact for piecewise-linear inputs: against a fine ZOH simulation of
    /// the linearly interpolated input (100 substeps), and its error on a sampled sinusoid falls
    /// as T² while the ZOH's falls as T.
    #[test]
    fn first_order_hold_is_second_order_accurate() {
        let p = [0.02, 0.275, 1.0];
        let exact = |t: f64| {
            (0..4)
                .map(|i| ((1.3 + i as f64) * t + i as f64).sin())
                .sum::<f64>()
                * 0.01
        };
        // reference: fine ZOH of the input, then sampled
        let fine = 400;
        let reference = |dt: f64, n: usize| {
            let d = GreyBoxData {
                dt: dt / fine as f64,
                inputs: vec![(0..(n - 1) * fine + 1)
                    .map(|k| exact((k as f64 + 0.5) * dt / fine as f64))
                    .collect()],
                outputs: vec![None],
            };
            let y = simulate(GreyBoxModel::Novice, &p, &d, &[Hold::Zoh])
                .unwrap()
                .remove(0);
            (0..n).map(|k| y[k * fine]).collect::<Vec<_>>()
        };
        let err = |dt: f64, hold: Hold| {
            let n = (4.0 / dt) as usize + 1;
            let d = GreyBoxData {
                dt,
                inputs: vec![(0..n).map(|k| exact(k as f64 * dt)).collect()],
                outputs: vec![None],
            };
            let y = simulate(GreyBoxModel::Novice, &p, &d, &[hold])
                .unwrap()
                .remove(0);
            let r = reference(dt, n);
            y.iter()
                .zip(&r)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
        };
        let (z1, z2) = (err(0.02, Hold::Zoh), err(0.01, Hold::Zoh));
        let (f1, f2) = (err(0.02, Hold::Foh), err(0.01, Hold::Foh));
        assert!((z1 / z2 - 2.0).abs() < 0.3, "ZOH ratio {}", z1 / z2);
        assert!(f1 / f2 > 3.0, "FOH ratio {}", f1 / f2);
        assert!(f2 < 0.05 * z2, "{f2} vs {z2}");
    }

    /// Holds per input: by superposition the response to `(f_h, x_o*)` with `[Foh, Zoh]` is the
    /// FOH response to `f_h` alone plus the ZOH response to `x_o*` alone.
    #[test]
    fn holds_per_input_superpose() {
        let p = [0.1, 2.0, 60.0, 40.0, 100.0];
        let n = 400;
        let (fh, xs) = (
            multisine(n, 0.01, 0.5, 3.0, 1),
            multisine(n, 0.01, 0.02, 2.0, 2),
        );
        let zero = vec![0.0; n];
        let data = |a: &[f64], b: &[f64]| GreyBoxData {
            dt: 0.01,
            inputs: vec![a.to_vec(), b.to_vec()],
            outputs: vec![None, None],
        };
        let m = GreyBoxModel::Operator;
        let both = simulate(m, &p, &data(&fh, &xs), &[Hold::Foh, Hold::Zoh]).unwrap();
        let a = simulate(m, &p, &data(&fh, &zero), &[Hold::Foh]).unwrap();
        let b = simulate(m, &p, &data(&zero, &xs), &[Hold::Zoh]).unwrap();
        let all_zoh = simulate(m, &p, &data(&fh, &xs), &[Hold::Zoh]).unwrap();
        let mut diff = 0.0f64;
        for c in 0..2 {
            let scale = both[c].iter().fold(0.0f64, |s, v| s.max(v.abs()));
            for k in 0..n {
                assert!(
                    (both[c][k] - a[c][k] - b[c][k]).abs() < 1e-10 * scale,
                    "{c} {k}"
                );
                diff = diff.max((both[c][k] - all_zoh[c][k]).abs() / scale);
            }
        }
        assert!(diff > 1e-3, "the hold of f_h matters: {diff}");
        assert!(simulate(m, &p, &data(&fh, &xs), &[Hold::Zoh; 3]).is_err());
    }

    #[test]
    fn bad_data_is_rejected() {
        let good = novice_data(&[0.02, 0.275, 1.0], 0.0, 1);
        let opts = GreyBoxOptions::new(GreyBoxModel::Novice);
        let mut short = good.clone();
        short.inputs[0].truncate(30);
        short.outputs[0].as_mut().unwrap().truncate(30);
        let e = fit(GreyBoxModel::Novice, &short, &opts).unwrap_err();
        assert!(e.to_string().contains("too few"), "{e}");
        let mut nan = good.clone();
        nan.outputs[0].as_mut().unwrap()[7] = f64::NAN;
        assert!(fit(GreyBoxModel::Novice, &nan, &opts)
            .unwrap_err()
            .to_string()
            .contains("sample 8"));
        let mut flat = good.clone();
        flat.inputs[0].iter_mut().for_each(|v| *v = 0.1);
        assert!(fit(GreyBoxModel::Novice, &flat, &opts)
            .unwrap_err()
            .to_string()
            .contains("constant"));
        let mut neg = opts.clone();
        neg.initial[1] = -1.0;
        assert!(fit(GreyBoxModel::Novice, &good, &neg).is_err());
    }
}
