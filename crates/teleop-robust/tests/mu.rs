//! μ bounds against cases with known μ, the LMI reference of `tests/data/make_mu_reference.py`,
//! a brute-force real μ, the rank-one closed form and random property tests.

use faer::Mat;
use num_complex::Complex64 as C64;
use proptest::prelude::*;
use teleop_robust::mu::{lower_bound, upper_bound, verify_scalings};
use teleop_robust::{mu, Block, BlockKind, BlockStructure, MuBounds, MuOptions, RobustError};

fn cmat(re: &[Vec<f64>], im: &[Vec<f64>]) -> Mat<C64> {
    Mat::from_fn(re.len(), re[0].len(), |i, j| C64::new(re[i][j], im[i][j]))
}

/// A deterministic complex matrix from a seed.
fn rand_mat(rows: usize, cols: usize, seed: u64) -> Mat<C64> {
    let mut x = seed
        .wrapping_mul(2862933555777941757)
        .wrapping_add(3037000493);
    let mut next = move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    Mat::from_fn(rows, cols, |_, _| C64::new(next(), next()))
}

fn sigma_max(m: &Mat<C64>) -> f64 {
    m.singular_values().unwrap()[0]
}

/// Everything a result must satisfy whatever the matrix: ordered bounds, a verified upper
/// certificate, a structured Δ with σ̄(Δ) = 1/lower and det(I − MΔ) ≈ 0.
fn check_invariants(m: &Mat<C64>, s: &BlockStructure, r: &MuBounds) {
    assert!(r.lower >= 0.0 && r.upper >= 0.0);
    assert!(
        r.lower <= r.upper * (1.0 + 1e-12),
        "lower {} > upper {}",
        r.lower,
        r.upper
    );
    assert!(r.upper <= sigma_max(m) * (1.0 + 1e-9));
    let (b, e) = verify_scalings(m.as_ref(), s, &r.upper_bound.scalings).expect("D > 0");
    assert!(b <= r.upper * (1.0 + 1e-12) && e <= 0.0);
    if let Some(delta) = &r.lower_bound.delta {
        // structure: zero off the blocks, real blocks real multiples of I, scalars repeated
        for (i, blk) in s.blocks().iter().enumerate() {
            let (wo, zo) = (s.w_offset(i), s.z_offset(i));
            for row in 0..delta.nrows() {
                for col in 0..delta.ncols() {
                    let inside =
                        (wo..wo + blk.rows).contains(&row) && (zo..zo + blk.cols).contains(&col);
                    if (wo..wo + blk.rows).contains(&row) && !inside {
                        assert_eq!(delta[(row, col)], C64::new(0.0, 0.0));
                    }
                }
            }
            if blk.is_scalar() {
                let d0 = delta[(wo, zo)];
                for k in 0..blk.rows {
                    assert!((delta[(wo + k, zo + k)] - d0).norm() <= 1e-14 * d0.norm());
                }
                if blk.kind == BlockKind::RealScalar {
                    assert_eq!(d0.im, 0.0);
                }
            }
        }
        let mut worst = 0.0f64;
        for (i, blk) in s.blocks().iter().enumerate() {
            let sub = delta
                .as_ref()
                .submatrix(s.w_offset(i), s.z_offset(i), blk.rows, blk.cols);
            worst = worst.max(sub.singular_values().unwrap()[0]);
        }
        assert!(
            (worst * r.lower - 1.0).abs() < 1e-9,
            "sigma(Delta) = {worst}, lower {}",
            r.lower
        );
        let n = m.nrows();
        let md = m * delta;
        let imd = Mat::from_fn(n, n, |i, j| {
            C64::new(if i == j { 1.0 } else { 0.0 }, 0.0) - md[(i, j)]
        });
        let smin = *imd.singular_values().unwrap().last().unwrap();
        assert!(smin < 1e-8, "det(I - M Delta) not ~0: sigma_min {smin}");
        assert!((smin - r.lower_bound.residual).abs() < 1e-10);
    }
}

