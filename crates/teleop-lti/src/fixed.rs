//! Fixed-length lists in input files (`serde` feature).
//!
//! `serde` reads a `[T; N]` from a sequence by taking its first `N` elements; whether the
//! sequence may be longer is left to the format, and TOML (`toml` 0.8) ignores the rest, so
//! `gain_range = [0.01, 100.0, 5.0]` would be read as `[0.01, 100.0]` without a word. These
//! functions, for `#[serde(deserialize_with = "...")]`, read the whole list and accept exactly
//! `N` elements, else the error names the length found and the length allowed (the format adds
//! the line; the caller's message the file and key).

use serde::de::{Deserialize, Deserializer, Error};

/// What a list of `n` elements should look like, for the error message.
fn expected(n: usize) -> String {
    match n {
        2 => "a list of exactly 2 numbers [lo, hi]".into(),
        n => format!("a list of exactly {n} numbers"),
    }
}

fn exact<E: Error, T, const N: usize>(v: Vec<T>) -> Result<[T; N], E> {
    let len = v.len();
    <[T; N]>::try_from(v).map_err(|_| E::invalid_length(len, &expected(N).as_str()))
}

/// A list of exactly `N` elements.
pub fn array<'de, D, T, const N: usize>(d: D) -> Result<[T; N], D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    exact(Vec::<T>::deserialize(d)?)
}

/// An optional list of exactly `N` elements (use with `#[serde(default)]`).
pub fn option_array<'de, D, T, const N: usize>(d: D) -> Result<Option<[T; N]>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Option::<Vec<T>>::deserialize(d)?.map(exact).transpose()
}

/// A list of lists of exactly `N` elements each (rows of a table with `N` columns).
pub fn vec_of_arrays<'de, D, T, const N: usize>(d: D) -> Result<Vec<[T; N]>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    Vec::<Vec<T>>::deserialize(d)?
        .into_iter()
        .map(exact)
        .collect()
}

#[cfg(test)]
mod tests {
    #[derive(serde::Deserialize, Debug)]
    struct Probe {
        #[serde(deserialize_with = "super::array")]
        pair: [f64; 2],
        #[serde(default, deserialize_with = "super::option_array")]
        maybe: Option<[f64; 3]>,
        #[serde(default, deserialize_with = "super::vec_of_arrays")]
        rows: Vec<[f64; 4]>,
    }

    #[test]
    fn hardening_class7_fixed_lists_reject_other_lengths() {
        let ok: Probe = serde_json::from_str(r#"{"pair": [1, 2], "maybe": [1, 2, 3]}"#).unwrap();
        assert_eq!(ok.pair, [1.0, 2.0]);
        assert_eq!(ok.maybe, Some([1.0, 2.0, 3.0]));
        assert!(ok.rows.is_empty());
        for bad in [
            r#"{"pair": [1, 2, 3]}"#,
            r#"{"pair": [1]}"#,
            r#"{"pair": []}"#,
            r#"{"pair": [1, 2], "maybe": [1, 2, 3, 4]}"#,
            r#"{"pair": [1, 2], "rows": [[1, 2, 3, 4], [1, 2, 3]]}"#,
        ] {
            let e = serde_json::from_str::<Probe>(bad).unwrap_err().to_string();
            assert!(
                e.contains("invalid length") && e.contains("exactly"),
                "{bad}: {e}"
            );
        }
        let e = serde_json::from_str::<Probe>(r#"{"pair": [1, 2, 3]}"#)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("invalid length 3") && e.contains("[lo, hi]"),
            "{e}"
        );
        // TOML is the format that ignored the extra element of a plain [f64; 2]
        let e = toml::from_str::<Probe>("pair = [0.01, 100.0, 5.0]\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("invalid length 3"), "{e}");
        let ok: Probe = toml::from_str("pair = [0.01, 100.0]\nrows = [[1, 2, 3, 4]]\n").unwrap();
        assert_eq!(ok.rows, vec![[1.0, 2.0, 3.0, 4.0]]);
    }
}
