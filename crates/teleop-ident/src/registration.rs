//! Pose registration: the least-squares rigid (or similarity) transform between two frames from
//! paired poses, and a robust variant that rejects outliers.
//!
//! # The problem (seed 000 §II-F)
//! The headset measures the pose of the haptic-device stylus in its own frame, `ʰT_e`, while the
//! device reports it in its base frame, `ⁿT_e`. Both describe the same pose, so
//! `ʰT_e = ʰT_n ⁿT_e` with the unknown base-in-headset transform `ʰT_n = (R, t)`: each pair gives
//! `p_b = R p_a + t` for the positions and `R_b = R R_a` for the orientations (`a` = the device
//! frame, "from"; `b` = the headset frame, "to"). The paper computes the least-squares `ʰT_n`
//! from several hundred pairs with the Kabsch–Umeyama algorithm.
//!
//! # The joint cost
//! With weights `w_i ≥ 0`, scale `s` (fixed to 1 for a rigid transform) and orientation weight
//! `λ ≥ 0` (m²), minimise over `R ∈ SO(3)`, `t`, `s`:
//!
//! `J = Σ w_i ( |p_b,i − s R p_a,i − t|² + λ ‖R_b,i − R R_a,i‖_F² )`.
//!
//! For fixed `R, s` the optimal `t = μ_b − s R μ_a` (Umeyama 1991, eq. (41)) with the weighted
//! means `μ`; the orientation term does not involve `t`. Substituting, and using
//! `‖R_b − R R_a‖_F² = 6 − 2 tr(Rᵀ R_b R_aᵀ)`, `J` is, up to constants,
//! `s² W σ_a² − 2 W tr(Rᵀ (s M_p + λ M_o))` with the weighted cross-covariance
//! `M_p = Σ w_i (p_b,i − μ_b)(p_a,i − μ_a)ᵀ / W` (Umeyama eq. (38)), the orientation moment
//! `M_o = Σ w_i R_b,i R_a,iᵀ / W` and `σ_a² = Σ w_i |p_a,i − μ_a|² / W` (eq. (36)), `W = Σ w_i`.
//! So `R` maximises `tr(Rᵀ M)` with `M = s M_p + λ M_o`: with the SVD `M = U D Vᵀ`,
//! `R = U S Vᵀ`, `S = diag(1, 1, det(U) det(V))` (Umeyama eqs. (39)–(40), (43)). The correction
//! `S` makes `R` a rotation even when the data (noise, a mirrored sensor) favour a reflection.
//! With `λ = 0` this is Umeyama's solution; with positions absent (`M_p` dropped) it is the
//! chordal L2 mean of the relative rotations `R_b,i R_a,iᵀ` (Hartley, Trumpf, Dai & Li 2013,
//! "Rotation averaging", IJCV 103). For a similarity transform, `s = tr(Rᵀ M_p)/σ_a²` (Umeyama eq.
//! (42)) and `R` depend on each other when `λ > 0`; they are found by alternating the two
//! updates, each of which lowers `J` (one pass is exact when `λ = 0`).
//!
//! The default `λ = σ_a²/3` makes the two families count equally: at a perfect fit the nuclear
//! norm of `s M_p` is `s² σ_a²` and that of `M_o` is 3.
//!
//! # Uniqueness
//! The maximiser of `tr(Rᵀ M)` is unique iff `d_2 + det(U)det(V) d_3 > 0` for the singular values
//! `d_1 ≥ d_2 ≥ d_3` of `M` (Umeyama's rank condition, with the reflection case). Collinear or
//! coincident positions without orientations violate it; the fit then fails with
//! [`IdentError::Degenerate`] when `(d_2 + det(U)det(V) d_3)/d_1 < 1e-9`, the reported
//! `conditioning`.
//!
//! # Robust variant
//! [`register_robust`]: least median of squares (Rousseeuw 1984, "Least median of squares
//! regression", JASA 79) over random minimal sets of three pairs, followed by reweighted least
//! squares (Rousseeuw & Leroy 1987, "Robust regression and outlier detection", ch. 5). The
//! per-pair squared residual is `e_i = |p_b,i − s R p_a,i − t|² + λ ‖R_b,i − R R_a,i‖_F²`. From
//! the best minimal fit the robust scale is `σ̂² = med(e) (1 + 5/(n − 3))² / 2.366` (2.366 is the
//! median of χ²₃: for isotropic Gaussian position noise of standard deviation σ per axis,
//! `e/σ² ~ χ²₃`); pairs with `e_i ≤ 11.34 σ̂²` (the 99% quantile of χ²₃) are inliers. The inliers
//! are refitted by least squares, `σ̂²` is re-estimated as `Σ_inliers e_i / (3 n_in)` and the
//! inlier set updated, until it no longer changes. The breakdown point is 50% of the pairs.

