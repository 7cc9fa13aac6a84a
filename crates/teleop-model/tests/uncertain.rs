//! The LFT of the uncertain scenario loops against rebuilding the model, and the robust
//! stability margins against exhaustive search of the parameter box (issue 5, Must show).

use faer::Mat;
use teleop_lti::{Complex64, DelaySs};
use teleop_model::analysis::scenario_closed_loop;
use teleop_model::scenario::{log_grid, Scenario};
use teleop_model::uncertain::{nominal_block, perturbed, scenario_robstab, uncertain_loop};
use teleop_model::uncertainty::{nominal_value, parameters};
use teleop_robust::uncertain::close_real;
use teleop_robust::{RobStabOptions, UncertainReal};

fn example(name: &str) -> Scenario {
    let path = format!("{}/../../examples/{name}", env!("CARGO_MANIFEST_DIR"));
    Scenario::parse(&std::fs::read_to_string(&path).unwrap()).unwrap()
}

/// Every parameter of the scenario's kind, with an asymmetric range around its nominal.
fn all_uncertain(s: &Scenario) -> Vec<UncertainReal> {
    parameters(s.system)
        .iter()
        .filter_map(|p| {
            let v = nominal_value(s, p.name).unwrap();
            let h = 0.1 * v.abs();
            (v != 0.0).then(|| UncertainReal::range(p.name, v, v - 0.7 * h, v + 1.3 * h).unwrap())
        })
        .collect()
}

struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }
}

fn rel(a: &Mat<Complex64>, b: &Mat<Complex64>) -> f64 {
    let mut num = 0.0f64;
    let mut den = 1e-300f64;
    for j in 0..a.ncols() {
        for i in 0..a.nrows() {
            num = num.max((a[(i, j)] - b[(i, j)]).norm());
            den = den.max(b[(i, j)].norm());
        }
    }
    num / den
}

const CONTINUOUS: [&str; 9] = [
    "human_pfpf.toml",
    "human_pfpf_delay.toml",
    "human_pf.toml",
    "human_pp.toml",
    "human_mfp.toml",
    "human_general.toml",
    "robot_peb.toml",
    "robot_peb_delay.toml",
    "robot_dfr.toml",
];

#[test]
fn the_lft_at_delta_zero_is_the_scenario_loop() {
    for name in CONTINUOUS {
        let s = example(name);
        let unc = all_uncertain(&s);
        let lft = uncertain_loop(&s, &unc).unwrap();
        let cl = scenario_closed_loop(&s).unwrap().unwrap();
        assert_eq!(lft.ndelays(), cl.ndelays(), "{name}");
        for w in [0.3, 2.0, 17.0] {
            let a = nominal_block(&lft, unc.len(), w).unwrap();
            let b = cl.eval(Complex64::new(0.0, w)).unwrap();
            assert!(rel(&a, &b) < 1e-9, "{name} at {w}: {}", rel(&a, &b));
        }
    }
}

#[test]
fn closing_delta_is_rebuilding_with_the_perturbed_values() {
    let mut rng = Lcg(42);
    for name in CONTINUOUS {
        let s = example(name);
        let unc = all_uncertain(&s);
        let lft = uncertain_loop(&s, &unc).unwrap();
        for _ in 0..3 {
            let deltas: Vec<f64> = unc.iter().map(|_| rng.next()).collect();
            let pairs: Vec<(&UncertainReal, f64)> =
                unc.iter().zip(deltas.iter().copied()).collect();
            let closed = close_real(&lft, &pairs).unwrap();
            let names: Vec<String> = unc.iter().map(|p| p.name.clone()).collect();
            let values: Vec<f64> = unc.iter().zip(&deltas).map(|(p, &d)| p.value(d)).collect();
            let rebuilt = scenario_closed_loop(&perturbed(&s, &names, &values).unwrap())
                .unwrap()
                .unwrap();
            for w in [0.05, 1.1, 9.0, 60.0] {
                let a = closed.eval(Complex64::new(0.0, w)).unwrap();
                let b = rebuilt.eval(Complex64::new(0.0, w)).unwrap();
                assert!(rel(&a, &b) < 1e-9, "{name} at {w}: {}", rel(&a, &b));
            }
            // the delay-free closed-loop poles
            let mut pa = closed.delay_free_loop().unwrap().poles().unwrap();
            let mut pb = rebuilt.delay_free_loop().unwrap().poles().unwrap();
            assert_eq!(pa.len(), pb.len(), "{name}");
            teleop_lti::linalg::sort_complex(&mut pa);
            teleop_lti::linalg::sort_complex(&mut pb);
            let scale = pb.iter().fold(1.0f64, |m, p| m.max(p.norm()));
            for (x, y) in pa.iter().zip(&pb) {
                assert!((x - y).norm() < 1e-9 * scale, "{name}: {x} vs {y}");
            }
        }
    }
}

/// Closed-loop A of the delay-free LFT `sys` with w = diag(δ) z (`None` when the LFT is
/// ill-posed, e.g. a zero mass).
fn closed_a(sys: &DelaySs, n: usize, delta: &[f64]) -> Option<Mat<f64>> {
    let p = sys.inner();
    let (a, b, c, d) = (p.a(), p.b(), p.c(), p.d());
    let ns = a.nrows();
    // w = Δ (I − D_ww Δ)⁻¹ C_z x
    let imd = Mat::from_fn(n, n, |i, j| {
        f64::from(u8::from(i == j)) - d[(i, j)] * delta[j]
    });
    let cz = Mat::from_fn(n, ns, |i, j| c[(i, j)]);
    let y = teleop_lti::linalg::solve(imd.as_ref(), cz.as_ref(), "I - D Delta").ok()?;
    let w = Mat::from_fn(n, ns, |i, j| delta[i] * y[(i, j)]);
    let bw = Mat::from_fn(ns, n, |i, j| b[(i, j)]);
    Some(a + &bw * &w)
}