#[test]
fn full_block_is_the_largest_singular_value() {
    for (p, q, seed) in [(3, 3, 1), (2, 4, 2), (4, 1, 3)] {
        let s = BlockStructure::new(vec![Block::full(p, q)]).unwrap();
        let m = rand_mat(q, p, seed);
        let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
        let want = sigma_max(&m);
        assert!(
            (r.upper - want).abs() < 1e-10 * want,
            "{} vs {want}",
            r.upper
        );
        assert!(
            (r.lower - want).abs() < 1e-8 * want,
            "{} vs {want}",
            r.lower
        );
        check_invariants(&m, &s, &r);
    }
}

#[test]
fn diagonal_matrix_with_scalar_structure_is_the_largest_entry() {
    let diag = [C64::new(0.3, -1.2), C64::new(-2.0, 0.5), C64::new(0.1, 0.0)];
    let m = Mat::from_fn(
        3,
        3,
        |i, j| if i == j { diag[i] } else { C64::new(0.0, 0.0) },
    );
    let want = diag.iter().map(|z| z.norm()).fold(0.0, f64::max);
    for spec in ["c1,c1,c1", "c1,c1x1,c1"] {
        let s = BlockStructure::parse(spec).unwrap();
        let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
        assert!((r.upper - want).abs() < 1e-9 * want, "{spec}: {}", r.upper);
        assert!((r.lower - want).abs() < 1e-9 * want, "{spec}: {}", r.lower);
        check_invariants(&m, &s, &r);
    }
    // real scalars on a real diagonal: mu = max |m_ii|
    let m = Mat::from_fn(3, 3, |i, j| {
        C64::new(if i == j { [0.5, -3.0, 2.0][i] } else { 0.0 }, 0.0)
    });
    let s = BlockStructure::parse("r1,r1,r1").unwrap();
    let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
    assert!((r.upper - 3.0).abs() < 1e-6, "{}", r.upper);
    assert!((r.lower - 3.0).abs() < 1e-9, "{}", r.lower);
    check_invariants(&m, &s, &r);
}

#[test]
fn one_repeated_complex_scalar_is_the_spectral_radius() {
    for (n, seed) in [(3, 7), (4, 8), (5, 9)] {
        let m = rand_mat(n, n, seed);
        let rho = m
            .eigenvalues()
            .unwrap()
            .iter()
            .map(|z| z.norm())
            .fold(0.0, f64::max);
        let s = BlockStructure::parse(&format!("c{n}")).unwrap();
        let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
        assert!(
            (r.lower - rho).abs() < 1e-8 * rho,
            "lower {} vs rho {rho}",
            r.lower
        );
        assert!(
            (r.upper - rho).abs() < 1e-4 * rho,
            "upper {} vs rho {rho}",
            r.upper
        );
        check_invariants(&m, &s, &r);
    }
}

/// Rank-one μ, closed form (Young 1994, "The rank one mixed μ problem and 'Kharitonov-type'
/// analysis", Automatica 30(12); Chen, Fan & Nett 1994): for M = a bᴴ and blocks i,
/// with c_i = b_iᴴ a_i (scalars) and γ_i = ‖a_i‖‖b_i‖ (full blocks),
/// μ = min_x Σ_real |Re c_i + x Im c_i| + √(1 + x²) (Σ_complex |c_i| + Σ_full γ_i).
/// Derived independently here as the largest real point of the convex set {Σ δ_i c_i}:
/// evaluated by a fine scan and golden-section refinement.
fn rank_one_mu(a: &[C64], b: &[C64], s: &BlockStructure) -> f64 {
    let mut reals = Vec::new();
    let mut cplx = 0.0;
    for (i, blk) in s.blocks().iter().enumerate() {
        let ai = &a[s.z_offset(i)..s.z_offset(i) + blk.cols];
        let bi = &b[s.w_offset(i)..s.w_offset(i) + blk.rows];
        let na = ai.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        let nb = bi.iter().map(|z| z.norm_sqr()).sum::<f64>().sqrt();
        let c: C64 = ai.iter().zip(bi).map(|(x, y)| y.conj() * x).sum();
        match blk.kind {
            BlockKind::RealScalar => reals.push(c),
            BlockKind::ComplexScalar => cplx += c.norm(),
            BlockKind::ComplexFull => cplx += na * nb,
        }
    }
    let f = |x: f64| {
        reals.iter().map(|c| (c.re + x * c.im).abs()).sum::<f64>() + (1.0 + x * x).sqrt() * cplx
    };
    // convex in x: scan then golden section
    let mut best = (f(0.0), 0.0);
    for k in -4000..=4000 {
        let x = (k as f64 / 400.0).sinh();
        let v = f(x);
        if v < best.0 {
            best = (v, x);
        }
    }
    let (mut lo, mut hi) = (
        best.1 - 0.05 * (1.0 + best.1.abs()),
        best.1 + 0.05 * (1.0 + best.1.abs()),
    );
    for _ in 0..200 {
        let m1 = lo + 0.382 * (hi - lo);
        let m2 = lo + 0.618 * (hi - lo);
        if f(m1) < f(m2) {
            hi = m2;
        } else {
            lo = m1;
        }
    }
    f(0.5 * (lo + hi)).min(best.0)
}