// 3×3 index loops read like the formulas they implement
#![allow(clippy::needless_range_loop)]

use crate::error::{IdentError, Result};
use crate::quaternion::{det, mat_mul, mat_vec, transpose, Mat3, Quaternion, Vec3};

/// The largest position coordinate a registration takes, m: residuals of 10¹⁰⁰ m square to
/// 10²⁰⁰, inside the f64 range (one coordinate of 1e308 made a residual infinite).
pub const MAX_COORDINATE: f64 = 1e100;

/// One pose: a position (m) and optionally an orientation (unit quaternion).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Position, m.
    pub position: Vec3,
    /// Orientation, as a unit quaternion.
    pub orientation: Option<Quaternion>,
}

/// A pair of poses of the same physical pose measured in two frames: `to ≈ T from`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PosePair {
    /// The pose in the source frame `a` (the haptic device, `ⁿT_e` in seed 000 §II-F).
    pub from: Pose,
    /// The pose in the target frame `b` (the headset, `ʰT_e`).
    pub to: Pose,
}

/// Options of [`register`].
#[derive(Debug, Clone, Copy, PartialEq, Default)]
#[non_exhaustive]
pub struct RegistrationOptions {
    /// Estimate a scale too (similarity transform `p_b = s R p_a + t`); default false (rigid).
    pub scale: bool,
    /// The orientation weight `λ` (m²) of the joint cost; `None` (default): `σ_a²/3`. Ignored
    /// when the pairs carry no orientations; 0 fits the rotation to the positions alone.
    pub orientation_weight: Option<f64>,
}

impl RegistrationOptions {
    /// Rigid fit with the default orientation weight.
    pub fn rigid() -> Self {
        Self::default()
    }

    /// Similarity fit (with scale) with the default orientation weight.
    pub fn similarity() -> Self {
        RegistrationOptions {
            scale: true,
            ..Self::default()
        }
    }

    /// The same options with orientation weight `lambda` (m²).
    pub fn with_orientation_weight(mut self, lambda: f64) -> Self {
        self.orientation_weight = Some(lambda);
        self
    }
}

/// Options of [`register_robust`].
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub struct RobustOptions {
    /// Options of the fits.
    pub fit: RegistrationOptions,
    /// Number of random minimal sets tried (default 500: with 30% outliers the chance that none
    /// is outlier-free is 0.657⁵⁰⁰ ≈ 1e-91).
    pub trials: usize,
    /// Seed of the deterministic sampler (default 1).
    pub seed: u64,
}

impl Default for RobustOptions {
    fn default() -> Self {
        RobustOptions {
            fit: RegistrationOptions::default(),
            trials: 500,
            seed: 1,
        }
    }
}

impl RobustOptions {
    /// Robust fitting with these fit options.
    pub fn with_fit(fit: RegistrationOptions) -> Self {
        RobustOptions {
            fit,
            ..Self::default()
        }
    }
}

/// A similarity transform `p ↦ s R p + t` (rigid when `s = 1`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// The rotation `R` (proper: `det R = 1`).
    pub rotation: Mat3,
    /// The translation `t`, m.
    pub translation: Vec3,
    /// The scale `s` (1 for a rigid fit).
    pub scale: f64,
}

impl Transform {
    /// `s R p + t`.
    pub fn apply(&self, p: &Vec3) -> Vec3 {
        let r = mat_vec(&self.rotation, p);
        [0, 1, 2].map(|i| self.scale * r[i] + self.translation[i])
    }

    /// The rotation as a unit quaternion (`w ≥ 0`).
    pub fn quaternion(&self) -> Quaternion {
        Quaternion::from_matrix(&self.rotation)
    }

