//! Numbers as written: the scanner of prose numbers (what is a checked
//! number, what is structural) and of source numbers.

#[cfg(test)]
use super::docs::{blocks, prose_only};

/// A number as written: where it is, its absolute value and how many digits
/// it carries.
#[derive(Debug, Clone, PartialEq)]
pub(super) struct Num {
    /// Byte range in the scanned text (the digits, separators and exponent;
    /// not a sign and not a following `%` or `×`).
    pub(super) start: usize,
    pub(super) end: usize,
    /// The absolute value.
    pub(super) value: f64,
    /// Digits after the decimal point (of the mantissa when there is an
    /// exponent).
    pub(super) decimals: usize,
    /// Written with an exponent (`1e-6`, `2.22e-15`).
    pub(super) exponent: bool,
}

impl Num {
    /// `v`'s absolute value written with this number's digits.
    pub(super) fn format(&self, v: f64) -> String {
        let v = v.abs();
        if self.exponent {
            format!("{:.*e}", self.decimals, v)
        } else {
            format!("{:.*}", self.decimals, v)
        }
    }

    /// Whether `v`, rounded to this number's digits, is this number.
    pub(super) fn is(&self, v: f64) -> bool {
        v.is_finite() && self.format(v) == self.format(self.value)
    }

    /// Whether `other` is written with the same digits (signs, separators,
    /// `%` and `×` aside).
    pub(super) fn same_as(&self, other: &Num) -> bool {
        self.exponent == other.exponent && self.decimals == other.decimals && self.is(other.value)
    }
}

/// Words after which a number is a reference, not a quantity: SPEC
/// sections (`§`), equations, figures, tables and issues, and the ROS
/// generation in "ROS 1" and "ROS 2" (a product's name).
pub(super) const REFERENCE_WORDS: &[&str] = &[
    "eq",
    "eqs",
    "Eq",
    "Eqs",
    "equation",
    "equations",
    "Fig",
    "Figs",
    "fig",
    "figs",
    "Table",
    "Tables",
    "issue",
    "issues",
    "Issue",
    "Issues",
    "ROS",
];

/// The prose numbers of `text` that the rule checks. Skipped as structural:
/// numbers after `§`, `#` or a [`REFERENCE_WORDS`] word (SPEC sections,
/// equations, figures, tables, issues; through `.`, `,`, `–`, `-`, `&` and
/// spaces, so `§3.6` and `eqs 41–42` are one reference each), dates
/// (`2026-12-16`) and clock times (`20:21`), the number of an ordered list
/// item (`1. ` at the start of a line), an integer that is the whole
/// first cell of a table row (`| 11 |`: a figure or claim number), numbers inside words (`fig07`,
/// `x86`, `2d`) and version strings (`2.0.0`). Every other number — results
/// and integers included — must be bound or declared an input.
pub(super) fn numbers(text: &str) -> Vec<Num> {
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    let ch = |j: usize| chars.get(j).map(|c| c.1);
    let mut out = Vec::new();
    let mut i = 0;
    let mut reference = false;
    let mut line_start = true;
    while i < chars.len() {
        let c = chars[i].1;
        if !c.is_ascii_digit() {
            if c.is_alphanumeric() || c == '_' {
                let start = i;
                while i < chars.len() && (chars[i].1.is_alphanumeric() || chars[i].1 == '_') {
                    i += 1;
                }
                let word: String = chars[start..i].iter().map(|c| c.1).collect();
                reference = REFERENCE_WORDS.contains(&word.as_str());
                line_start = false;
                continue;
            }
            if c == '\n' {
                line_start = true;
                reference = false;
            } else if c == '§' || c == '#' {
                reference = true;
                line_start = false;
            } else if !(c == ' ' || c == '.' || c == '–' || c == '-' || c == ',' || c == '&') {
                reference = false;
                line_start = false;
            }
            i += 1;
            continue;
        }
        let at_line_start = line_start;
        line_start = false;
        let (num, end) = scan_number(&chars, text.len(), i, true);
        let Some(n) = num else {
            i = end;
            continue;
        };
        // Dates (yyyy-mm-dd) and clock times (hh:mm[:ss]).
        let two_digits = |j: usize| {
            ch(j).is_some_and(|c| c.is_ascii_digit())
                && ch(j + 1).is_some_and(|c| c.is_ascii_digit())
        };
        if end - i == 4 && ch(end) == Some('-') && two_digits(end + 1) && ch(end + 3) == Some('-') {
            i = end + 6;
            continue;
        }
        if ch(end) == Some(':') && two_digits(end + 1) {
            let mut j = end + 3;
            while ch(j) == Some(':') && two_digits(j + 1) {
                j += 3;
            }
            i = j;
            continue;
        }
        let list_marker = at_line_start
            && n.decimals == 0
            && matches!(ch(end), Some('.' | ')'))
            && ch(end + 1) == Some(' ');
        let line_from = text[..n.start].rfind('\n').map_or(0, |k| k + 1);
        let row_label = n.decimals == 0
            && !n.exponent
            && text[line_from..n.start].trim() == "|"
            && text[n.end..].trim_start_matches(' ').starts_with('|');
        if !reference && !list_marker && !row_label {
            out.push(n);
        }
        i = end;
    }
    out
}

