//! Decimal text to `f64`, bit-identical to [`str::parse`], with a fast path for the
//! plain decimals motion-capture exports and feature tables are made of.
//!
//! The fast path (Clinger's): an optional sign, at most 19 digits with at most one `.`,
//! and an optional exponent `e`/`E` with an optional sign. When the digits form an
//! integer `m ≤ 2⁵³` and the value is `m · 10ᵏ` with `|k| ≤ 22`, both `m` and `10^|k|` are exact
//! in `f64`, so the one multiplication or division is correctly rounded: the result is
//! exactly what [`str::parse`] gives. Anything else (more digits, larger exponents,
//! `inf`, `nan`, stray characters) goes to [`str::parse`].

/// Exact powers of ten as `f64` (every one up to 10²² is representable).
const POW10: [f64; 23] = [
    1e0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15, 1e16,
    1e17, 1e18, 1e19, 1e20, 1e21, 1e22,
];

/// The longest text [`parse_f64`] tries the fast path on: a sign, a point and 15 digits.
const FAST_MAX_LEN: usize = 17;

/// The largest integer every smaller one of which is exact in `f64`.
const MAX_EXACT: u64 = 1 << 53;

/// The plain-decimal part at the start of a text: `[sign] digits [. digits]`.
struct Plain {
    neg: bool,
    /// The digits as one integer (exact: at most 19 digits, at most 2⁵³).
    mant: u64,
    /// How many of the digits follow the point.
    decimals: usize,
    /// The bytes taken.
    len: usize,
}

/// Reads the plain-decimal part at the start of `s`; `None` if it has no digits, more
/// than 19, or an integer above 2⁵³ (none of which the fast path can do exactly).
#[inline(always)]
fn plain(s: &[u8]) -> Option<Plain> {
    let (neg, start) = match s.first()? {
        b'-' => (true, 1),
        b'+' => (false, 1),
        _ => (false, 0),
    };
    let mut mant: u64 = 0;
    let int_digits = digits(&s[start..], &mut mant);
    let mut len = start + int_digits;
    let mut decimals = 0;
    if s.get(len) == Some(&b'.') {
        len += 1;
        decimals = digits(&s[len..], &mut mant);
        len += decimals;
    }
    // Up to 19 digits fit a u64 (the sums in `digits` wrap only beyond that).
    let total = int_digits + decimals;
    if total == 0 || total > 19 || mant > MAX_EXACT {
        return None;
    }
    Some(Plain {
        neg,
        mant,
        decimals,
        len,
    })
}

/// `±mant · 10^exp10`, when exact by the fast path (`|exp10| ≤ 22`).
#[inline]
fn scaled(p: &Plain, exp10: i32) -> Option<f64> {
    let pow = *POW10.get(exp10.unsigned_abs() as usize)?;
    // `mant ≤ 2⁵³` converts exactly through i64, in one instruction (u64 takes several).
    let m = p.mant as i64 as f64;
    let v = if exp10 < 0 { m / pow } else { m * pow };
    Some(if p.neg { -v } else { v })
}

/// The fast path for a plain decimal at the start of `s` (no exponent), for callers that
/// find the end of a cell themselves: its value, certainly what [`str::parse`] gives for
/// those bytes, and how many bytes it takes. What follows is not looked at.
#[inline]
pub(crate) fn decimal_prefix(s: &[u8]) -> Option<(f64, usize)> {
    let p = plain(s)?;
    Some((scaled(&p, -(p.decimals as i32))?, p.len))
}

/// The fast path: `Some` only where the value is certainly what [`str::parse`] gives.
pub(crate) fn fast_decimal(s: &[u8]) -> Option<f64> {
    let p = plain(s)?;
    let mut exp10 = -(p.decimals as i32);
    if p.len < s.len() {
        // An exponent: `e`, an optional sign, one to four digits.
        if !matches!(s[p.len], b'e' | b'E') {
            return None;
        }
        let e = &s[p.len + 1..];
        let (eneg, edigits) = match e.first()? {
            b'-' => (true, &e[1..]),
            b'+' => (false, &e[1..]),
            _ => (false, e),
        };
        if edigits.is_empty() || edigits.len() > 4 {
            return None;
        }
        let mut x = 0i32;
        for &c in edigits {
            if !c.is_ascii_digit() {
                return None;
            }
            x = x * 10 + i32::from(c - b'0');
        }
        exp10 += if eneg { -x } else { x };
    }
    scaled(&p, exp10)
}

/// Appends the decimal digits at the start of `s` to `mant` (wrapping); returns how
/// many there were. (A plain loop: on these short runs it beats reading eight digits at
/// a time, measured.)
#[inline]
fn digits(s: &[u8], mant: &mut u64) -> usize {
    let mut i = 0;
    while let Some(&c) = s.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        *mant = mant.wrapping_mul(10).wrapping_add(u64::from(d));
        i += 1;
    }
    i
}