    /// The 4×4 homogeneous matrix `[[s R, t], [0, 1]]`.
    pub fn homogeneous(&self) -> [[f64; 4]; 4] {
        let mut h = [[0.0; 4]; 4];
        for i in 0..3 {
            for j in 0..3 {
                h[i][j] = self.scale * self.rotation[i][j];
            }
            h[i][3] = self.translation[i];
        }
        h[3][3] = 1.0;
        h
    }
}

/// The misfit of one pair.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Residual {
    /// `|p_b − (s R p_a + t)|`, m.
    pub position: f64,
    /// Angle between `R R_a` and `R_b`, rad (when the pairs carry orientations).
    pub angle: Option<f64>,
}

/// The result of a registration.
#[derive(Debug, Clone, PartialEq)]
pub struct Registration {
    /// The fitted transform.
    pub transform: Transform,
    /// Per-pair residuals, in input order (all pairs, inliers or not).
    pub residuals: Vec<Residual>,
    /// Which pairs the final fit used (all true for [`register`]).
    pub inliers: Vec<bool>,
    /// Root mean square of the inliers' position residuals, m.
    pub rms_position: f64,
    /// Root mean square of the inliers' angle residuals, rad (with orientations).
    pub rms_angle: Option<f64>,
    /// The orientation weight `λ` used, m² (0 without orientations).
    pub orientation_weight: f64,
    /// `(d_2 + det(U)det(V) d_3)/d_1` of the final fit's `M`: near 0 = the rotation is barely
    /// determined (see the module docs).
    pub conditioning: f64,
}

/// Least-squares registration of all pairs (module docs: the joint cost and its solution).
///
/// Errors ([`IdentError::Invalid`] or [`IdentError::Degenerate`]): fewer than 3 pairs, a
/// non-finite value, orientations given for some pairs only, a quaternion that is not of unit
/// norm (|‖q‖ − 1| > 1e-3), a negative or non-finite weight, or a configuration that does not
/// determine the transform (collinear positions without orientations, coincident positions with
/// a scale to fit).
pub fn register(pairs: &[PosePair], opts: &RegistrationOptions) -> Result<Registration> {
    let data = Data::new(pairs, opts)?;
    let weights = vec![1.0; pairs.len()];
    let fit = data.fit(&weights)?;
    Ok(data.report(fit, vec![true; pairs.len()]))
}

/// Robust registration: least median of squares over minimal triples, then reweighted least
/// squares on the inliers (module docs: the thresholds).
///
/// Errors: those of [`register`]; [`IdentError::Degenerate`] if no triple gives a fit.
pub fn register_robust(pairs: &[PosePair], opts: &RobustOptions) -> Result<Registration> {
    let data = Data::new(pairs, &opts.fit)?;
    let n = pairs.len();
    if n == 3 {
        let fit = data.fit(&[1.0; 3])?;
        return Ok(data.report(fit, vec![true; 3]));
    }
    let mut rng = SplitMix64(opts.seed);
    let mut best: Option<(f64, Fit)> = None;
    let mut w = vec![0.0; n];
    let mut e = vec![0.0; n];
    for _ in 0..opts.trials.max(1) {
        let i = rng.below(n);
        let mut j = rng.below(n - 1);
        if j >= i {
            j += 1;
        }
        let mut k = rng.below(n - 2);
        for m in [i.min(j), i.max(j)] {
            if k >= m {
                k += 1;
            }
        }
        w.iter_mut().for_each(|x| *x = 0.0);
        w[i] = 1.0;
        w[j] = 1.0;
        w[k] = 1.0;
        let Ok(fit) = data.fit(&w) else { continue };
        data.squared_residuals(&fit.transform, &mut e);
        let med = median(&mut e.clone());
        if best.as_ref().is_none_or(|(m, _)| med < *m) {
            best = Some((med, fit));
        }
    }
    let (med, fit) = best.ok_or_else(|| {
        IdentError::Degenerate(format!(
            "no minimal set of 3 pairs out of {} gave a fit in {} trials: the positions are \
             (nearly) collinear",
            n, opts.trials
        ))
    })?;
    // a floor for exact data, where the residuals are rounding noise
    let floor = (64.0 * f64::EPSILON * data.spread).powi(2);
    let corr = 1.0 + 5.0 / (n as f64 - 3.0);
    let mut sigma2 = (med * corr * corr / CHI2_3_MEDIAN).max(floor);
    data.squared_residuals(&fit.transform, &mut e);
    let mut inliers: Vec<bool> = e.iter().map(|&x| x <= CHI2_3_Q99 * sigma2).collect();
    let mut fit = fit;
    for round in 0.. {
        let w: Vec<f64> = inliers.iter().map(|&b| if b { 1.0 } else { 0.0 }).collect();
        fit = data.fit(&w)?;
        data.squared_residuals(&fit.transform, &mut e);
        let n_in = inliers.iter().filter(|&&b| b).count() as f64;
        let sum: f64 = e
            .iter()
            .zip(&inliers)
            .filter(|(_, &b)| b)
            .map(|(x, _)| x)
            .sum();
        sigma2 = (sum / (3.0 * n_in)).max(floor);
        let next: Vec<bool> = e.iter().map(|&x| x <= CHI2_3_Q99 * sigma2).collect();
        if next == inliers || next.iter().filter(|&&b| b).count() < 3 || round == 20 {
            break;
        }
        inliers = next;
    }
    Ok(data.report(fit, inliers))
}