/// Scans the number starting at `chars[start]` (a digit); returns it (None
/// for a version string or a word that starts with digits) and the index
/// after it.
pub(super) fn scan_number(
    chars: &[(usize, char)],
    len: usize,
    start: usize,
    thousands: bool,
) -> (Option<Num>, usize) {
    let ch = |j: usize| chars.get(j).map(|c| c.1);
    let byte = |j: usize| chars.get(j).map(|c| c.0).unwrap_or(len);
    let digits = |mut j: usize| {
        while ch(j).is_some_and(|c| c.is_ascii_digit()) {
            j += 1;
        }
        j
    };
    let mut j = digits(start);
    let mut mantissa: String = chars[start..j].iter().map(|c| c.1).collect();
    // Thousands groups: ",ddd" or a (narrow) no-break space and ddd.
    let is_sep = |c: Option<char>| matches!(c, Some(',' | '\u{202f}' | '\u{2009}' | '\u{a0}'));
    if thousands && mantissa.len() <= 3 {
        while is_sep(ch(j)) && digits(j + 1) == j + 4 {
            mantissa.extend(chars[j + 1..j + 4].iter().map(|c| c.1));
            j += 4;
        }
    }
    let mut decimals = 0;
    if ch(j) == Some('.') && ch(j + 1).is_some_and(|c| c.is_ascii_digit()) {
        let k = digits(j + 1);
        mantissa.push('.');
        mantissa.extend(chars[j + 1..k].iter().map(|c| c.1));
        decimals = k - j - 1;
        j = k;
        if ch(j) == Some('.') && ch(j + 1).is_some_and(|c| c.is_ascii_digit()) {
            return (None, digits(j + 1));
        }
    }
    let mut written = mantissa.clone();
    let mut exponent = false;
    if matches!(ch(j), Some('e' | 'E')) {
        let mut k = j + 1;
        let neg = matches!(ch(k), Some('-' | '−'));
        if matches!(ch(k), Some('-' | '+' | '−')) {
            k += 1;
        }
        if ch(k).is_some_and(|c| c.is_ascii_digit()) {
            let e = digits(k);
            let exp: String = chars[k..e].iter().map(|c| c.1).collect();
            written = format!("{mantissa}e{}{exp}", if neg { "-" } else { "" });
            exponent = true;
            j = e;
        }
    }
    if !exponent && ch(j).is_some_and(|c| c.is_alphabetic() || c == '_') {
        // A word that starts with digits (`2d`, `3D`, `1st`) is a label; a
        // ratio (`285×`, `1.8x`) is a number.
        let ratio =
            matches!(ch(j), Some('x' | '×')) && !ch(j + 1).is_some_and(|c| c.is_alphanumeric());
        if !ratio {
            let mut k = j;
            while ch(k).is_some_and(|c| c.is_alphanumeric() || c == '_') {
                k += 1;
            }
            return (None, k);
        }
    }
    let value: f64 = written.parse().unwrap_or(f64::NAN);
    let num = Num {
        start: byte(start),
        end: byte(j),
        value,
        decimals,
        exponent,
    };
    (Some(num), j)
}

/// Every number of a source's text (none skipped as a reference), in order.
pub(super) fn numbers_anywhere(text: &str) -> Vec<Num> {
    let chars: Vec<(usize, char)> = text.char_indices().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        if chars[i].1.is_ascii_digit()
            && (i == 0 || !(chars[i - 1].1.is_alphanumeric() || chars[i - 1].1 == '_'))
        {
            let (num, end) = scan_number(&chars, text.len(), i, true);
            out.extend(num);
            i = end.max(i + 1);
        } else {
            i += 1;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_number_scanner_follows_its_rules() {
        let keys = |s: &str| -> Vec<String> {
            numbers(s)
                .into_iter()
                .map(|n| s[n.start..n.end].to_string())
                .collect()
        };
        assert_eq!(keys("biased by ≈ 1.3 m/s"), ["1.3"]);
        assert_eq!(keys("§3.6 and eq 12, eqs 41–42, Fig 12, issue 25"), [""; 0]);
        assert_eq!(keys("seeds 1–20"), ["1", "20"]);
        assert_eq!(
            keys("~12 % and 285× and 3,150 runs"),
            ["12", "285", "3,150"]
        );
        assert_eq!(keys("q = 1e-6 or 1.0e-6; −0.7"), ["1e-6", "1.0e-6", "0.7"]);
        assert_eq!(keys("filterpy 2.0.0, fig07, x86, 3D"), [""; 0]);
        assert_eq!(keys("on 2026-12-16 at 20:21 UTC\n1. first 3 runs"), ["3"]);
        assert_eq!(keys("| 11 | 4 runs | 12 |\n| 1.5 |"), ["4", "12", "1.5"]);
        let text = "a `0.5` b <!-- 0.6 --> [c 0.7](d/0.8.md)\n```\n0.9\n```\n1.5\n";
        let (prose, printed) = prose_only(text);
        assert_eq!(prose.len(), text.len());
        assert!(printed.is_empty());

        assert_eq!(keys(&prose), ["0.7", "1.5"]);
        let (prose, printed) =
            prose_only("a `b\nc 1.5` 2.5 <!-- = f:x#1 -->\n\n`d <!-- input: 3 -->\n");
        assert_eq!(keys(&prose), ["2.5"]);
        assert_eq!(printed, [4]);
        let (b, rest) = blocks(
            "d",
            "x\n<!-- BEGIN generated: p -->\n1.5\n<!-- END generated -->\n2.5\n",
        )
        .unwrap();
        assert_eq!(b[0].content, "1.5\n");
        assert_eq!(keys(&rest), ["2.5"]);
    }
}
