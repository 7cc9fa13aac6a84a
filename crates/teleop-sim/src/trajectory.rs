//! Desired operator trajectories `x_o*(t)` (m) for seed 000 eq. (4).
//!
//! * [`Multisine`] — smooth random motion: a sum of `n` sinusoids at evenly spaced frequencies
//!   `f_i ∈ [f_lo, f_hi]` (Hz) with independent uniform random phases `φ_i ∈ [0, 2π)` (a
//!   random-phase multisine; Pintelon & Schoukens, *System Identification: A Frequency Domain
//!   Approach*, 2nd ed., 2012, §4.2.2), equal amplitudes `a = A·√(2/n)`, shifted to start at 0:
//!
//!   ```text
//!   x(t) = Σ_i a (sin(2π f_i t + φ_i) − sin φ_i).
//!   ```
//!
//!   Band-limited by construction (no energy outside `[f_lo, f_hi]` apart from the constant
//!   shift), reproducible from its seed; its standard deviation over a long run is `A` (m): the
//!   mean square of each component is `a²/2`. Seed 000's operators "performed arbitrary smooth
//!   motions for 1 to 4 minutes" (§II-G); a band of about 0.05–0.5 Hz and `A` of a few cm
//!   resembles that.
//! * [`Steps`] — step-like moves: dwell at level `ℓ_0` for `T_d`, move to `ℓ_1` in `T_m` along the
//!   minimum-jerk profile `ℓ + Δℓ (10σ³ − 15σ⁴ + 6σ⁵)`, `σ = (t − t_0)/T_m` (Flash & Hogan,
//!   *J. Neurosci.* 5(7), 1985, eq. (A5) with zero end velocities and accelerations), dwell, … The
//!   dwell and move segments are exposed ([`Steps::segments`]) for the steady-state error over
//!   step-like segments ([`crate::metrics::steady_state_error`]).
//! * [`Trajectory::Sinusoid`] — `x(t) = offset + A sin(2π f t + φ)`.
//! * [`Samples`] — a trajectory file `t,x` (s, m), linearly interpolated, held outside its span.
//!
//! Evaluating a trajectory does not allocate; [`Samples`] finds the interval by bisection.

use crate::error::{check, non_negative, positive, Result, SimError};
use crate::rng::Xoshiro256StarStar;
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// A random-phase multisine (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Multisine {
    amplitude: f64,
    omega: Vec<f64>,
    phase: Vec<f64>,
    shift: f64,
}

impl Multisine {
    /// `n ≥ 1` components evenly spaced on `[f_lo, f_hi]` Hz (`n = 1` uses `f_lo`), standard
    /// deviation `rms` (m), phases from `seed`.
    pub fn random(seed: u64, rms: f64, f_lo: f64, f_hi: f64, n: usize) -> Result<Self> {
        non_negative("trajectory.amplitude", rms)?;
        positive("trajectory.f_lo", f_lo)?;
        check("trajectory.f_hi", f_hi, f_hi >= f_lo, "must be >= f_lo")?;
        if n == 0 {
            return Err(SimError::Invalid(
                "trajectory.components must be at least 1".into(),
            ));
        }
        let mut rng = Xoshiro256StarStar::seed_from_u64(seed);
        let omega: Vec<f64> = (0..n)
            .map(|i| {
                let f = if n == 1 {
                    f_lo
                } else {
                    f_lo + (f_hi - f_lo) * i as f64 / (n - 1) as f64
                };
                2.0 * PI * f
            })
            .collect();
        let phase: Vec<f64> = (0..n).map(|_| rng.uniform(0.0, 2.0 * PI)).collect();
        let amplitude = rms * (2.0 / n as f64).sqrt();
        let shift = phase.iter().map(|p| amplitude * p.sin()).sum();
        Ok(Multisine {
            amplitude,
            omega,
            phase,
            shift,
        })
    }

    /// The amplitude of each component, `a = A√(2/n)` (m).
    pub fn component_amplitude(&self) -> f64 {
        self.amplitude
    }

    /// The component frequencies (rad/s).
    pub fn omegas(&self) -> &[f64] {
        &self.omega
    }

    /// `x(t)` (m).
    pub fn position(&self, t: f64) -> f64 {
        let s: f64 = self
            .omega
            .iter()
            .zip(&self.phase)
            .map(|(w, p)| (w * t + p).sin())
            .sum();
        self.amplitude * s - self.shift
    }