/// Median of χ² with 3 degrees of freedom.
const CHI2_3_MEDIAN: f64 = 2.365_973_884_375_338;
/// 99% quantile of χ² with 3 degrees of freedom.
const CHI2_3_Q99: f64 = 11.344_866_730_144_373;

/// Validated pairs: positions, relative-orientation matrices and the weight λ.
struct Data {
    a: Vec<Vec3>,
    b: Vec<Vec3>,
    /// `(R_a, R_b)` per pair, when orientations are given.
    rot: Option<Vec<(Mat3, Mat3)>>,
    lambda: f64,
    scale: bool,
    /// RMS distance of the `a` positions from their mean, m.
    spread: f64,
}

/// One fit: the transform and its conditioning.
struct Fit {
    transform: Transform,
    conditioning: f64,
}

impl Data {
    /// See [`MAX_COORDINATE`].
    fn new(pairs: &[PosePair], opts: &RegistrationOptions) -> Result<Data> {
        let n = pairs.len();
        if n < 3 {
            return Err(IdentError::Invalid(format!(
                "registration needs at least 3 pose pairs, got {n}"
            )));
        }
        let with_q = pairs[0].from.orientation.is_some() && pairs[0].to.orientation.is_some();
        let mut rot = Vec::new();
        for (i, p) in pairs.iter().enumerate() {
            for (side, pose) in [("from", &p.from), ("to", &p.to)] {
                if pose.position.iter().any(|x| !x.is_finite()) {
                    return Err(IdentError::Invalid(format!(
                        "pair {}: {side} position {:?} is not finite",
                        i + 1,
                        pose.position
                    )));
                }
                if let Some(x) = pose.position.iter().find(|x| x.abs() > MAX_COORDINATE) {
                    return Err(IdentError::Invalid(format!(
                        "pair {}: {side} position coordinate {} is beyond ±{} m (the squared \
                         residuals of a fit must stay finite)",
                        i + 1,
                        teleop_lti::error::compact(*x),
                        teleop_lti::error::compact(MAX_COORDINATE)
                    )));
                }
                match (pose.orientation, with_q) {
                    (Some(q), true) => {
                        let norm = q.norm();
                        if !norm.is_finite() || (norm - 1.0).abs() > 1e-3 {
                            return Err(IdentError::Invalid(format!(
                                "pair {}: {side} quaternion has norm {norm}, not 1",
                                i + 1
                            )));
                        }
                    }
                    (None, false) => {}
                    _ => {
                        return Err(IdentError::Invalid(format!(
                            "pair {}: orientations must be given for every pose or for none",
                            i + 1
                        )))
                    }
                }
            }
            if with_q {
                let ra = pairs[i].from.orientation.expect("checked").normalized();
                let rb = pairs[i].to.orientation.expect("checked").normalized();
                rot.push((ra.to_matrix(), rb.to_matrix()));
            }
        }
        let a: Vec<Vec3> = pairs.iter().map(|p| p.from.position).collect();
        let b: Vec<Vec3> = pairs.iter().map(|p| p.to.position).collect();
        let mean = mean(&a, &vec![1.0; n]);
        let var = a.iter().map(|p| dist2(p, &mean)).sum::<f64>() / n as f64;
        let lambda = if with_q {
            match opts.orientation_weight {
                Some(l) if l.is_finite() && l >= 0.0 => l,
                Some(l) => {
                    return Err(IdentError::Invalid(format!(
                        "the orientation weight must be a non-negative number of m², got {l}"
                    )))
                }
                None => var / 3.0,
            }
        } else {
            0.0
        };
        Ok(Data {
            a,
            b,
            rot: with_q.then_some(rot),
            lambda,
            scale: opts.scale,
            spread: var.sqrt(),
        })
    }