#[test]
fn rank_one_matrices_match_the_closed_form() {
    for (spec, seed) in [
        ("r1,r1,c1", 11),
        ("r1,c1,c2x2", 12),
        ("r1,r1,r1", 13),
        ("c1,c1,c1", 14),
        ("r1,c1x2,c1", 15),
    ] {
        let s = BlockStructure::parse(spec).unwrap();
        let a: Vec<C64> = rand_mat(s.delta_cols(), 1, seed).col_as_slice(0).to_vec();
        let b: Vec<C64> = rand_mat(s.delta_rows(), 1, seed + 100)
            .col_as_slice(0)
            .to_vec();
        let m = Mat::from_fn(a.len(), b.len(), |i, j| a[i] * b[j].conj());
        let exact = rank_one_mu(&a, &b, &s);
        let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
        check_invariants(&m, &s, &r);
        assert!(
            r.upper >= exact * (1.0 - 1e-6),
            "{spec}: upper {} < exact {exact}",
            r.upper
        );
        // the D,G bound is exact for rank one (Young 1994)
        assert!(
            r.upper <= exact * (1.0 + 1e-3),
            "{spec}: upper {} vs exact {exact}",
            r.upper
        );
        assert!(
            r.lower <= exact * (1.0 + 1e-9),
            "{spec}: lower {} > exact {exact}",
            r.lower
        );
        if !s.has_real() {
            assert!(
                r.lower >= exact * (1.0 - 1e-6),
                "{spec}: lower {} vs {exact}",
                r.lower
            );
        }
    }
}

/// Real μ of a real 2 × 2 matrix for two real scalars, in closed form: det(I − MΔ) =
/// 1 − a δ1 − d δ2 + (ad − bc) δ1 δ2 = 0 gives δ1 = g(δ2), a Möbius map, monotone in δ2, so
/// min max(|δ1|, |δ2|) on that curve is at a crossing |δ1| = |δ2| (δ2 = ±δ1: a quadratic) or
/// at an axis point (δ2 = 0, δ1 = 1/a; δ1 = 0, δ2 = 1/d).
fn real_mu_2x2(m: [[f64; 2]; 2]) -> f64 {
    let [[a, b], [c, d]] = m;
    let det = a * d - b * c;
    let mut best = f64::INFINITY;
    for s in [1.0, -1.0] {
        // s·det x² − (a + s d) x + 1 = 0, δ1 = x, δ2 = s x
        let (qa, qb) = (s * det, -(a + s * d));
        if qa.abs() < 1e-300 {
            if qb != 0.0 {
                best = best.min((1.0 / qb).abs());
            }
        } else {
            let disc = qb * qb - 4.0 * qa;
            if disc >= 0.0 {
                for r in [
                    (-qb + disc.sqrt()) / (2.0 * qa),
                    (-qb - disc.sqrt()) / (2.0 * qa),
                ] {
                    best = best.min(r.abs());
                }
            }
        }
    }
    if a != 0.0 {
        best = best.min((1.0 / a).abs());
    }
    if d != 0.0 {
        best = best.min((1.0 / d).abs());
    }
    1.0 / best
}

