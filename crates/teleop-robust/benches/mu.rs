//! μ bounds of 10 × 10 matrices with 4 blocks (issue 5 speed target: 1000 frequencies in
//! under 0.5 s): the full D,G optimisation and the Osborne-only upper bound, per matrix, for a
//! mixed structure; and the speed line itself, `mu_sweep` of a 10-input, 10-output system
//! (20 states) at 1000 frequencies with 4 complex blocks (warm-started fast complex bound,
//! power-iteration lower bound, frequencies in parallel).

use criterion::{criterion_group, Criterion};
use faer::Mat;
use num_complex::Complex64 as C64;
use std::hint::black_box;
use teleop_lti::{Ss, TimeDomain};
use teleop_robust::mu::{lower_bound, upper_bound};
use teleop_robust::{mu, mu_sweep, BlockStructure, MuFreqOptions, MuOptions};

fn matrices(count: usize) -> Vec<Mat<C64>> {
    let mut x: u64 = 42;
    let mut next = move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    (0..count)
        .map(|_| Mat::from_fn(10, 10, |_, _| C64::new(next(), next())))
        .collect()
}

fn bench(c: &mut Criterion) {
    let s = BlockStructure::parse("r2,c2,c3x3,c3").unwrap();
    let ms = matrices(16);
    let full = MuOptions::default();
    let mut quick = MuOptions::default();
    quick.optimise_upper = false;
    let mut g = c.benchmark_group("mu_10x10_4_blocks");
    g.sample_size(10);
    g.bench_function("dg_optimised_per_matrix", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % ms.len();
            black_box(mu(ms[k].as_ref(), &s, &full).unwrap().upper)
        })
    });
    g.bench_function("osborne_only_per_matrix", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % ms.len();
            black_box(mu(ms[k].as_ref(), &s, &quick).unwrap().upper)
        })
    });
    g.finish();

    // the speed line: 1000 frequencies of a 10 x 10 system, 4 complex blocks
    let (sys, sc, grid, fo) = sweep_case();
    let mut g = c.benchmark_group("mu_sweep_10x10_4_complex_blocks");
    g.sample_size(10);
    let samples: Vec<Mat<C64>> = (0..16)
        .map(|k| {
            sys.eval(C64::new(0.0, 10f64.powf(-2.0 + 4.0 * k as f64 / 15.0)))
                .unwrap()
        })
        .collect();
    let mut cx = MuOptions::default();
    cx.use_g = false;
    g.bench_function("lower_bound_per_frequency", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % samples.len();
            black_box(lower_bound(samples[k].as_ref(), &sc, &cx).unwrap().value)
        })
    });
    g.bench_function("fast_upper_bound_cold_per_frequency", |b| {
        let mut k = 0;
        b.iter(|| {
            k = (k + 1) % samples.len();
            black_box(upper_bound(samples[k].as_ref(), &sc, &cx).unwrap().value)
        })
    });
    g.bench_function("1000_frequencies", |b| {
        b.iter(|| black_box(mu_sweep(&sys, &sc, &grid, &fo).unwrap().peak.upper))
    });
    g.finish();
}

/// The speed line's case: the 20-state 10 × 10 system, the structure `c2,c3x3,c1,c4`, 1000
/// log-spaced frequencies from 0.01 to 100 rad/s, no refinement or pole frequencies.
fn sweep_case() -> (Ss, BlockStructure, Vec<f64>, MuFreqOptions) {
    let grid: Vec<f64> = (0..1000)
        .map(|k| 10f64.powf(-2.0 + 4.0 * k as f64 / 999.0))
        .collect();
    let mut fo = MuFreqOptions::default();
    fo.refine_steps = 0;
    fo.pole_frequencies = false;
    let sc = BlockStructure::parse("c2,c3x3,c1,c4").unwrap();
    (system(20, 10, 42), sc, grid, fo)
}

/// A stable random system: modal A with poles spread over 0.05..50 rad/s, random B, C, D.
fn system(n: usize, io: usize, seed: u64) -> Ss {
    let mut x: u64 = seed;
    let mut next = move || {
        x = x
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((x >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    };
    let mut a = vec![vec![0.0; n]; n];
    for k in 0..n / 2 {
        let wn = 10f64.powf(-1.3 + 3.0 * k as f64 / (n / 2) as f64);
        let z = 0.05 + 0.3 * next().abs();
        let (i, j) = (2 * k, 2 * k + 1);
        a[i][i] = -z * wn;
        a[i][j] = wn;
        a[j][i] = -wn;
        a[j][j] = -z * wn;
    }
    let b: Vec<Vec<f64>> = (0..n).map(|_| (0..io).map(|_| next()).collect()).collect();
    let c: Vec<Vec<f64>> = (0..io).map(|_| (0..n).map(|_| next()).collect()).collect();
    let d: Vec<Vec<f64>> = (0..io)
        .map(|_| (0..io).map(|_| 0.1 * next()).collect())
        .collect();
    Ss::from_rows(&a, &b, &c, &d, TimeDomain::Continuous).unwrap()
}

/// `MU_SWEEP_ONCE=N cargo bench -p teleop-robust --bench mu`: instead of criterion, run the
/// 1000-frequency sweep N times and print, per run, the process CPU time, the sums of the upper
/// and lower bounds over the grid (for A/B comparisons of speed and accuracy between commits:
/// run it with `RAYON_NUM_THREADS=1` and compare CPU times and sums).
fn sweep_once(runs: usize) {
    let (sys, sc, grid, fo) = sweep_case();
    for _ in 0..runs {
        let t0 = cpu_seconds();
        let w0 = std::time::Instant::now();
        let r = black_box(mu_sweep(&sys, &sc, &grid, &fo).unwrap());
        let (t1, w1) = (cpu_seconds(), w0.elapsed().as_secs_f64());
        let su: f64 = r.points.iter().map(|p| p.upper).sum();
        let sl: f64 = r.points.iter().map(|p| p.lower).sum();
        println!(
            "cpu {:.3} s  wall {:.3} s  sum upper {su:.9}  sum lower {sl:.9}  peak {:.9}",
            t1 - t0,
            w1,
            r.peak.upper
        );
    }
}

/// CPU time of this process (all threads), seconds, from /proc/self/stat (utime + stime at
/// 100 ticks per second, the Linux default); NaN elsewhere.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|st| {
            let rest = &st[st.rfind(')')? + 2..];
            let f: Vec<&str> = rest.split_whitespace().collect();
            let ut: f64 = f.get(11)?.parse().ok()?;
            let stt: f64 = f.get(12)?.parse().ok()?;
            Some((ut + stt) / 100.0)
        })
        .unwrap_or(f64::NAN)
}

criterion_group!(benches, bench);

fn main() {
    if let Some(n) = std::env::var("MU_SWEEP_ONCE")
        .ok()
        .and_then(|v| v.parse::<usize>().ok())
    {
        sweep_once(n);
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}