    /// The weighted least-squares fit (module docs).
    fn fit(&self, w: &[f64]) -> Result<Fit> {
        let total: f64 = w.iter().sum();
        let mu_a = mean(&self.a, w);
        let mu_b = mean(&self.b, w);
        let mut mp = [[0.0; 3]; 3];
        let mut var_a = 0.0;
        for ((pa, pb), &wi) in self.a.iter().zip(&self.b).zip(w) {
            if wi == 0.0 {
                continue;
            }
            let da = sub(pa, &mu_a);
            let db = sub(pb, &mu_b);
            var_a += wi * dot(&da, &da);
            for r in 0..3 {
                for c in 0..3 {
                    mp[r][c] += wi * db[r] * da[c];
                }
            }
        }
        var_a /= total;
        mp.iter_mut().flatten().for_each(|x| *x /= total);
        let mut mo = [[0.0; 3]; 3];
        if let Some(rot) = &self.rot {
            for ((ra, rb), &wi) in rot.iter().zip(w) {
                if wi == 0.0 {
                    continue;
                }
                let m = mat_mul(rb, &transpose(ra));
                for r in 0..3 {
                    for c in 0..3 {
                        mo[r][c] += wi * m[r][c] / total;
                    }
                }
            }
        }
        if self.scale && var_a <= (1e-12 * self.spread).powi(2) {
            return Err(IdentError::Degenerate(
                "the source positions coincide: the scale is not determined".into(),
            ));
        }
        let mut s = 1.0;
        let mut rotation;
        let mut conditioning;
        let mut iter = 0;
        loop {
            let mut m = [[0.0; 3]; 3];
            for r in 0..3 {
                for c in 0..3 {
                    m[r][c] = s * mp[r][c] + self.lambda * mo[r][c];
                }
            }
            (rotation, conditioning) = polar_rotation(&m)?;
            if conditioning < 1e-9 {
                return Err(IdentError::Degenerate(format!(
                    "the positions are collinear or coincident and no orientations fix the \
                     rotation about their line (conditioning {conditioning:.3e} < 1e-9); add \
                     pairs off the line or give orientations"
                )));
            }
            if !self.scale {
                break;
            }
            let tr: f64 = (0..3)
                .map(|r| (0..3).map(|c| rotation[r][c] * mp[r][c]).sum::<f64>())
                .sum();
            let next = tr / var_a;
            if next <= 0.0 {
                return Err(IdentError::Degenerate(format!(
                    "the best scale is not positive ({next}): the positions do not match"
                )));
            }
            let done = (next - s).abs() <= 1e-15 * next || self.lambda == 0.0 && iter > 0;
            s = next;
            iter += 1;
            if done || iter > 200 {
                break;
            }
        }
        let rma = mat_vec(&rotation, &mu_a);
        let translation = [0, 1, 2].map(|i| mu_b[i] - s * rma[i]);
        Ok(Fit {
            transform: Transform {
                rotation,
                translation,
                scale: s,
            },
            conditioning,
        })
    }

    /// `e_i = |p_b − T p_a|² + λ ‖R_b − R R_a‖_F²`.
    fn squared_residuals(&self, t: &Transform, e: &mut [f64]) {
        for i in 0..self.a.len() {
            let mut x = dist2(&self.b[i], &t.apply(&self.a[i]));
            if let Some(rot) = &self.rot {
                let (ra, rb) = &rot[i];
                let m = mat_mul(&t.rotation, ra);
                let f: f64 = (0..3)
                    .map(|r| (0..3).map(|c| (rb[r][c] - m[r][c]).powi(2)).sum::<f64>())
                    .sum();
                x += self.lambda * f;
            }
            e[i] = x;
        }
    }