#[test]
fn real_mu_of_two_by_two_matrices_matches_brute_force() {
    // the first has complex eigenvalues only (no destabilising δ1 = δ2 direction), the second
    // is the classic skew example where complex μ is far above real μ
    for mm in [
        [[1.0, 2.0], [-3.0, 0.5]],
        [[0.0, 1.0], [-1.0, 0.0]],
        [[2.0, -1.0], [0.5, 1.0]],
    ] {
        let m = Mat::from_fn(2, 2, |i, j| C64::new(mm[i][j], 0.0));
        let s = BlockStructure::parse("r1,r1").unwrap();
        let exact = real_mu_2x2(mm);
        let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
        check_invariants(&m, &s, &r);
        assert!(
            r.upper >= exact * (1.0 - 1e-6),
            "{mm:?}: upper {} < {exact}",
            r.upper
        );
        assert!(
            r.lower <= exact * (1.0 + 1e-9),
            "{mm:?}: lower {} > {exact}",
            r.lower
        );
        assert!(
            r.upper <= exact * (1.0 + 0.5),
            "{mm:?}: upper {} far above {exact}",
            r.upper
        );
        let complex = mu(
            m.as_ref(),
            &BlockStructure::parse("c1,c1").unwrap(),
            &MuOptions::default(),
        )
        .unwrap();
        assert!(
            complex.lower >= exact * (1.0 - 1e-6),
            "complex mu below real mu"
        );
        eprintln!(
            "{mm:?}: real mu {exact}, bounds [{}, {}], complex {}",
            r.lower, r.upper, complex.upper
        );
    }
}

#[derive(serde::Deserialize)]
struct RefCase {
    blocks: String,
    re: Vec<Vec<f64>>,
    im: Vec<Vec<f64>>,
    upper_complex: f64,
    upper_mixed: f64,
}

#[derive(serde::Deserialize)]
struct RefFile {
    cases: Vec<RefCase>,
}

#[test]
fn upper_bound_matches_the_lmi_reference() {
    let text = include_str!("data/mu_reference.json");
    let file: RefFile = serde_json::from_str(text).unwrap();
    assert!(file.cases.len() >= 10);
    for case in &file.cases {
        let s = BlockStructure::parse(&case.blocks).unwrap();
        let m = cmat(&case.re, &case.im);
        let mut opts = MuOptions::default();
        opts.use_g = false;
        let c = upper_bound(m.as_ref(), &s, &opts).unwrap();
        let rel = (c.value - case.upper_complex) / case.upper_complex;
        assert!(
            rel.abs() < 1e-3,
            "{}: complex bound {} vs LMI {}",
            case.blocks,
            c.value,
            case.upper_complex
        );
        let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
        let rel = (r.upper - case.upper_mixed) / case.upper_mixed;
        assert!(
            rel.abs() < 1e-3,
            "{}: D,G bound {} vs LMI {}",
            case.blocks,
            r.upper,
            case.upper_mixed
        );
        check_invariants(&m, &s, &r);
        eprintln!(
            "{}: upper {} (ref {}), lower {}, Osborne {}",
            case.blocks, r.upper, case.upper_mixed, r.lower, r.upper_bound.osborne
        );
    }
}

#[test]
fn rejects_a_matrix_of_the_wrong_size_and_non_finite_entries() {
    let s = BlockStructure::parse("c1,c2x2").unwrap();
    let m = rand_mat(3, 2, 1);
    assert!(mu(m.as_ref(), &s, &MuOptions::default()).is_err());
    let mut m = rand_mat(3, 3, 1);
    m[(1, 1)] = C64::new(f64::NAN, 0.0);
    let e = lower_bound(m.as_ref(), &s, &MuOptions::default())
        .unwrap_err()
        .to_string();
    assert!(e.contains("(2, 2)"), "{e}");
}

#[test]
fn zero_matrix_has_zero_mu_and_no_delta() {
    let s = BlockStructure::parse("r1,c2x2").unwrap();
    let m = Mat::<C64>::zeros(3, 3);
    let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
    assert_eq!(r.upper, 0.0);
    assert_eq!(r.lower, 0.0);
    assert!(r.lower_bound.delta.is_none());
}