    /// `ẋ(t)` (m/s).
    pub fn velocity(&self, t: f64) -> f64 {
        let s: f64 = self
            .omega
            .iter()
            .zip(&self.phase)
            .map(|(w, p)| w * (w * t + p).cos())
            .sum();
        self.amplitude * s
    }
}

/// What a segment of a step-like trajectory does.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SegmentKind {
    /// Holding a level.
    Dwell,
    /// Moving between two levels.
    Move,
}

/// A time interval `[start, end)` (s) of a step-like trajectory.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// Dwell or move.
    pub kind: SegmentKind,
    /// Start time (s).
    pub start: f64,
    /// End time (s).
    pub end: f64,
    /// Position at the start (m).
    pub from: f64,
    /// Position at the end (m); equal to `from` for a dwell.
    pub to: f64,
}

/// Step-like moves between levels (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Steps {
    levels: Vec<f64>,
    dwell: f64,
    move_time: f64,
    segments: Vec<Segment>,
}

impl Steps {
    /// Dwell `dwell` s at each of `levels` (m), moving between consecutive levels in `move_time`
    /// s. After the last dwell the last level is held.
    pub fn new(levels: Vec<f64>, dwell: f64, move_time: f64) -> Result<Self> {
        positive("trajectory.dwell", dwell)?;
        positive("trajectory.move_time", move_time)?;
        if levels.is_empty() {
            return Err(SimError::Invalid(
                "trajectory.levels must not be empty".into(),
            ));
        }
        for (i, &l) in levels.iter().enumerate() {
            check(&format!("trajectory.levels[{i}]"), l, true, "")?;
        }
        let period = dwell + move_time;
        let mut segments = Vec::with_capacity(2 * levels.len());
        for (i, &l) in levels.iter().enumerate() {
            let t0 = i as f64 * period;
            segments.push(Segment {
                kind: SegmentKind::Dwell,
                start: t0,
                end: t0 + dwell,
                from: l,
                to: l,
            });
            if let Some(&next) = levels.get(i + 1) {
                segments.push(Segment {
                    kind: SegmentKind::Move,
                    start: t0 + dwell,
                    end: t0 + period,
                    from: l,
                    to: next,
                });
            }
        }
        Ok(Steps {
            levels,
            dwell,
            move_time,
            segments,
        })
    }

    /// `n ≥ 1` levels, the first 0 and the others uniform on `[−amplitude, amplitude]` (m), from
    /// `seed`.
    pub fn random(seed: u64, n: usize, amplitude: f64, dwell: f64, move_time: f64) -> Result<Self> {
        non_negative("trajectory.amplitude", amplitude)?;
        let mut rng = Xoshiro256StarStar::seed_from_u64(seed);
        let levels = (0..n)
            .map(|i| {
                if i == 0 {
                    0.0
                } else {
                    rng.uniform(-amplitude, amplitude)
                }
            })
            .collect();
        Self::new(levels, dwell, move_time)
    }

    /// The dwell and move segments, in time order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// The time at which the last dwell ends (s).
    pub fn duration(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.end)
    }

    fn locate(&self, t: f64) -> (f64, f64, f64) {
        // (level, next level, σ ∈ [0,1] along the move or 0 while dwelling)
        let period = self.dwell + self.move_time;
        let n = self.levels.len();
        if t <= 0.0 {
            return (self.levels[0], self.levels[0], 0.0);
        }
        let i = (t / period).floor() as usize;
        if i >= n {
            return (self.levels[n - 1], self.levels[n - 1], 0.0);
        }
        let tau = t - i as f64 * period;
        if tau < self.dwell || i + 1 == n {
            (self.levels[i], self.levels[i], 0.0)
        } else {
            let sigma = ((tau - self.dwell) / self.move_time).min(1.0);
            (self.levels[i], self.levels[i + 1], sigma)
        }
    }

    /// `x(t)` (m).
    pub fn position(&self, t: f64) -> f64 {
        let (a, b, s) = self.locate(t);
        a + (b - a) * s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
    }

    /// `ẋ(t)` (m/s).
    pub fn velocity(&self, t: f64) -> f64 {
        let (a, b, s) = self.locate(t);
        (b - a) / self.move_time * 30.0 * s * s * (1.0 - s) * (1.0 - s)
    }
}

