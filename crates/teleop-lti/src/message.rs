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

/// The reason of a syntax error on one line: the parser's `message` (lines joined by "; "), or,
/// when the parser gives none, what is at byte `offset` of `text` — a control character, the
/// end of the file, or the character that cannot start anything there — so that no error ends
/// with a colon and nothing after it.
pub fn syntax_reason(message: &str, text: &str, offset: Option<usize>) -> String {
    let msg: Vec<&str> = message
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .collect();
    if !msg.is_empty() {
        return msg.join("; ");
    }
    let at = offset.map(|o| o.min(text.len()));
    let next = at
        .and_then(|o| text.get(o..))
        .and_then(|r| r.chars().next());
    match next {
        _ if at == Some(text.len()) => {
            "the file ends early (a value, a closing quote or bracket is missing)".into()
        }
        Some(c) if c.is_control() && !matches!(c, '\n' | '\t' | '\r') => format!(
            "control character U+{:04X} is not allowed (not even in a comment or a string)",
            c as u32
        ),
        Some('\n') => "the line ends where a value is expected".into(),
        Some('\r') => "a carriage return (U+000D) must be followed by a line feed".into(),
        Some(c) => format!("{} cannot stand here (invalid syntax)", key(&c.to_string())),
        None => "invalid syntax".into(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hardening_class8_syntax_errors_have_a_reason() {
        assert_eq!(
            syntax_reason("expected `=`\n", "a b", Some(2)),
            "expected `=`"
        );
        let text = "delay =";
        assert!(syntax_reason("", text, Some(7)).contains("ends early"));
        assert!(syntax_reason("", "# a \u{1b} b", Some(4)).contains("U+001B"));
        assert!(syntax_reason("", "x = \n", Some(4)).contains("line ends"));
        assert!(syntax_reason("", "x = ?", Some(4)).contains("? cannot stand here"));
        assert_eq!(syntax_reason("", "x", None), "invalid syntax");
    }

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
