//! The limits on every size a user's input can drive, in one place.
//!
//! A size read from a file or an option (a delay in steps, a simulated duration in steps, a
//! number of Monte Carlo runs, of grid or frequency points, a system's order, the bytes of an
//! input file) is checked against its limit here *before* anything is allocated, so that no
//! input can make teleop abort on an allocation or overflow a count; a size over its limit is
//! bad input (exit 2) with a message that states the limit. docs/README.md lists these limits
//! under "Limits" (a test there keeps the two in step).

use std::io::Read;

/// The most steps a simulation may take (`duration / dt`). A run keeps every sample of about
/// ten signals: 2·10⁶ steps ≈ 180 MB.
pub const MAX_SIMULATION_STEPS: f64 = 2e6;

/// The longest delay, in steps of the simulation (or of the sampled loop), that a delay line
/// may hold: 10⁶ steps (1000 s at the 1 ms step of the human-loop engine). A delay line keeps
/// one packet per step in flight.
pub const MAX_DELAY_STEPS: f64 = 1e6;

/// The longest channel delay of a sampled scenario, in sampling periods: each period of delay
/// adds two states (one per direction) to the sampled loop, whose eigenvalues every analysis
/// computes densely.
pub const MAX_SAMPLED_DELAY_PERIODS: usize = 200;

/// The longest input delay, in samples, that a discretisation realises exactly (one state per
/// sample: the discretised system's order grows by this much).
pub const MAX_DELAY_SAMPLES: usize = 10_000;

/// The most points of a frequency grid (`--w`, a scenario's `[grid]`, `--grid`).
pub const MAX_GRID_POINTS: usize = 1_000_000;

/// The most Monte Carlo runs of a population experiment (`--runs`).
pub const MAX_RUNS: usize = 1_000_000;

/// The most cells of a quantitative-comparison sweep (configurations × N_m × N_s; each cell
/// is a synthesis of seconds).
pub const MAX_QC_CELLS: usize = 100_000;

/// The largest order (number of states, or degree of a denominator) of a system read from a
/// file, and the most inputs or outputs it may have: dense factorisations take order² memory
/// and order³ time.
pub const MAX_ORDER: usize = 2000;

/// The largest input file (or standard input) read, in bytes: 64 MiB.
pub const MAX_INPUT_BYTES: u64 = 64 << 20;

/// Read all of `reader` as UTF-8 text, but no more than [`MAX_INPUT_BYTES`]: a longer input (a
/// device such as `/dev/zero`, a runaway pipe) is an error of kind
/// [`std::io::ErrorKind::InvalidData`] whose message states the limit, not an allocation abort.
pub fn read_text(reader: impl Read) -> std::io::Result<String> {
    let mut bytes = Vec::new();
    reader.take(MAX_INPUT_BYTES + 1).read_to_end(&mut bytes)?;
    if bytes.len() as u64 > MAX_INPUT_BYTES {
        return Err(std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "more than {} MiB of input; at most {} MiB are read",
                MAX_INPUT_BYTES >> 20,
                MAX_INPUT_BYTES >> 20
            ),
        ));
    }
    String::from_utf8(bytes).map_err(|e| {
        std::io::Error::new(
            std::io::ErrorKind::InvalidData,
            format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ),
        )
    })
}

/// A polynomial of `coefficients` coefficients (a numerator or denominator read from a file)
/// checked against [`MAX_ORDER`]: `Err` with a message that states the limit.
pub fn check_coefficients(coefficients: usize) -> Result<(), String> {
    if coefficients > MAX_ORDER + 1 {
        return Err(format!(
            "{coefficients} coefficients; at most {} (order {MAX_ORDER}) are allowed",
            MAX_ORDER + 1
        ));
    }
    Ok(())
}

/// A count of steps `ratio` (a duration or delay divided by a step, any f64) checked against
/// `limit` before it is converted to an integer: `None` if it is larger (or NaN), else the
/// ratio rounded.
pub fn steps(ratio: f64, limit: f64) -> Option<usize> {
    if ratio.is_nan() || ratio > limit {
        return None;
    }
    Some(ratio.max(0.0).round() as usize)
}

/// The message for `value` s that is `value / dt` steps of `dt` s, over `limit` steps: "1e300 s
/// is 1e303 steps of 0.001 s; at most 1000000 steps (1000 s) are allowed".
pub fn steps_message(value: f64, dt: f64, limit: f64) -> String {
    use crate::error::compact;
    format!(
        "{} s is {} steps of {} s; at most {} steps ({} s) are allowed",
        compact(value),
        compact(value / dt),
        compact(dt),
        compact(limit),
        compact(limit * dt)
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hardening_class3_input_is_read_up_to_the_limit_only() {
        // an endless reader (as /dev/zero) stops at the limit with a message that says it
        let e = read_text(std::io::repeat(b'a')).unwrap_err();
        assert_eq!(e.kind(), std::io::ErrorKind::InvalidData);
        assert!(e.to_string().contains("at most 64 MiB"), "{e}");
        assert_eq!(read_text(&b"x = 1\n"[..]).unwrap(), "x = 1\n");
        let bad = read_text(&[b'a', 0xff, b'b'][..]).unwrap_err();
        assert!(bad.to_string().contains("offset 1"), "{bad}");
    }

    #[test]
    fn hardening_class3_polynomial_orders_are_bounded() {
        assert!(check_coefficients(MAX_ORDER + 1).is_ok());
        let e = check_coefficients(MAX_ORDER + 2).unwrap_err();
        assert_eq!(
            e,
            "2002 coefficients; at most 2001 (order 2000) are allowed"
        );
    }

    #[test]
    fn hardening_class3_step_counts_are_checked_before_conversion() {
        assert_eq!(steps(20.0, MAX_DELAY_STEPS), Some(20));
        assert_eq!(steps(MAX_DELAY_STEPS, MAX_DELAY_STEPS), Some(1_000_000));
        assert_eq!(steps(1e303, MAX_DELAY_STEPS), None);
        assert_eq!(steps(f64::NAN, MAX_DELAY_STEPS), None);
        assert_eq!(steps(f64::INFINITY, MAX_DELAY_STEPS), None);
        assert_eq!(
            steps_message(1e300, 1e-3, MAX_DELAY_STEPS),
            "1e300 s is 1e303 steps of 0.001 s; at most 1000000 steps (1000 s) are allowed"
        );
    }
}