fn block_strategy() -> impl Strategy<Value = Block> {
    prop_oneof![
        (1usize..=2).prop_map(Block::real),
        (1usize..=2).prop_map(Block::complex),
        ((1usize..=2), (1usize..=2)).prop_map(|(p, q)| Block::full(p, q)),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 40, .. ProptestConfig::default() })]

    #[test]
    fn lower_never_exceeds_upper(
        blocks in prop::collection::vec(block_strategy(), 1..=3),
        seed in 0u64..1_000_000,
        scale in 0.01f64..100.0,
    ) {
        let s = BlockStructure::new(blocks).unwrap();
        let m = rand_mat(s.delta_cols(), s.delta_rows(), seed);
        let m = Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * scale);
        let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
        check_invariants(&m, &s, &r);
        // the optimised bound is never worse than Osborne's
        prop_assert!(r.upper <= r.upper_bound.osborne * (1.0 + 1e-12));
    }
}

/// One repeated real scalar: μ is the real spectral radius, the largest |λ| over the real
/// eigenvalues of M (det(I − δM) = 0 needs 1/δ to be a real eigenvalue). Here M has the
/// complex pair ±2j and the real eigenvalue 0.7, so real μ = 0.7 but complex μ = 2.
#[test]
fn one_repeated_real_scalar_is_the_real_spectral_radius() {
    let t = [[0.3, 1.0, -0.4], [0.2, 0.5, 0.9], [-0.6, 0.1, 1.1]]; // a similarity, to hide the blocks
    let a = [[0.0, 2.0, 0.0], [-2.0, 0.0, 0.0], [0.0, 0.0, 0.7]];
    let tm = Mat::from_fn(3, 3, |i, j| t[i][j]);
    let ti =
        teleop_lti::linalg::solve(tm.as_ref(), Mat::<f64>::identity(3, 3).as_ref(), "T").unwrap();
    let am = Mat::from_fn(3, 3, |i, j| a[i][j]);
    let mr = &tm * &am * &ti;
    let m = Mat::from_fn(3, 3, |i, j| C64::new(mr[(i, j)], 0.0));
    let s = BlockStructure::parse("r3").unwrap();
    let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
    check_invariants(&m, &s, &r);
    assert!((r.lower - 0.7).abs() < 1e-9, "lower {}", r.lower);
    assert!(r.upper >= 0.7 * (1.0 - 1e-9));
    let c = mu(
        m.as_ref(),
        &BlockStructure::parse("c3").unwrap(),
        &MuOptions::default(),
    )
    .unwrap();
    assert!((c.lower - 2.0).abs() < 1e-8, "complex {}", c.lower);
    // the G scaling must take the bound well below the complex value
    assert!(
        r.upper < 0.5 * c.upper,
        "D,G bound {} vs complex {}",
        r.upper,
        c.upper
    );
    eprintln!(
        "real mu 0.7: bounds [{}, {}]; complex mu {}",
        r.lower, r.upper, c.upper
    );
}

/// The fast complex bound (BFGS on σ̄(T M T⁻¹)) and the barrier-LMI bisection agree to 1e-3 on
/// random matrices and complex structures, including repeated scalars whose D_i is a full
/// Hermitian matrix; both are verified certificates, so neither may be below μ's lower bound.
#[test]
fn fast_complex_bound_agrees_with_the_lmi() {
    let specs = [
        "c2,c3x3,c1,c4",
        "c1,c1,c2x2",
        "c3,c2",
        "c2x1,c1x2,c2",
        "c1,c1,c1,c1",
        "c2,c2,c1x3",
    ];
    let mut worst = 0.0f64;
    for (k, spec) in specs.iter().enumerate() {
        let s = BlockStructure::parse(spec).unwrap();
        for seed in 0..2u64 {
            let m = rand_mat(s.delta_cols(), s.delta_rows(), 1000 + 10 * k as u64 + seed);
            let mut fast = MuOptions::default();
            fast.use_g = false;
            let mut slow = fast.clone();
            slow.fast_complex = false;
            let a = mu(m.as_ref(), &s, &fast).unwrap();
            let b = upper_bound(m.as_ref(), &s, &slow).unwrap();
            let rel = (a.upper - b.value) / b.value;
            worst = worst.max(rel.abs());
            assert!(
                rel.abs() < 1e-3,
                "{spec} seed {seed}: fast {} vs LMI {}",
                a.upper,
                b.value
            );
            assert!(a.lower <= a.upper * (1.0 + 1e-12));
            check_invariants(&m, &s, &a);
        }
    }
    eprintln!("largest relative difference fast vs LMI: {worst:.2e}");
}

