//! The blocks of seed 000's general law, eqs (7)–(12), and of the novice, eq. (1), as named
//! signal blocks for [`teleop_lti::DelayInterconnect`].
//!
//! Signals (SI units):
//!
//! | name      | meaning                                                        |
//! |-----------|----------------------------------------------------------------|
//! | `x_o`, `v_o` | operator (haptic-device) position x_o, m, and velocity ẋ_o, m/s |
//! | `f_h`     | haptic-device force on the operator, N                          |
//! | `xdot_nu` | commanded virtual-tool velocity ẋ_ν, m/s                        |
//! | `x_nu`    | virtual-tool position x_ν, m                                     |
//! | `x_n`, `v_n` | novice position x_n, m, and velocity ẋ_n, m/s                |
//! | `f_n`     | novice (environment) force f_n, N                               |
//! | `x_o_d`, `v_o_d`, `f_h_d` | operator-side signals after the operator→novice delay τ |
//! | `x_n_d`, `v_n_d`, `f_n_d` | novice-side signals after the novice→operator delay τ   |
//!
//! The general law with delays, seed 000 eqs (11)–(12), with the force sent to the novice being
//! the haptic-device force f_h (eq. (8) and docs/seed-notes.md, not the operator's own force f_o of
//! the appendix):
//!
//! ```text
//!   f_h(t)  = k_fo f_n(t−τ) + k_po (x_n(t−τ) − x_o(t)) + k_do (ẋ_n(t−τ) − ẋ_o(t))
//!   ẋ_ν(t)  = ẋ_o(t−τ) + k_pn (x_o(t−τ) − x_n(t)) + k_fn (f_h(t−τ) − f_n(t))
//! ```

use crate::error::Result;
use crate::params::{HumanGains, Novice};
use teleop_lti::{DelayInterconnect, Mat, Ss, TimeDomain};

/// A static summing gain `output = Σ cᵢ · inputᵢ` with named inputs (one row of `D`).
pub fn gain_block(output: &str, terms: &[(&str, f64)]) -> Result<Ss> {
    let d = Mat::from_fn(1, terms.len(), |_, j| terms[j].1);
    let names: Vec<&str> = terms.iter().map(|t| t.0).collect();
    Ok(Ss::gain(d, TimeDomain::Continuous)?
        .with_input_names(&names)?
        .with_output_names(&[output])?)
}

/// The novice tracking the virtual tool, seed 000 eq. (1) in the state form of eq. (37):
/// input `xdot_nu`, states `[x_nu, x_n, v_n]`, outputs `[x_n, v_n, x_nu]`,
///
/// ```text
///   ẋ_ν = xdot_nu,   ẋ_n = v_n,
///   m_n v̇_n = k_n (x_ν − x_n) + b_n (ẋ_ν − v_n),
/// ```
///
/// so that `X_n = G_n X_ν` with `G_n = (b_n s + k_n)/(m_n s² + b_n s + k_n)`. The outputs are
/// states (no feedthrough), so no loop through the novice is algebraic.
pub fn novice_block(n: &Novice) -> Result<Ss> {
    let (m, b, k) = (n.m_n, n.b_n, n.k_n);
    Ok(Ss::from_rows(
        &[
            vec![0.0, 0.0, 0.0],
            vec![0.0, 0.0, 1.0],
            vec![k / m, -k / m, -b / m],
        ],
        &[vec![1.0], vec![0.0], vec![b / m]],
        &[
            vec![0.0, 1.0, 0.0],
            vec![0.0, 0.0, 1.0],
            vec![1.0, 0.0, 0.0],
        ],
        &[],
        TimeDomain::Continuous,
    )?
    .with_input_names(&["xdot_nu"])?
    .with_output_names(&["x_n", "v_n", "x_nu"])?
    .with_state_names(&["x_nu", "x_n", "v_n"])?)
}

/// The novice-side law, seed 000 eqs (8), (12), (22), (24):
/// `ẋ_ν = ẋ_o(t−τ) + k_pn (x_o(t−τ) − x_n) + k_fn (f_h(t−τ) − f_n)`, a gain block from
/// `[v_o_d, x_o_d, x_n, f_h_d, f_n]` to `xdot_nu`. Shared by the general and the
/// model-mediated architectures.
pub fn novice_law(g: &HumanGains) -> Result<Ss> {
    gain_block(
        "xdot_nu",
        &[
            ("v_o_d", 1.0),
            ("x_o_d", g.k_pn),
            ("x_n", -g.k_pn),
            ("f_h_d", g.k_fn),
            ("f_n", -g.k_fn),
        ],
    )
}

/// The operator-side force law of the general architecture, seed 000 eqs (7), (11):
/// `f_h = k_fo f_n(t−τ) + k_po (x_n(t−τ) − x_o) + k_do (ẋ_n(t−τ) − ẋ_o)`, a gain block from
/// `[f_n_d, x_n_d, x_o, v_n_d, v_o]` to `f_h`.
pub fn operator_force_law(g: &HumanGains) -> Result<Ss> {
    gain_block(
        "f_h",
        &[
            ("f_n_d", g.k_fo),
            ("x_n_d", g.k_po),
            ("x_o", -g.k_po),
            ("v_n_d", g.k_do),
            ("v_o", -g.k_do),
        ],
    )
}

/// The operator→novice channel: `x_o`, `v_o`, `f_h` delayed by `tau` to `x_o_d`, `v_o_d`,
/// `f_h_d` (seed 000 eqs (11)–(12) and docs/seed-notes.md "f_h to novice").
pub(crate) fn add_forward_channel(ic: &mut DelayInterconnect, tau: f64) -> Result<()> {
    ic.delay("x_o", "x_o_d", tau)?
        .delay("v_o", "v_o_d", tau)?
        .delay("f_h", "f_h_d", tau)?;
    Ok(())
}

/// The novice→operator channel: `x_n`, `v_n`, `f_n` delayed by `tau` to `x_n_d`, `v_n_d`,
/// `f_n_d`.
pub(crate) fn add_backward_channel(ic: &mut DelayInterconnect, tau: f64) -> Result<()> {
    ic.delay("x_n", "x_n_d", tau)?
        .delay("v_n", "v_n_d", tau)?
        .delay("f_n", "f_n_d", tau)?;
    Ok(())
}

/// The general architecture's diagram between the operator port (consumes `x_o`, `v_o`;
/// produces `f_h`) and the novice port (consumes `f_n`; produces `x_n`, `v_n`, `x_nu`):
/// operator force law, both channels, novice-side law and novice.
pub(crate) fn general_diagram(n: &Novice, g: &HumanGains, tau: f64) -> Result<DelayInterconnect> {
    let mut ic = DelayInterconnect::new();
    ic.add(&operator_force_law(g)?)
        .add(&novice_law(g)?)
        .add(&novice_block(n)?);
    add_forward_channel(&mut ic, tau)?;
    add_backward_channel(&mut ic, tau)?;
    Ok(ic)
}