/// A sampled trajectory `(t_i, x_i)`, `t` strictly increasing, linearly interpolated and held
/// constant before the first and after the last sample.
#[derive(Debug, Clone, PartialEq)]
pub struct Samples {
    t: Vec<f64>,
    x: Vec<f64>,
}

impl Samples {
    /// From vectors; errors unless equal non-zero lengths, finite, `t` strictly increasing.
    pub fn new(t: Vec<f64>, x: Vec<f64>) -> Result<Self> {
        if t.len() != x.len() || t.is_empty() {
            return Err(SimError::Invalid(format!(
                "a sampled trajectory needs equal, non-zero numbers of times and positions \
                 (got {} and {})",
                t.len(),
                x.len()
            )));
        }
        for i in 0..t.len() {
            check(&format!("t[{i}]"), t[i], true, "")?;
            check(&format!("x[{i}]"), x[i], true, "")?;
            if i > 0 && t[i] <= t[i - 1] {
                return Err(SimError::Parameter {
                    key: format!("t[{i}]"),
                    value: t[i],
                    problem: format!("times must increase strictly (previous {})", t[i - 1]),
                });
            }
        }
        Ok(Samples { t, x })
    }

    /// Parse a CSV trajectory: header line `t,x` (s, m), then one `t,x` pair per line, times
    /// strictly increasing, numbers finite; `\r\n` line ends and spaces around fields are
    /// accepted, blank lines only at the end. Errors name `file` and the 1-based line.
    pub fn parse_csv(text: &str, file: &str) -> Result<Self> {
        let err = |line: usize, problem: String| SimError::Csv {
            file: file.to_string(),
            line,
            problem,
        };
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let mut lines = text.lines().enumerate();
        match lines.next() {
            Some((_, h)) => {
                let fields: Vec<&str> = h.split(',').map(str::trim).collect();
                if fields != ["t", "x"] {
                    return Err(err(
                        1,
                        format!("the header must be `t,x`, found `{}`", h.trim()),
                    ));
                }
            }
            None => return Err(err(1, "empty file: expected the header `t,x`".into())),
        }
        let (mut t, mut x) = (Vec::new(), Vec::new());
        let mut blank_at: Option<usize> = None;
        for (i, line) in lines {
            let n = i + 1;
            if line.trim().is_empty() {
                blank_at.get_or_insert(n);
                continue;
            }
            if let Some(b) = blank_at {
                return Err(err(b, "blank line inside the data".into()));
            }
            let fields: Vec<&str> = line.split(',').map(str::trim).collect();
            if fields.len() != 2 {
                return Err(err(
                    n,
                    format!("expected 2 fields `t,x`, found {}", fields.len()),
                ));
            }
            let mut vals = [0.0; 2];
            for (k, (name, f)) in ["t", "x"].iter().zip(&fields).enumerate() {
                let v: f64 = f
                    .parse()
                    .map_err(|_| err(n, format!("{name} = `{f}` is not a number")))?;
                if !v.is_finite() {
                    return Err(err(n, format!("{name} = `{f}` is not finite")));
                }
                vals[k] = v;
            }
            if let Some(&prev) = t.last() {
                if vals[0] <= prev {
                    return Err(err(
                        n,
                        format!("t = {} does not increase (previous t = {prev})", vals[0]),
                    ));
                }
            }
            t.push(vals[0]);
            x.push(vals[1]);
        }
        if t.is_empty() {
            return Err(err(2, "no data rows after the header".into()));
        }
        Ok(Samples { t, x })
    }

    /// Read and parse a CSV trajectory file (at most
    /// [`MAX_INPUT_BYTES`](teleop_lti::limits::MAX_INPUT_BYTES)).
    pub fn from_csv_file(path: &std::path::Path) -> Result<Self> {
        let name = path.display().to_string();
        let text = std::fs::File::open(path)
            .and_then(teleop_lti::limits::read_text)
            .map_err(|e| SimError::Io {
                file: name.clone(),
                message: e.to_string(),
            })?;
        Self::parse_csv(&text, &name)
    }

    /// The sample times (s).
    pub fn times(&self) -> &[f64] {
        &self.t
    }

    /// The sample positions (m).
    pub fn positions(&self) -> &[f64] {
        &self.x
    }

    /// Index `i` with `t_i ≤ t < t_{i+1}`, or `None` outside `[t_0, t_last)`.
    fn interval(&self, t: f64) -> Option<usize> {
        let n = self.t.len();
        if n < 2 || t < self.t[0] || t >= self.t[n - 1] {
            return None;
        }
        Some(self.t.partition_point(|&ti| ti <= t) - 1)
    }