/// Unstable, or ill-posed (which the margin also counts: ω → ∞).
fn unstable(a: &Option<Mat<f64>>) -> bool {
    match a {
        None => true,
        Some(a) => teleop_lti::linalg::eigenvalues(a.as_ref())
            .unwrap()
            .iter()
            .any(|l| l.re > 1e-9),
    }
}

/// The smallest scale t along d (‖d‖∞ = 1) at which the sampled loop has an unstable
/// eigenvalue, scanning t up to `t_max` then bisecting.
fn scan(sys: &DelaySs, n: usize, d: &[f64], t_max: f64) -> f64 {
    let steps = 80;
    let mut prev = 0.0;
    for k in 1..=steps {
        let t = t_max * k as f64 / steps as f64;
        let delta: Vec<f64> = d.iter().map(|x| t * x).collect();
        if unstable(&closed_a(sys, n, &delta)) {
            let (mut lo, mut hi) = (prev, t);
            for _ in 0..40 {
                let mid = 0.5 * (lo + hi);
                let delta: Vec<f64> = d.iter().map(|x| mid * x).collect();
                if unstable(&closed_a(sys, n, &delta)) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            return hi;
        }
        prev = t;
    }
    f64::INFINITY
}

/// Directions on the surface of the unit box: `m` points per edge of each face.
fn surface(n: usize, m: usize) -> Vec<Vec<f64>> {
    let mut out = Vec::new();
    let pts: Vec<f64> = (0..m)
        .map(|i| -1.0 + 2.0 * i as f64 / (m - 1) as f64)
        .collect();
    for face in 0..n {
        for sign in [-1.0, 1.0] {
            let others = n - 1;
            let count = pts.len().pow(others as u32);
            for idx in 0..count {
                let mut d = vec![0.0; n];
                d[face] = sign;
                let mut r = idx;
                for (j, v) in d.iter_mut().enumerate() {
                    if j == face {
                        continue;
                    }
                    *v = pts[r % pts.len()];
                    r /= pts.len();
                }
                out.push(d);
            }
        }
    }
    out
}

fn options() -> RobStabOptions {
    let mut o = RobStabOptions::default();
    o.grid = log_grid(1e-2, 1e3, 40);
    o
}

/// Issue 5, Must show: for one to three uncertain real parameters the destabilising scale of
/// dense sampling of the box with eigenvalues lies between the bounds; on the seed 000 model
/// the bounds are within 5 % of each other.
#[test]
fn margins_bracket_the_exhaustive_search_on_seed_000() {
    let s = example("human_pfpf.toml");
    let sets: [(&[&str], usize); 3] = [
        (&["b_n"], 2),
        (&["k_e", "b_e"], 41),
        (&["k_n", "b_n", "m_n"], 11),
    ];
    for (names, m) in sets {
        let unc: Vec<UncertainReal> = names
            .iter()
            .map(|p| UncertainReal::percent(p, nominal_value(&s, p).unwrap(), 10.0).unwrap())
            .collect();
        let r = scenario_robstab(&s, &unc, &options()).unwrap();
        let sys = uncertain_loop(&s, &unc).unwrap();
        let n = unc.len();
        let t_max = 1.5 * r.k_upper;
        let k_sample = surface(n, m)
            .iter()
            .map(|d| scan(&sys, n, d, t_max))
            .fold(f64::INFINITY, f64::min);
        // the sampling resolution: neighbouring directions differ by 2/(m − 1) in a coordinate
        let res = 2.0 / (m as f64 - 1.0) * k_sample;
        println!(
            "{names:?}: k_lower {} <= sampled {} <= k_upper {} (gap {:.2}%)",
            r.k_lower,
            k_sample,
            r.k_upper,
            100.0 * r.relative_gap()
        );
        assert!(r.k_lower <= k_sample * (1.0 + 1e-9), "{names:?}");
        assert!(k_sample <= r.k_upper + res, "{names:?}");
        assert!(r.k_upper >= r.k_lower * (1.0 - 1e-9), "{names:?}");
        assert!(
            r.relative_gap() < 0.05,
            "{names:?}: gap {}",
            r.relative_gap()
        );
        // the destabilising values put a root on the axis at the critical frequency
        let v = r.verification.as_ref().unwrap();
        assert!(v.error.is_none(), "{v:?}");
        assert!(v.distance < 1e-6, "{v:?}");
    }
}

#[test]
fn an_unstable_nominal_loop_is_an_error() {
    // PF without local feedback has an exact zero eigenvalue (a neutral mode, docs/seed-notes.md):
    // not stable, so no margin
    let s = example("human_pf.toml");
    let unc = vec![UncertainReal::percent("k_e", 10.0, 10.0).unwrap()];
    match scenario_robstab(&s, &unc, &options()) {
        Err(teleop_model::ModelError::Robust(teleop_robust::RobustError::NominalUnstable {
            re,
            ..
        })) => assert!(re > -1e-6),
        other => panic!("expected NominalUnstable, got {other:?}"),
    }
}
