//! Numbers and keys as they appear in messages to people.
//!
//! An error or a note shows a number with [`crate::error::compact`], a count with [`count`] and
//! a key with [`key`] (truncated to a readable length, one line), so that no message echoes a
//! 40 KB key or prints a number with 300 digits. Results are printed by their own formatters;
//! this module is only for text that explains.

/// The longest key (in characters) a message shows before it is shortened with `…`.
pub const MAX_KEY_CHARS: usize = 60;

/// An integer count in a message; `u64::MAX`/`usize::MAX` (a saturated conversion) is shown as
/// "more than 1.8e19" rather than as its twenty digits.
pub fn count(n: u64) -> String {
    if n == u64::MAX {
        "more than 1.8e19".to_owned()
    } else if n >= 10_000_000_000 {
        crate::error::compact(n as f64)
    } else {
        n.to_string()
    }
}

/// `key` shortened to at most [`MAX_KEY_CHARS`] characters (with `…` in the middle), with
/// control characters shown as `\u{..}` escapes so a message stays on one line.
pub fn key(key: &str) -> String {
    let escaped: String = key
        .chars()
        .flat_map(|c| {
            if c.is_control() {
                format!("\\u{{{:x}}}", c as u32).chars().collect::<Vec<_>>()
            } else {
                vec![c]
            }
        })
        .collect();
    let n = escaped.chars().count();
    if n <= MAX_KEY_CHARS {
        return escaped;
    }
    let head: String = escaped.chars().take(MAX_KEY_CHARS / 2).collect();
    let tail: String = escaped.chars().skip(n - (MAX_KEY_CHARS / 2 - 1)).collect();
    format!("{head}…{tail}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn saturated_counts_are_not_twenty_digits() {
        assert_eq!(count(u64::MAX), "more than 1.8e19");
        assert_eq!(count(4_294_967_297), "4294967297");
        assert_eq!(count(1 << 40), "1.099511628e12");
        assert_eq!(count(1000), "1000");
    }

    #[test]
    fn keys_are_truncated_and_one_line() {
        let long = "k".repeat(40_000);
        let k = key(&long);
        assert_eq!(k.chars().count(), MAX_KEY_CHARS);
        assert_eq!(key("a\nb"), "a\\u{a}b");
        assert_eq!(key("channel.delay"), "channel.delay");
    }
}
