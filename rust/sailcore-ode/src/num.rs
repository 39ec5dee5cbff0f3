//! Compact printing of numbers in messages.
//!
//! Rust's `{}` for `f64` prints every digit of the shortest round-trip decimal *without* an
//! exponent, so `1e300` becomes 301 characters and `1e-300` a string of zeros.  Messages
//! reach users unchanged, so every number in an error message goes through [`Num`] (one
//! value) or [`compact_numbers`] (a message that may already hold numbers).

use std::fmt;

/// Display of an `f64` for messages: the shortest round-trip decimal (`0.266`, `-1`,
/// `12345.5`) when `1e-4 <= |x| < 1e6` or `x == 0`, otherwise the shortest round-trip in
/// exponent form (`1e300`, `2.5e-7`); `inf`, `-inf`, `NaN` as Rust prints them.
///
/// ```
/// use sailcore_ode::Num;
/// assert_eq!(Num(0.266).to_string(), "0.266");
/// assert_eq!(Num(1e300).to_string(), "1e300");
/// assert_eq!(Num(-2.5e-7).to_string(), "-2.5e-7");
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Num(pub f64);

impl fmt::Display for Num {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let x = self.0;
        let a = x.abs();
        if !x.is_finite() || x == 0.0 || (1e-4..1e6).contains(&a) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// Numeric tokens longer than this many characters are rewritten by [`compact_numbers`].
const LONG_NUMBER: usize = 16;

/// `s` with every decimal number longer than 16 characters (as `{}` prints 1e300 or
/// 1e-300) rewritten as [`Num`] prints it; shorter numbers, integers of up to 16 digits
/// and all other text are kept as they are.
///
/// ```
/// use sailcore_ode::compact_numbers;
/// let long = format!("got {} at index 3", 1e300);
/// assert_eq!(compact_numbers(&long), "got 1e300 at index 3");
/// assert_eq!(compact_numbers("t = 0.266 s, 12 steps"), "t = 0.266 s, 12 steps");
/// ```
pub fn compact_numbers(s: &str) -> String {
    let b = s.as_bytes();
    let mut out = String::with_capacity(s.len().min(256));
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let starts_number = c.is_ascii_digit() || (c == b'-' && b.get(i + 1).is_some_and(u8::is_ascii_digit));
        let after_word = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        if starts_number && !after_word {
            let mut j = i + 1;
            while j < b.len() && (b[j].is_ascii_digit() || b[j] == b'.') {
                j += 1;
            }
            // An exponent: e/E, an optional sign, digits.
            if j < b.len() && (b[j] == b'e' || b[j] == b'E') {
                let mut k = j + 1;
                if k < b.len() && (b[k] == b'-' || b[k] == b'+') {
                    k += 1;
                }
                if k < b.len() && b[k].is_ascii_digit() {
                    while k < b.len() && b[k].is_ascii_digit() {
                        k += 1;
                    }
                    j = k;
                }
            }
            let token = &s[i..j];
            match token.parse::<f64>() {
                Ok(v) if token.len() > LONG_NUMBER => out.push_str(&Num(v).to_string()),
                _ => out.push_str(token),
            }
            i = j;
        } else {
            let ch = s[i..].chars().next().expect("inside the string");
            out.push(ch);
            i += ch.len_utf8();
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_print_compactly() {
        for (x, s) in [
            (0.266, "0.266"),
            (0.0, "0"),
            (-1.0, "-1"),
            (2.199, "2.199"),
            (1e300, "1e300"),
            (-1e-300, "-1e-300"),
            (123456.5, "123456.5"),
            (1e6, "1e6"),
            (1.5e-5, "1.5e-5"),
            (f64::INFINITY, "inf"),
            (f64::NAN, "NaN"),
            (f64::MIN_POSITIVE, "2.2250738585072014e-308"),
        ] {
            assert_eq!(Num(x).to_string(), s);
        }
    }

    #[test]
    fn long_numbers_in_messages_are_rewritten_and_the_rest_kept() {
        let m = format!("expected a finite time >= t = {}, got {} (x2 = {}) at index 12345", 0.266, 1e300, -1e-300);
        assert_eq!(compact_numbers(&m), "expected a finite time >= t = 0.266, got 1e300 (x2 = -1e-300) at index 12345");
        assert_eq!(compact_numbers("[1.5, 2e5] node_10000000000000000000 é"), "[1.5, 2e5] node_10000000000000000000 é");
        assert_eq!(compact_numbers(&format!("{}", 1e20)), "1e20");
        assert!(compact_numbers(&format!("{}", f64::MAX)).len() < 30);
    }
}