    fn report(&self, fit: Fit, inliers: Vec<bool>) -> Registration {
        let t = fit.transform;
        let qr = t.quaternion();
        let residuals: Vec<Residual> = (0..self.a.len())
            .map(|i| Residual {
                position: dist2(&self.b[i], &t.apply(&self.a[i])).sqrt(),
                angle: self.rot.as_ref().map(|rot| {
                    let qa = Quaternion::from_matrix(&rot[i].0);
                    let qb = Quaternion::from_matrix(&rot[i].1);
                    qb.angle_to(&qr.mul(&qa))
                }),
            })
            .collect();
        let n_in = inliers.iter().filter(|&&b| b).count().max(1) as f64;
        let rms = |f: &dyn Fn(&Residual) -> f64| {
            (residuals
                .iter()
                .zip(&inliers)
                .filter(|(_, &b)| b)
                .map(|(r, _)| f(r).powi(2))
                .sum::<f64>()
                / n_in)
                .sqrt()
        };
        let rms_position = rms(&|r| r.position);
        let rms_angle = self.rot.as_ref().map(|_| rms(&|r| r.angle.unwrap_or(0.0)));
        Registration {
            transform: t,
            residuals,
            inliers,
            rms_position,
            rms_angle,
            orientation_weight: self.lambda,
            conditioning: fit.conditioning,
        }
    }
}

/// The rotation `R` maximising `tr(Rᵀ M)` and the conditioning `(d_2 + σ d_3)/d_1`
/// (Umeyama 1991 eqs. (39), (40), (43)).
fn polar_rotation(m: &Mat3) -> Result<(Mat3, f64)> {
    let fm = faer::Mat::<f64>::from_fn(3, 3, |i, j| m[i][j]);
    let svd = fm
        .svd()
        .map_err(|e| IdentError::Degenerate(format!("the SVD did not converge: {e:?}")))?;
    let (u, v, d) = (svd.U(), svd.V(), svd.S().column_vector());
    let u3: Mat3 = [0, 1, 2].map(|i| [0, 1, 2].map(|j| u[(i, j)]));
    let v3: Mat3 = [0, 1, 2].map(|i| [0, 1, 2].map(|j| v[(i, j)]));
    let sign = if det(&u3) * det(&v3) < 0.0 { -1.0 } else { 1.0 };
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = u3[i][0] * v3[j][0] + u3[i][1] * v3[j][1] + sign * u3[i][2] * v3[j][2];
        }
    }
    let d1 = d[0];
    let conditioning = if d1 > 0.0 {
        (d[1] + sign * d[2]) / d1
    } else {
        0.0
    };
    Ok((r, conditioning))
}

fn mean(p: &[Vec3], w: &[f64]) -> Vec3 {
    let total: f64 = w.iter().sum();
    let mut m = [0.0; 3];
    for (x, &wi) in p.iter().zip(w) {
        for k in 0..3 {
            m[k] += wi * x[k];
        }
    }
    m.map(|x| x / total)
}

fn sub(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: &Vec3, b: &Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn dist2(a: &Vec3, b: &Vec3) -> f64 {
    let d = sub(a, b);
    dot(&d, &d)
}

/// The median (partially sorts `x`).
fn median(x: &mut [f64]) -> f64 {
    let n = x.len();
    let mid = n / 2;
    let (_, m, _) = x.select_nth_unstable_by(mid, f64::total_cmp);
    let hi = *m;
    if n % 2 == 1 {
        hi
    } else {
        let lo = x[..mid].iter().copied().fold(f64::NEG_INFINITY, f64::max);
        0.5 * (lo + hi)
    }
}

/// SplitMix64 (Steele, Lea & Flood 2014), a small deterministic generator for the sampler.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `0..n` (n ≥ 1), by rejection-free multiply-shift (bias < n/2⁶⁴).
    fn below(&mut self, n: usize) -> usize {
        ((u128::from(self.next()) * n as u128) >> 64) as usize
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_odd_even() {
        assert_eq!(median(&mut [3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median(&mut [4.0, 1.0, 3.0, 2.0]), 2.5);
    }

    #[test]
    fn sampler_is_in_range() {
        let mut r = SplitMix64(7);
        let mut seen = [false; 5];
        for _ in 0..200 {
            seen[r.below(5)] = true;
        }
        assert!(seen.iter().all(|&b| b));
    }
}