    /// `x(t)` by linear interpolation (m).
    pub fn position(&self, t: f64) -> f64 {
        match self.interval(t) {
            Some(i) => {
                let s = (t - self.t[i]) / (self.t[i + 1] - self.t[i]);
                self.x[i] + s * (self.x[i + 1] - self.x[i])
            }
            None if t < self.t[0] => self.x[0],
            None => self.x[self.x.len() - 1],
        }
    }

    /// `ẋ(t)`: the slope of the interval containing `t` (0 outside the span).
    pub fn velocity(&self, t: f64) -> f64 {
        match self.interval(t) {
            Some(i) => (self.x[i + 1] - self.x[i]) / (self.t[i + 1] - self.t[i]),
            None => 0.0,
        }
    }
}

/// A desired trajectory of any kind.
#[derive(Debug, Clone, PartialEq)]
pub enum Trajectory {
    /// A constant position (m).
    Constant(f64),
    /// `offset + amplitude·sin(2π·frequency·t + phase)`.
    Sinusoid {
        /// Amplitude (m).
        amplitude: f64,
        /// Frequency (Hz).
        frequency: f64,
        /// Phase (rad).
        phase: f64,
        /// Offset (m).
        offset: f64,
    },
    /// Smooth random motion.
    Multisine(Multisine),
    /// Step-like moves.
    Steps(Steps),
    /// A sampled trajectory (CSV file).
    Samples(Samples),
}

impl Trajectory {
    /// `x(t)` (m).
    pub fn position(&self, t: f64) -> f64 {
        match self {
            Trajectory::Constant(x) => *x,
            Trajectory::Sinusoid {
                amplitude,
                frequency,
                phase,
                offset,
            } => offset + amplitude * (2.0 * PI * frequency * t + phase).sin(),
            Trajectory::Multisine(m) => m.position(t),
            Trajectory::Steps(s) => s.position(t),
            Trajectory::Samples(s) => s.position(t),
        }
    }

    /// `ẋ(t)` (m/s).
    pub fn velocity(&self, t: f64) -> f64 {
        match self {
            Trajectory::Constant(_) => 0.0,
            Trajectory::Sinusoid {
                amplitude,
                frequency,
                phase,
                ..
            } => {
                let w = 2.0 * PI * frequency;
                amplitude * w * (w * t + phase).cos()
            }
            Trajectory::Multisine(m) => m.velocity(t),
            Trajectory::Steps(s) => s.velocity(t),
            Trajectory::Samples(s) => s.velocity(t),
        }
    }

