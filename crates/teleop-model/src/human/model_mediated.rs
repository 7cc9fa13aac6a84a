//! Model-mediated human teleoperation (seed 000 §II-D3, eqs (26)–(34)).
//!
//! The operator side renders a local model of the environment (seed 000 eq. (26), the mesh
//! surface at x = 0, docs/seed-notes.md "Model-mediated law"):
//!
//! ```text
//!   f_h = −b̂_e ẋ_o − k̂_e x_o,
//! ```
//!
//! with no signal returned from the novice; the novice side keeps the law of eq. (8) with the
//! operator signals and the rendered force f_h delayed by τ:
//!
//! ```text
//!   ẋ_ν = ẋ_o(t−τ) + k_pn (x_o(t−τ) − x_n) + k_fn (f_h(t−τ) − f_n).
//! ```
//!
//! M, MP and MFP are this diagram with `k_pn = k_fn = 0`, `k_fn = 0`, and both gains free.
//!
//! ## The two-port
//! With `E = e^{−sτ}`, `Ẑ = b̂_e s + k̂_e`, the diagram gives
//!
//! ```text
//!   h11 = −Ẑ/s = −(b̂_e + k̂_e/s),   h12 = 0,
//!   h21 = −E (s + k_pn − k_fn Ẑ) / (G_n⁻¹ s + k_pn),
//!   h22 = k_fn s / (G_n⁻¹ s + k_pn).
//! ```
//!
//! Terminated by the environment `f_n = −(b_e s + k_e) x_n = −Z x_n`, this yields
//!
//! ```text
//!   V_n/V_o = (s + k_pn − k_fn Ẑ) / (s + (k_pn − k_fn Z) G_n) · G_n E,
//!   F_n/F_h = (Z/Ẑ) · V_n/V_o,
//! ```
//!
//! whose `s → 0` limit is seed 000 eq. (34) as printed,
//! `f_n/f_h = (k_e/k̂_e)(k_pn − k_fn k̂_e)/(k_pn − k_fn k_e)`. **Eqs (30)–(32) as printed** are
//! the result of substituting the law in *position* form `x_ν = x_o(t−τ) + k_pn(…) + k_fn(…)`
//! (the "1 +" terms) instead of eq. (8); they agree with the diagram only when
//! `k_pn = k_fn = 0` (and eq. (32) also drops the G_n of eq. (31)'s denominator). The velocity
//! form used here is the one of eq. (8), the units of `k_pn` (1/s) and `k_fn` (m/(N·s)), eq. (34)
//! and the remark that `k_pn = 0` gives unit steady-state force gain; the tests of
//! `tests/seed000.rs` show both.
//!
//! ## Eq. (33), the "ideal" hybrid matrix
//! Eq. (33), `H = [[0, e^{sτ}], [−e^{−sτ}, 0]]`, is **not** the hybrid matrix of this causal
//! diagram (whose `h12 = 0`: the rendered force does not depend on f_n). It re-expresses the
//! terminated relations when `G_n = 1` and the estimate is exact (`Ẑ = Z`): then
//! `v_n = E v_o` and `f_n = −Z x_n = −Z E x_o = E f_h`, and solving the latter for the operator
//! force, `f_h = e^{sτ} f_n`, puts the *advance* `e^{sτ}` in h12 — a non-causal operator that
//! only describes signals on which the termination holds. Its scattering matrix
//! (seed 000 eq. (36)) is `[[0, e^{sτ}], [e^{−sτ}, 0]]`, of norm 1 at every frequency and delay.

use super::law::{add_forward_channel, gain_block, novice_block, novice_law};
use crate::error::Result;
use crate::params::{EnvironmentEstimate, HumanGains, Novice};
use teleop_lti::{DelayInterconnect, Ss};

/// The local environment model, seed 000 eq. (26): `f_h = −k̂_e x_o − b̂_e ẋ_o`, a gain block
/// from `[x_o, v_o]` to `f_h`.
pub fn local_model(e: &EnvironmentEstimate) -> Result<Ss> {
    gain_block("f_h", &[("x_o", -e.k_e_hat), ("v_o", -e.b_e_hat)])
}

/// The model-mediated diagram between the operator port (consumes `x_o`, `v_o`; produces
/// `f_h`) and the novice port (consumes `f_n`; produces `x_n`, `v_n`, `x_nu`): local model,
/// operator→novice channel, novice-side law and novice.
pub(crate) fn model_mediated_diagram(
    n: &Novice,
    g: &HumanGains,
    e: &EnvironmentEstimate,
    tau: f64,
) -> Result<DelayInterconnect> {
    let mut ic = DelayInterconnect::new();
    ic.add(&local_model(e)?)
        .add(&novice_law(g)?)
        .add(&novice_block(n)?);
    add_forward_channel(&mut ic, tau)?;
    Ok(ic)
}