/// Entries so large that Mᴴ M overflows: `mu` works on M scaled to entries of order one (issue
/// 14 class 5; it used to fail with "no upper bound could be certified"), and the lower bound
/// alone (a normalised power iteration) gives the same destabilising Δ, scaled.
#[test]
fn overflowing_matrix_is_scaled_not_a_failure() {
    let s = BlockStructure::parse("c1,c2x2").unwrap();
    let m0 = rand_mat(3, 3, 77);
    let big = Mat::from_fn(3, 3, |i, j| m0[(i, j)] * 1e200);
    let r = mu(big.as_ref(), &s, &MuOptions::default()).unwrap();
    let r0 = mu(m0.as_ref(), &s, &MuOptions::default()).unwrap();
    assert!(
        (r.upper / 1e200 / r0.upper - 1.0).abs() < 1e-5,
        "{} vs {}",
        r.upper,
        r0.upper
    );
    let lb = lower_bound(big.as_ref(), &s, &MuOptions::default()).unwrap();
    let l0 = lower_bound(m0.as_ref(), &s, &MuOptions::default()).unwrap();
    // μ(cM) = |c| μ(M): the same lower bound, scaled
    assert!(
        (lb.value / (1e200 * l0.value) - 1.0).abs() < 1e-9,
        "{} vs 1e200 x {}",
        lb.value,
        l0.value
    );
    let delta = lb.delta.expect("a destabilising Delta");
    let worst = delta.singular_values().unwrap()[0];
    assert!(
        (worst * lb.value - 1.0).abs() < 1e-9,
        "sigma(Delta) {worst}"
    );
    assert!(lb.residual < 1e-8, "residual {}", lb.residual);
}

/// D = I is always among the upper bound's candidates, so the bound never exceeds σ̄(M) (up
/// to the verification's rounding margin), even when Osborne's balancing alone
/// (`optimise_upper = false`) is worse than no scaling — which happens on some of these
/// random matrices (counted, so that the case is exercised).
#[test]
fn upper_bound_never_exceeds_the_largest_singular_value() {
    let mut quick = MuOptions::default();
    quick.optimise_upper = false;
    let mut osborne_worse = 0;
    for (k, spec) in ["c1,c1,c1", "c1,c1x2", "r1,c1,c1", "c2,c1"]
        .iter()
        .enumerate()
    {
        let s = BlockStructure::parse(spec).unwrap();
        for seed in 0..40u64 {
            let m = rand_mat(s.delta_cols(), s.delta_rows(), 5000 + 100 * k as u64 + seed);
            let sm = sigma_max(&m);
            for opts in [&quick, &MuOptions::default()] {
                let r = mu(m.as_ref(), &s, opts).unwrap();
                assert!(r.upper <= sm * (1.0 + 1e-11), "{spec}: {} > {sm}", r.upper);
                check_invariants(&m, &s, &r);
                if r.upper_bound.osborne > sm * (1.0 + 1e-9) {
                    osborne_worse += 1;
                }
            }
        }
    }
    eprintln!("Osborne's balancing worse than D = I in {osborne_worse} cases");
    assert!(osborne_worse > 0);
}

/// A mixed structure on the CLI's example matrix (`examples/mu_matrix.json`): the power
/// iteration must converge tightly enough that MQ's eigenvalue is real, or no Δ is found
/// (a regression: a looser stopping step gave lower = 0 here).
#[test]
fn mixed_structure_lower_bound_finds_a_real_delta() {
    let m = example_matrix();
    let s = BlockStructure::parse("r1,c1,c1").unwrap();
    let r = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
    assert!(r.lower > 0.0, "no destabilising Delta: {r:?}");
    check_invariants(&m, &s, &r);
}

