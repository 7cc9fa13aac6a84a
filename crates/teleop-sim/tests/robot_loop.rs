//! The PEB loop with a wall and a weight ([`teleop_sim::robot_loop`]) against the LTI loops of
//! `teleop analyze`: without a wall, and in permanent contact, it is the same linear system, so
//! the runs agree to rounding (the 1e-6 relative); with contact switching it reaches
//! the physical steady state `e = m_w g / k_p` against the wall.

use teleop_lti::{lsim, Mat};
use teleop_model::params::{Environment, HumanImpedance, MasterSlave, PebGains};
use teleop_model::peb::{peb_closed_loop, sampled_peb_closed_loop};
use teleop_sim::robot_loop::{no_force, run, PebControl, RobotSetup, Wall, G, NO_ARM};
use teleop_sim::trajectory::Trajectory;

fn robots() -> MasterSlave {
    MasterSlave {
        m_m: 0.2,
        b_m: 0.5,
        m_s: 1.0,
        b_s: 5.0,
    }
}

fn gains(kp: f64, kv: f64) -> PebGains {
    PebGains {
        kp_m: kp,
        kv_m: kv,
        kp_s: kp,
        kv_s: kv,
        n_p: 1.0,
    }
}

fn force() -> Trajectory {
    Trajectory::Sinusoid {
        amplitude: 1.0,
        frequency: 0.7,
        phase: 0.3,
        offset: 0.0,
    }
}

