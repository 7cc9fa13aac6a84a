//! `f64` fields of the sweep's cell files that may be infinite.
//!
//! JSON has no infinity: `serde_json` writes `f64::INFINITY` as `null`, which does not read
//! back as a number, so a cell whose μ is ∞ (an infeasible synthesis, [`crate::tdpo::trial`])
//! failed to load and was recomputed on every resume. These `#[serde(with = "...")]` modules
//! write a finite value as a JSON number (exact: the workspace enables `serde_json`'s
//! `float_roundtrip`) and a non-finite one as the string `"inf"`, `"-inf"` or `"nan"`.

use serde::de::Error;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

#[derive(Serialize, Deserialize)]
#[serde(untagged)]
enum Repr {
    Number(f64),
    Word(String),
}

fn to_repr(x: f64) -> Repr {
    if x.is_finite() {
        Repr::Number(x)
    } else if x.is_nan() {
        Repr::Word("nan".into())
    } else if x > 0.0 {
        Repr::Word("inf".into())
    } else {
        Repr::Word("-inf".into())
    }
}

fn from_repr<E: Error>(r: Repr) -> Result<f64, E> {
    match r {
        Repr::Number(x) => Ok(x),
        Repr::Word(w) => match w.as_str() {
            "inf" => Ok(f64::INFINITY),
            "-inf" => Ok(f64::NEG_INFINITY),
            "nan" => Ok(f64::NAN),
            _ => Err(E::custom(format!(
                "expected a number, \"inf\", \"-inf\" or \"nan\", got {}",
                teleop_lti::message::key(&w)
            ))),
        },
    }
}

/// An `f64` that may be infinite.
pub mod any {
    use super::*;

    /// Serialize (see the [module documentation](super)).
    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        to_repr(*x).serialize(s)
    }

    /// Deserialize (see the [module documentation](super)).
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        from_repr(Repr::deserialize(d)?)
    }
}

/// An `Option<f64>` whose value may be infinite (`None` is `null`).
pub mod option {
    use super::*;

    /// Serialize (see the [module documentation](super)).
    pub fn serialize<S: Serializer>(x: &Option<f64>, s: S) -> Result<S::Ok, S::Error> {
        x.map(to_repr).serialize(s)
    }

    /// Deserialize (see the [module documentation](super)).
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Option<f64>, D::Error> {
        Option::<Repr>::deserialize(d)?.map(from_repr).transpose()
    }
}