/// Parses a number exactly as [`str::parse::<f64>`] does (the same values, bit for bit,
/// and the same texts refused), faster on plain decimals.
pub(crate) fn parse_f64(s: &str) -> Result<f64, std::num::ParseFloatError> {
    // Longer texts hold more than 15 digits, which rarely fit the fast path: the
    // shortest representations of arbitrary doubles (17 digits) go straight to the
    // standard parser.
    if s.len() <= FAST_MAX_LEN {
        if let Some(v) = fast_decimal(s.as_bytes()) {
            return Ok(v);
        }
    }
    s.parse::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// `fast_decimal` either declines or agrees with the standard parser, bit for bit.
    fn agrees(s: &str) -> Result<(), TestCaseError> {
        if let Some(v) = fast_decimal(s.as_bytes()) {
            let std = s.parse::<f64>();
            prop_assert!(
                std.is_ok(),
                "fast path accepts `{}`, str::parse refuses it",
                s
            );
            prop_assert_eq!(v.to_bits(), std.unwrap().to_bits(), "`{}`", s);
        }
        let ours = parse_f64(s).map(f64::to_bits).map_err(|_| ());
        let std = s.parse::<f64>().map(f64::to_bits).map_err(|_| ());
        prop_assert_eq!(ours, std, "`{}`", s);
        Ok(())
    }

    #[test]
    fn fixed_cases_agree_with_std() {
        for s in [
            "0",
            "-0",
            "+0",
            "1",
            "-830.793884",
            "0.000035",
            "2659.741943",
            "120.000000",
            ".5",
            "5.",
            "+3.25",
            "123456789012345",
            "9007199254740992",
            "9007199254740993",
            "0.1234567890123456789012",
            "1e5",
            "1E5",
            "1e+5",
            "1.5e-7",
            "2.5e22",
            "2.5e23",
            "5e-324",
            "1e-400",
            "1e400",
            "0.0034558419206478603",
            "1e",
            "e5",
            ".e5",
            "5.e3",
            "1e-",
            "1e+",
            "",
            ".",
            "-",
            "+",
            "1.2.3",
            "12a",
            "1234567890123456",
            "12345678901234567890",
            "inf",
            "-inf",
            "NaN",
            " 1",
            "1 ",
            "0x10",
        ] {
            agrees(s).unwrap();
        }
        // The common cases do take the fast path.
        assert_eq!(fast_decimal(b"-830.793884"), Some(-830.793884));
        assert_eq!(fast_decimal(b"1.5e-7"), Some(1.5e-7));
        assert!(fast_decimal(b"0.0034558419206478603").is_none());
        assert_eq!(decimal_prefix(b"-1.423770\t2"), Some((-1.42377, 9)));
        assert_eq!(decimal_prefix(b"0.000000001,"), Some((1e-9, 11)));
        assert_eq!(decimal_prefix(b"5.e3"), Some((5.0, 2)));
        assert_eq!(decimal_prefix(b"\"1\""), None);
        assert_eq!(decimal_prefix(b"-"), None);
        assert_eq!(decimal_prefix(b"12345678901234567890.5"), None);
    }

    proptest! {
        #[test]
        fn random_decimals_agree_with_std(
            neg in proptest::bool::ANY,
            int in 0u64..10_000_000_000,
            frac in "[0-9]{0,12}",
        ) {
            agrees(&format!("{}{int}.{frac}", if neg { "-" } else { "" }))?;
        }

        #[test]
        fn shortest_representations_agree_with_std(bits in proptest::num::u64::ANY) {
            let v = f64::from_bits(bits);
            agrees(&v.to_string())?;
            agrees(&format!("{v:e}"))?;
            if v.is_finite() {
                agrees(ryu::Buffer::new().format_finite(v))?;
            }
        }

        #[test]
        fn exponent_forms_agree_with_std(
            mant in 0u64..100_000_000_000_000_000,
            dot in 0usize..18,
            exp in -40i32..40,
            upper in proptest::bool::ANY,
        ) {
            let digits = mant.to_string();
            let k = dot.min(digits.len());
            let e = if upper { 'E' } else { 'e' };
            agrees(&format!("{}.{}{e}{exp}", &digits[..k], &digits[k..]))?;
        }

        #[test]
        fn arbitrary_texts_agree_with_std(s in "[-+0-9.eE]{0,12}") {
            agrees(&s)?;
        }

        /// The prefix parser takes exactly the leading `[sign] digits [. digits]` and
        /// gives what the standard parser gives for them, whatever follows.
        #[test]
        fn prefixes_agree_with_std(
            number in "[-+]?[0-9]{0,21}(\\.[0-9]{0,21})?",
            tail in "([\t,;|eEx \"][0-9.]{0,3})?",
        ) {
            let text = format!("{number}{tail}");
            if let Some((v, n)) = decimal_prefix(text.as_bytes()) {
                prop_assert_eq!(n, number.len(), "`{}`", text);
                let std = number.parse::<f64>();
                prop_assert!(std.is_ok(), "`{}`", number);
                prop_assert_eq!(v.to_bits(), std.unwrap().to_bits(), "`{}`", text);
            }
        }

        /// A run of digits is read whole, and nothing after it.
        #[test]
        fn digit_runs_read_exactly(run in "[0-9]{0,19}", tail in "[^0-9]?") {
            let text = format!("{run}{tail}");
            let mut mant = 0;
            prop_assert_eq!(digits(text.as_bytes(), &mut mant), run.len());
            prop_assert_eq!(mant, run.parse::<u64>().unwrap_or(0));
        }
    }
}