    /// The dwell/move segments of a step-like trajectory; empty for the others.
    pub fn segments(&self) -> &[Segment] {
        match self {
            Trajectory::Steps(s) => s.segments(),
            _ => &[],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central-difference derivative check of `velocity` against `position`.
    fn check_velocity(tr: &Trajectory, t_end: f64) {
        let h = 1e-6;
        for i in 1..200 {
            let t = t_end * i as f64 / 200.0;
            let num = (tr.position(t + h) - tr.position(t - h)) / (2.0 * h);
            let v = tr.velocity(t);
            assert!(
                (num - v).abs() < 1e-5 * (1.0 + v.abs()),
                "t = {t}: {num} vs {v}"
            );
        }
    }

    #[test]
    fn multisine_starts_at_zero_has_the_rms_and_is_reproducible() {
        let (rms, lo, hi) = (0.03, 0.05, 0.5);
        let m = Multisine::random(3, rms, lo, hi, 20).unwrap();
        assert_eq!(m, Multisine::random(3, rms, lo, hi, 20).unwrap());
        assert_ne!(m, Multisine::random(4, rms, lo, hi, 20).unwrap());
        assert!(m.position(0.0).abs() < 1e-15);
        // Over the common period 1/Δf = (n − 1)/(f_hi − f_lo) = 42.2 s… use 20 periods' worth of
        // samples: the variance equals n·a²/2 = rms² to sampling error.
        let (dt, n) = (0.01, 200_000);
        let xs: Vec<f64> = (0..n).map(|k| m.position(k as f64 * dt)).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(
            (var.sqrt() - rms).abs() < 0.02 * rms,
            "{} vs {rms}",
            var.sqrt()
        );
        // Band-limited: |ẋ| ≤ a Σ ω_i.
        let bound = m.component_amplitude() * m.omegas().iter().sum::<f64>();
        for k in 0..10_000 {
            assert!(m.velocity(k as f64 * 0.1).abs() <= bound);
        }
        check_velocity(&Trajectory::Multisine(m), 30.0);
        assert!(Multisine::random(0, 0.01, 0.5, 0.1, 3).is_err());
    }

    #[test]
    fn steps_levels_segments_and_minimum_jerk() {
        let s = Steps::new(vec![0.0, 0.02, -0.01], 2.0, 0.5).unwrap();
        let seg = s.segments();
        assert_eq!(seg.len(), 5);
        assert_eq!(seg[1].kind, SegmentKind::Move);
        assert_eq!(
            (seg[1].start, seg[1].end, seg[1].from, seg[1].to),
            (2.0, 2.5, 0.0, 0.02)
        );
        assert_eq!((seg[4].start, seg[4].end), (5.0, 7.0));
        assert_eq!(s.duration(), 7.0);
        assert_eq!(s.position(1.0), 0.0);
        assert!((s.position(2.25) - 0.01).abs() < 1e-15); // half-way by symmetry
        assert!((s.position(3.0) - 0.02).abs() < 1e-15);
        assert!((s.position(100.0) + 0.01).abs() < 1e-15);
        // Peak velocity of a minimum-jerk move: 1.875 Δ/T at mid-move.
        assert!((s.velocity(2.25) - 1.875 * 0.02 / 0.5).abs() < 1e-12);
        assert_eq!(s.velocity(1.0), 0.0);
        let tr = Trajectory::Steps(s);
        check_velocity(&tr, 7.0);
        assert_eq!(tr.segments().len(), 5);
        let r = Steps::random(1, 6, 0.05, 1.0, 0.2).unwrap();
        assert_eq!(r.segments()[0].from, 0.0);
        assert!(r.segments().iter().all(|g| g.to.abs() <= 0.05));
    }

    #[test]
    fn sinusoid_values() {
        let tr = Trajectory::Sinusoid {
            amplitude: 0.01,
            frequency: 0.5,
            phase: 0.0,
            offset: 0.1,
        };
        assert!((tr.position(0.5) - 0.11).abs() < 1e-15);
        assert!((tr.velocity(0.0) - 0.01 * PI).abs() < 1e-15);
        check_velocity(&tr, 4.0);
    }

    #[test]
    fn csv_reader_accepts_good_files_and_names_lines_of_bad_ones() {
        let s = Samples::parse_csv("t,x\r\n0,0\r\n1, 0.5\n2,0.25\n\n", "a.csv").unwrap();
        assert_eq!(s.times(), &[0.0, 1.0, 2.0]);
        assert_eq!(s.position(0.5), 0.25);
        assert_eq!(s.position(1.5), 0.375);
        assert_eq!(s.position(-1.0), 0.0);
        assert_eq!(s.position(5.0), 0.25);
        assert_eq!(s.velocity(1.5), -0.25);
        assert_eq!(s.velocity(3.0), 0.0);
        let cases = [
            ("", 1, "empty file"),
            ("time,x\n0,0\n", 1, "header"),
            ("t,x\n", 2, "no data"),
            ("t,x\n0,0\n1\n", 3, "2 fields"),
            ("t,x\n0,0\n1,2,3\n", 3, "2 fields"),
            ("t,x\n0,abc\n", 2, "x = `abc`"),
            ("t,x\n0,0\n0,1\n", 3, "does not increase"),
            ("t,x\n0,0\n\n1,1\n", 3, "blank line"),
            ("t,x\n0,inf\n", 2, "not finite"),
        ];
        for (text, line, what) in cases {
            let e = Samples::parse_csv(text, "traj.csv").unwrap_err();
            match &e {
                SimError::Csv {
                    file,
                    line: l,
                    problem,
                } => {
                    assert_eq!(file, "traj.csv");
                    assert_eq!(*l, line, "{text:?}: {e}");
                    assert!(problem.contains(what), "{text:?}: {e}");
                }
                other => panic!("{other:?}"),
            }
        }
        let e = Samples::from_csv_file(std::path::Path::new("/nonexistent/x.csv")).unwrap_err();
        assert!(e.to_string().starts_with("/nonexistent/x.csv"), "{e}");
    }
}