/// `examples/mu_matrix.json`.
fn example_matrix() -> Mat<C64> {
    cmat(
        &[
            vec![-0.803, 0.243, -1.656],
            vec![0.656, 1.143, -0.453],
            vec![0.43, 0.251, -0.394],
        ],
        &[
            vec![-0.862, -2.033, 1.41],
            vec![-0.048, 2.522, 0.826],
            vec![0.278, -0.657, 1.392],
        ],
    )
}

fn times(m: &Mat<C64>, a: f64) -> Mat<C64> {
    Mat::from_fn(m.nrows(), m.ncols(), |i, j| m[(i, j)] * a)
}

/// Issue 14 class 5: μ of 1e-200·M came out 0 (both bounds) and μ of 1e200·M failed; μ is
/// homogeneous, μ(αM) = αμ(M), with Δ(αM) = Δ(M)/α.
#[test]
fn hardening_class5_mu_of_tiny_and_huge_matrices() {
    let m = example_matrix();
    for spec in ["r1,c1,c1", "c1,c1,c1", "c3x3"] {
        let s = BlockStructure::parse(spec).unwrap();
        let base = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
        for e in [-300, -200, -100, 100, 200, 300] {
            let a = 10f64.powi(e);
            let r = mu(times(&m, a).as_ref(), &s, &MuOptions::default()).unwrap();
            let (u, l) = (r.upper / a, r.lower / a);
            assert!(
                (u / base.upper - 1.0).abs() < 1e-5,
                "{spec} 1e{e}: upper {u} vs {}",
                base.upper
            );
            assert!(
                (l / base.lower - 1.0).abs() < 1e-5,
                "{spec} 1e{e}: lower {l} vs {}",
                base.lower
            );
            assert!(r.lower <= r.upper);
            // the Δ belongs to αM: σ_min(I − αMΔ) ≈ 0 and σ̄(Δ) = 1/lower
            let delta = r.lower_bound.delta.as_ref().unwrap();
            assert!(
                r.lower_bound.residual < 1e-9,
                "{spec} 1e{e}: {}",
                r.lower_bound.residual
            );
            // (σ̄ of αΔ, of order one: an SVD of entries 1e300 does not converge)
            let sd = times(delta, a).singular_values().unwrap()[0] / a;
            assert!((sd * r.lower - 1.0).abs() < 1e-6, "{spec} 1e{e}: {sd}");
            // the upper bound alone as well
            let ub = upper_bound(times(&m, a).as_ref(), &s, &MuOptions::default()).unwrap();
            assert!(
                (ub.value / a / base.upper - 1.0).abs() < 1e-5,
                "{spec} 1e{e}"
            );
        }
    }
    // a matrix whose μ exceeds the f64 range is an error, not inf
    // (all ones times 1e308: σ̄ = 3e308, entries finite)
    let huge = Mat::from_fn(3, 3, |_, _| C64::new(1e308, 0.0));
    let s = BlockStructure::parse("c3x3").unwrap();
    assert!(matches!(
        mu(huge.as_ref(), &s, &MuOptions::default()),
        Err(RobustError::Numerical(_))
    ));
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn hardening_class5_mu_is_homogeneous(seed in any::<u64>(), e in -300i32..=300) {
        let m = rand_mat(3, 3, seed);
        let s = BlockStructure::parse("c1,c1,c1").unwrap();
        let base = mu(m.as_ref(), &s, &MuOptions::default()).unwrap();
        let a = 10f64.powi(e);
        let r = mu(times(&m, a).as_ref(), &s, &MuOptions::default()).unwrap();
        prop_assert!((r.upper / a / base.upper - 1.0).abs() < 1e-5);
        prop_assert!(r.lower / a <= base.upper * (1.0 + 1e-5));
        prop_assert!(r.lower / a >= base.lower * (1.0 - 1e-5));
    }
}