/// Max relative deviation of `sim` from `reference` (relative to max |reference|).
fn rel(sim: &[f64], reference: &[f64]) -> f64 {
    let scale = reference.iter().fold(0.0f64, |m, x| m.max(x.abs()));
    assert!(scale > 0.0);
    sim.iter()
        .zip(reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / scale
}

#[test]
fn sampled_free_motion_with_a_weight_is_the_sampled_loop_of_the_analysis() {
    // 1 ms control on a 0.1 ms base step; the reference is the analysis' sampled loop (exact at
    // the sampling instants), with the weight's mass merged into the arm and its pull m_w g
    // added to the operator's force.
    let arm = HumanImpedance {
        m_h: 0.1,
        b_h: 2.0,
        k_h: 50.0,
    };
    let (weight, period, dt) = (0.05, 1e-3, 1e-4);
    let setup = RobotSetup {
        robots: robots(),
        gains: gains(300.0, 0.4),
        arm,
        weight,
        wall: None,
        control: PebControl::Sampled { period },
        dt,
    };
    let duration = 2.0;
    let r = run(&setup, &force(), duration).unwrap();
    let merged = HumanImpedance {
        m_h: arm.m_h + weight,
        ..arm
    };
    let free = Environment { k_e: 0.0, b_e: 0.0 };
    let sys = sampled_peb_closed_loop(&robots(), &setup.gains, period, &merged, &free).unwrap();
    let n = (duration / period).round() as usize;
    let mut u = Mat::<f64>::zeros(n, 2);
    for j in 0..n {
        // the analysis' sampled loop holds the exogenous force over each period
        u[(j, 0)] = force().position(j as f64 * period) + weight * G;
    }
    // the simulation's force varies every base step; drive it with the same staircase
    let held = Trajectory::Samples(
        teleop_sim::trajectory::Samples::new(
            (0..=2 * n)
                .map(|i| {
                    let j = i / 2;
                    // a staircase: (t_j, f_j), (t_{j+1} − ε, f_j)
                    if i % 2 == 0 {
                        j as f64 * period
                    } else {
                        (j as f64 + 1.0) * period - 0.5 * dt
                    }
                })
                .collect(),
            (0..=2 * n)
                .map(|i| force().position((i / 2) as f64 * period))
                .collect(),
        )
        .unwrap(),
    );
    let r2 = run(&setup, &held, duration).unwrap();
    let reference = lsim(&sys, &u, period, &vec![0.0; sys.nstates()]).unwrap();
    let stride = (period / dt).round() as usize;
    for (name, out) in [("x_m", 2), ("x_s", 3), ("v_s", 1)] {
        let col = r2.record.column(name).unwrap();
        let sim: Vec<f64> = (0..n).map(|j| col[j * stride]).collect();
        let refc: Vec<f64> = (0..n).map(|j| reference.y[(j, out)]).collect();
        let e = rel(&sim, &refc);
        assert!(e < 1e-6, "{name}: relative error {e:e}");
    }
    // and the un-held force run differs from it only by the hold (it moves, it is not garbage)
    let a = r.record.column("x_s").unwrap();
    let b = r2.record.column("x_s").unwrap();
    let d = rel(a, b);
    assert!(d > 0.0 && d < 1e-2, "{d}");
}

#[test]
fn continuous_control_in_permanent_contact_is_the_continuous_loop_of_the_analysis() {
    // the wall is already penetrated at the start (x_w = −0.1 mm) and the weight keeps the
    // slave in it; the reference is the continuous PEB loop with Z_e = b_w + k_w/s and the
    // wall's offset as the exogenous environment force: the model's f_e = b_e v_s + k_e x_s −
    // f̃_e is the wall's k_w (x_s − x_w) + b_w v_s for f̃_e = k_w x_w.
    let wall = Wall {
        position: -1e-4,
        stiffness: 2000.0,
        damping: 5.0,
    };
    let (weight, dt) = (0.5, 1e-3);
    let zero = NO_ARM;
    let setup = RobotSetup {
        robots: robots(),
        gains: gains(400.0, 2.0),
        arm: zero,
        weight,
        wall: Some(wall),
        control: PebControl::Continuous,
        dt,
    };
    let duration = 3.0;
    let r = run(&setup, &no_force(), duration).unwrap();
    let contact = r.record.column("contact").unwrap();
    assert!(contact.iter().all(|&c| c == 1.0), "left the wall");
    let merged = HumanImpedance {
        m_h: weight,
        ..zero
    };
    let env = Environment {
        k_e: wall.stiffness,
        b_e: wall.damping,
    };
    let sys = peb_closed_loop(&robots(), &setup.gains, 0.0, &merged, &env).unwrap();
    assert_eq!(sys.ndelays(), 0);
    let n = r.record.len();
    let mut u = Mat::<f64>::zeros(n, 2);
    for k in 0..n {
        u[(k, 0)] = weight * G;
        u[(k, 1)] = wall.stiffness * wall.position;
    }
    let reference = lsim(sys.inner(), &u, dt, &vec![0.0; sys.nstates()]).unwrap();
    for name in ["x_m", "x_s", "v_s", "u_m", "u_s"] {
        let j = sys.output_names().iter().position(|o| o == name).unwrap();
        let refc: Vec<f64> = (0..n).map(|k| reference.y[(k, j)]).collect();
        let e = rel(r.record.column(name).unwrap(), &refc);
        assert!(e < 1e-6, "{name}: relative error {e:e}");
    }
}

#[test]
fn against_a_stiff_wall_the_error_settles_at_the_weight_over_the_gain() {
    // PEB at rest against the wall: the master's controller alone holds the weight,
    // k_p (x_m − x_s) = m_w g, for continuous and sampled control alike (the hold does not
    // change a constant); the slave rests at x_w + k_p e / k_w.
    for control in [PebControl::Continuous, PebControl::Sampled { period: 1e-3 }] {
        let (kp, weight) = (200.0, 0.1);
        let wall = Wall {
            position: 0.01,
            stiffness: 5000.0,
            damping: 10.0,
        };
        let setup = RobotSetup {
            robots: robots(),
            gains: gains(kp, 1.0),
            arm: NO_ARM,
            weight,
            wall: Some(wall),
            control,
            dt: 1e-4,
        };
        let r = run(&setup, &no_force(), 6.0).unwrap();
        let m = r.metrics(1.0).unwrap();
        let expect = weight * G / kp;
        assert!(
            (m.final_error - expect).abs() < 1e-3 * expect,
            "{control:?}: {} vs {expect}",
            m.final_error
        );
        let xs = *r.record.column("x_s").unwrap().last().unwrap();
        let rest = wall.position + kp * expect / wall.stiffness;
        assert!((xs - rest).abs() < 1e-6, "{control:?}: x_s {xs} vs {rest}");
        assert!(m.contact_fraction > 0.5 && m.final_speed < 1e-4, "{m:?}");
    }
}

#[test]
fn bad_parameters_name_their_key() {
    let setup = RobotSetup {
        robots: robots(),
        gains: gains(100.0, 1.0),
        arm: NO_ARM,
        weight: 0.1,
        wall: None,
        control: PebControl::Sampled { period: 1.5e-3 },
        dt: 1e-3,
    };
    let e = teleop_sim::robot_loop::RobotLoop::new(&setup)
        .unwrap_err()
        .to_string();
    assert!(e.contains("sampling.period"), "{e}");
    let bad = RobotSetup {
        weight: -1.0,
        control: PebControl::Continuous,
        ..setup
    };
    let e = teleop_sim::robot_loop::RobotLoop::new(&bad)
        .unwrap_err()
        .to_string();
    assert!(e.contains("weight"), "{e}");
}

/// The operator's arm on the master and no environment at the slave.
fn free_motion() -> (HumanImpedance, Environment) {
    let arm = HumanImpedance {
        m_h: 0.1,
        b_h: 2.0,
        k_h: 50.0,
    };
    (arm, Environment { k_e: 0.0, b_e: 0.0 })
}

/// ZOH of the body `m ẍ + b ẋ + k x = u` over `t` s, computed here (not by the library): the
/// exponential of the augmented `[[A, B], [0, 0]] t` by scaling, a 30-term Taylor series and
/// squaring; returns `Φ` (row-major 2 × 2) and `Γ`.
fn zoh_body(m: f64, b: f64, k: f64, t: f64) -> ([f64; 4], [f64; 2]) {
    type M3 = [[f64; 3]; 3];
    let mul = |x: &M3, y: &M3| -> M3 {
        let mut z = [[0.0; 3]; 3];
        for i in 0..3 {
            for j in 0..3 {
                z[i][j] = (0..3).map(|l| x[i][l] * y[l][j]).sum();
            }
        }
        z
    };
    let a: M3 = [[0.0, t, 0.0], [-k / m * t, -b / m * t, t / m], [0.0; 3]];
    let norm = a.iter().flatten().fold(0.0f64, |s, x| s.max(x.abs())) * 3.0;
    let mut squarings = 0;
    while norm / 2f64.powi(squarings) > 0.25 {
        squarings += 1;
    }
    let s = 2f64.powi(squarings);
    let a: M3 = a.map(|r| r.map(|x| x / s));
    let mut e: M3 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let mut term = e;
    for n in 1..30 {
        term = mul(&term, &a).map(|r| r.map(|x| x / n as f64));
        for i in 0..3 {
            for j in 0..3 {
                e[i][j] += term[i][j];
            }
        }
    }
    for _ in 0..squarings {
        e = mul(&e, &e);
    }
    ([e[0][0], e[0][1], e[1][0], e[1][1]], [e[0][2], e[1][2]])
}

/// The state matrix of the sampled PEB loop with a delay of `d` periods each way, built here
/// from its difference equations: state `[x_m, v_m, x_s, v_s, e_m[k−1], e_s[k−1],
/// x_m[k−1..k−d], x_s[k−1..k−d]]`, `e_m = x_m − x_s[k−d]`, `e_s = x_m[k−d] − x_s` (n_p = 1),
/// `u_m = −(k_p e_m + k_v Δe_m/T)`, `u_s = k_p e_s + k_v Δe_s/T`.
fn delayed_loop_matrix(
    master: (f64, f64, f64),
    slave: (f64, f64, f64),
    kp: f64,
    kv: f64,
    t: f64,
    d: usize,
) -> Mat<f64> {
    let n = 6 + 2 * d;
    let (pm, gm) = zoh_body(master.0, master.1, master.2, t);
    let (ps, gs) = zoh_body(slave.0, slave.1, slave.2, t);
    // x_m[k − i] at 6 + i − 1, x_s[k − i] at 6 + d + i − 1
    let (rm, rs) = (|i: usize| 6 + i - 1, move |i: usize| 6 + d + i - 1);
    let unit = |j: usize| {
        (0..n)
            .map(|i| f64::from(u8::from(i == j)))
            .collect::<Vec<_>>()
    };
    let lin = |terms: &[(f64, &Vec<f64>)]| -> Vec<f64> {
        (0..n)
            .map(|i| terms.iter().map(|(c, v)| c * v[i]).sum())
            .collect()
    };
    let (xm, vm, xs, vs, prm, prs) = (unit(0), unit(1), unit(2), unit(3), unit(4), unit(5));
    let (xm_d, xs_d) = (unit(rm(d)), unit(rs(d)));
    let e_m = lin(&[(1.0, &xm), (-1.0, &xs_d)]);
    let e_s = lin(&[(1.0, &xm_d), (-1.0, &xs)]);
    let u_m = lin(&[(-(kp + kv / t), &e_m), (kv / t, &prm)]);
    let u_s = lin(&[(kp + kv / t, &e_s), (-kv / t, &prs)]);
    let mut rows = vec![
        lin(&[(pm[0], &xm), (pm[1], &vm), (gm[0], &u_m)]),
        lin(&[(pm[2], &xm), (pm[3], &vm), (gm[1], &u_m)]),
        lin(&[(ps[0], &xs), (ps[1], &vs), (gs[0], &u_s)]),
        lin(&[(ps[2], &xs), (ps[3], &vs), (gs[1], &u_s)]),
        e_m,
        e_s,
    ];
    for (base, first) in [(rm(1), &xm), (rs(1), &xs)] {
        rows.push(first.clone());
        for i in 2..=d {
            rows.push(unit(base + i - 2));
        }
    }
    Mat::from_fn(n, n, |i, j| rows[i][j])
}

/// Spectral radius by faer's eigenvalues of the unbalanced matrix (not the library's path).
fn spectral_radius(a: &Mat<f64>) -> f64 {
    a.eigenvalues()
        .unwrap()
        .iter()
        .map(|z| z.norm())
        .fold(0.0, f64::max)
}

/// The must-show: the largest stable k_p of the sampled PEB loop (free motion under
/// the arm, k_v = 0.3 N·s/m) at T = 1 ms and 10 ms with d = 5 and 20 periods of delay each way,
/// from `teleop_model::sampled::max_stable_gain`, agrees to 1e-8 relative with the bisection of
/// the spectral radius of the loop matrix built and diagonalised in this test, and a simulation
/// (`RobotLoop`, continuous bodies at a tenth of the period with their own delay lines)
/// released from a 1 mm offset decays at 0.99 of the limit and grows at 1.01.
#[test]
fn hardening_class1_sampled_delay_kp_limit_matches_eigenvalues_and_simulation() {
    use teleop_model::sampled::{max_stable_gain, GainMode, SampledSetup};
    use teleop_sim::robot_loop::RobotLoop;
    let (arm, free) = free_motion();
    let kv = 0.3;
    let r = robots();
    let master = (r.m_m + arm.m_h, r.b_m + arm.b_h, arm.k_h);
    let slave = (r.m_s, r.b_s, 0.0);
    for (t, d) in [(1e-3, 5), (1e-3, 20), (1e-2, 5), (1e-2, 20)] {
        let rho = |kp: f64| spectral_radius(&delayed_loop_matrix(master, slave, kp, kv, t, d));
        // independent limit: the first loss of stability on a ×1.02 scan, then bisection
        let mut lo = 1e-2;
        assert!(rho(lo) < 1.0, "T {t} d {d}: unstable at k_p = {lo}");
        while rho(lo * 1.02) < 1.0 {
            lo *= 1.02;
            assert!(lo < 1e8, "T {t} d {d}: no limit found");
        }
        let mut hi = lo * 1.02;
        while hi - lo > 1e-11 * hi {
            let mid = 0.5 * (lo + hi);
            if rho(mid) < 1.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let independent = 0.5 * (lo + hi);
        let setup = SampledSetup {
            robots: r,
            human: arm,
            env: free,
            n_p: 1.0,
            dt: t,
            lag: d,
        };
        let lib = max_stable_gain(&setup, GainMode::Kp { kv })
            .unwrap()
            .gain
            .expect("a limit");
        assert!(
            (lib - independent).abs() <= 1e-8 * independent,
            "T {t} d {d}: library {lib}, independent {independent}"
        );
        // the delay matters: the undelayed limit is another number
        let undelayed = max_stable_gain(&SampledSetup { lag: 0, ..setup }, GainMode::Kp { kv })
            .unwrap()
            .gain
            .unwrap();
        assert!((undelayed - lib).abs() > 1e-3 * lib, "T {t} d {d}");
        // simulation: long enough for the slower of ρ(0.99 K), ρ(1.01 K) to change the
        // amplitude by 50×
        let rate = [0.99, 1.01]
            .map(|f| rho(f * lib).ln().abs())
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        let samples = ((50f64.ln() / rate).ceil() as usize).clamp(2000, 400_000);
        for (factor, grows) in [(0.99, false), (1.01, true)] {
            let setup = RobotSetup {
                robots: r,
                gains: gains(factor * lib, kv),
                arm,
                weight: 0.0,
                wall: None,
                control: PebControl::Sampled { period: t },
                dt: t / 10.0,
            };
            let mut lp = RobotLoop::new_delayed(&setup, d).unwrap();
            lp.set_state([1e-3, 0.0, 0.0, 0.0]);
            let steps = 10 * samples;
            let (mut early, mut late) = (0.0f64, 0.0f64);
            for k in 0..steps {
                let s = lp.step(0.0);
                let a = s.x_m.abs().max(s.x_s.abs());
                assert!(a.is_finite());
                if (steps / 10..2 * steps / 10).contains(&k) {
                    early = early.max(a);
                } else if k >= 9 * steps / 10 {
                    late = late.max(a);
                }
            }
            let ratio = late / early;
            if grows {
                assert!(ratio > 3.0, "T {t} d {d} ×{factor}: ratio {ratio}");
            } else {
                assert!(ratio < 1.0 / 3.0, "T {t} d {d} ×{factor}: ratio {ratio}");
            }
        }
        eprintln!("T {t} s, d {d}: k_p limit {lib} N/m (independent {independent}, undelayed {undelayed}), {samples} samples");
    }
}

/// The library's delayed sampled loop (`sampled_peb_closed_loop_delayed`, delay lines as
/// states) is the simulated delayed loop (`RobotLoop::new_delayed`, ring buffers, bodies at a
/// tenth of the period) at the sampling instants, to rounding.
#[test]
fn hardening_class1_sampled_delay_loop_is_the_simulated_delayed_loop() {
    use teleop_model::peb::sampled_peb_closed_loop_delayed;
    use teleop_sim::robot_loop::RobotLoop;
    let (arm, free) = free_motion();
    let (period, dt, d) = (1e-3, 1e-4, 7);
    let setup = RobotSetup {
        robots: robots(),
        gains: gains(100.0, 0.2),
        arm,
        weight: 0.0,
        wall: None,
        control: PebControl::Sampled { period },
        dt,
    };
    let n = 1500;
    let stride = (period / dt).round() as usize;
    let mut lp = RobotLoop::new_delayed(&setup, d).unwrap();
    let (mut xm, mut xs) = (vec![], vec![]);
    for j in 0..n {
        // a force held over each period
        let f = force().position(j as f64 * period);
        for i in 0..stride {
            let s = lp.step(f);
            if i == 0 {
                xm.push(s.x_m);
                xs.push(s.x_s);
            }
        }
    }
    let sys =
        sampled_peb_closed_loop_delayed(&robots(), &setup.gains, period, d, &arm, &free).unwrap();
    assert_eq!(sys.nstates(), 6 + 2 * d);
    let u = Mat::<f64>::from_fn(n, 2, |j, c| {
        if c == 0 {
            force().position(j as f64 * period)
        } else {
            0.0
        }
    });
    let reference = lsim(&sys, &u, period, &vec![0.0; sys.nstates()]).unwrap();
    let rx: Vec<f64> = (0..n).map(|j| reference.y[(j, 2)]).collect();
    let rs: Vec<f64> = (0..n).map(|j| reference.y[(j, 3)]).collect();
    assert!(rel(&xm, &rx) < 1e-6, "x_m {:e}", rel(&xm, &rx));
    assert!(rel(&xs, &rs) < 1e-6, "x_s {:e}", rel(&xs, &rs));
    // and the delay is in it: the undelayed loop differs
    let sys0 = sampled_peb_closed_loop(&robots(), &setup.gains, period, &arm, &free).unwrap();
    let r0 = lsim(&sys0, &u, period, &vec![0.0; sys0.nstates()]).unwrap();
    let r0s: Vec<f64> = (0..n).map(|j| r0.y[(j, 3)]).collect();
    assert!(rel(&r0s, &rs) > 1e-3, "{:e}", rel(&r0s, &rs));
}
