//! The `std::istream` VTK's legacy reader reads a file through, as far as
//! `vtkDataReader::ReadInformation` uses it: its `ReadLine`, `ReadString`
//! and `Read` of one number, each a line of `vtkDataReader.cxx` (VTK
//! 9.7.2) over libstdc++'s `getline`, `operator>>(char*)` and `num_get`.
//!
//! What it models is where each leaves the stream and whether it fails:
//! a value is read across lines, after empty ones, or from a word's first
//! bytes (`1.5x` is the integer 1, and `.5x` the rest of its line), and a
//! read that fails leaves the stream failed, after which every read fails
//! too, but `ReadLine` (not at the end) returns an empty line forever (so
//! VTK's loop over keys that skips empty lines never returns: vtk-26 in
//! `docs/upstream.md`).

use super::legacy_layout::{decimal, integer, is_space, stream_digits};

/// A C++ input stream over `b` from `pos`, with its fail and end bits.
pub(super) struct Istream<'a> {
    b: &'a [u8],
    pub(super) pos: usize,
    /// `failbit`: set by a read that took nothing, or no number.
    pub(super) fail: bool,
    /// `eofbit`: set by a read that met the end of `b`.
    eof: bool,
}

/// What `>>` reads a number into.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum Number {
    /// `double`.
    Double,
    /// A signed integer type of this range (`int`, `long long`).
    Signed { min: i128, max: i128 },
    /// `unsigned long`: a `-` is read too, and the value wraps.
    Unsigned { max: i128 },
}

impl Number {
    pub(super) const INT: Number = Number::Signed {
        min: i32::MIN as i128,
        max: i32::MAX as i128,
    };
    pub(super) const LONG_LONG: Number = Number::Signed {
        min: i64::MIN as i128,
        max: i64::MAX as i128,
    };
    pub(super) const UNSIGNED_LONG: Number = Number::Unsigned {
        max: u64::MAX as i128,
    };
}

impl<'a> Istream<'a> {
    pub(super) fn new(b: &'a [u8], pos: usize) -> Istream<'a> {
        Istream {
            b,
            pos: pos.min(b.len()),
            fail: false,
            eof: false,
        }
    }

    /// `!good()`: every read after this fails at once (its sentry).
    fn bad(&self) -> bool {
        self.fail || self.eof
    }

    /// Whether a read failed other than at the end: then `ReadLine` gives
    /// an empty line, forever.
    pub(super) fn stuck(&self) -> bool {
        self.fail && !self.eof
    }

    /// `vtkDataReader::ReadLine`: `getline(result, 256)`; of a line of 256
    /// bytes or more the first 255, the rest ignored; a last `\r` removed.
    /// `None` where `ReadLine` returns 0: at the end, nothing read.
    pub(super) fn read_line(&mut self) -> Option<&'a [u8]> {
        if self.bad() {
            self.fail = true;
            // `fail()` and not `eof()`: `ReadLine` returns 1, the line "".
            return (!self.eof).then_some(&[][..]);
        }
        let rest = &self.b[self.pos..];
        let (line, used) = match memchr::memchr(b'\n', rest) {
            Some(n) => (&rest[..n], n + 1),
            None => {
                self.eof = true;
                (rest, rest.len())
            }
        };
        self.pos += used;
        let stored = if line.len() > 255 {
            // The buffer is full before the line's end: `failbit`, which
            // `ReadLine` clears, then `ignore` up to the line's end.
            self.eof = used == line.len();
            &line[..255]
        } else if used == 0 {
            self.fail = true; // nothing extracted
            return None;
        } else {
            line
        };
        // `strlen`: the line up to a NUL byte, and then a last `\r` off.
        let c = &stored[..memchr::memchr(0, stored).unwrap_or(stored.len())];
        Some(c.strip_suffix(b"\r").unwrap_or(c))
    }

    /// White space skipped, as `>>` does; `false` (failed, at the end)
    /// where nothing else is left.
    fn skip_space(&mut self) -> bool {
        if self.bad() {
            self.fail = true;
            return false;
        }
        while self.b.get(self.pos).is_some_and(|&c| is_space(c)) {
            self.pos += 1;
        }
        if self.pos == self.b.len() {
            self.eof = true;
            self.fail = true;
            return false;
        }
        true
    }

    /// `vtkDataReader::ReadString`: `width(256)` and `>>` into a char
    /// array, the next word of at most 255 bytes.
    pub(super) fn read_string(&mut self) -> Option<&'a [u8]> {
        if !self.skip_space() {
            return None;
        }
        let start = self.pos;
        while self.pos - start < 255 && self.b.get(self.pos).is_some_and(|&c| !is_space(c)) {
            self.pos += 1;
        }
        self.eof = self.pos == self.b.len();
        Some(&self.b[start..self.pos])
    }

    /// `vtkDataReader::Read` of one number: `>>`, which takes what
    /// `num_get` accumulates (a sign and digits, or a float's characters)
    /// and fails where they are no number of the type's range.
    pub(super) fn read_number(&mut self, ty: Number) -> bool {
        self.extract(ty).is_some()
    }

    /// `>>` into an `int`: its value, or `None` where it fails.
    pub(super) fn read_int(&mut self) -> Option<i128> {
        self.extract(Number::INT)
    }

    /// `>>` into `ty`: `Some` where it reads a number (an integer's value;
    /// a double's is not kept, and given as 0).
    fn extract(&mut self, ty: Number) -> Option<i128> {
        if !self.skip_space() {
            return None;
        }
        let rest = &self.b[self.pos..];
        let (used, read) = match ty {
            Number::Double => {
                let used = float_chars(rest);
                (used, decimal(&rest[..used], 8).then_some(0))
            }
            Number::Signed { min, max } => {
                let digits = stream_digits(rest);
                let v = integer(digits).filter(|v| (min..=max).contains(v));
                (digits.len(), v)
            }
            Number::Unsigned { max } => {
                let digits = stream_digits(rest);
                let v = integer(digits).filter(|v| v.abs() <= max);
                (digits.len(), v)
            }
        };
        self.pos += used;
        self.eof = self.pos == self.b.len();
        self.fail = read.is_none();
        read
    }
}

/// The bytes libstdc++'s `num_get::_M_extract_float` accumulates of
/// `text` in the "C" locale: a sign, then digits and one `.`, then (after
/// a digit) an `e` or `E` and a sign, then digits, up to the first byte
/// that fits none. The number is read only if `strtod` reads them all
/// ([`decimal`]): of `1e+x` it accumulates `1e+` and fails.
fn float_chars(text: &[u8]) -> usize {
    let mut i = usize::from(matches!(text.first(), Some(b'+' | b'-')));
    let (mut point, mut exponent, mut digit) = (false, false, false);
    while let Some(&c) = text.get(i) {
        if c.is_ascii_digit() {
            digit = true;
        } else if c == b'.' && !point && !exponent {
            point = true;
        } else if matches!(c, b'e' | b'E') && !exponent && digit {
            exponent = true;
            i += 1;
            if !matches!(text.get(i), Some(b'+' | b'-')) {
                continue;
            }
        } else {
            break;
        }
        i += 1;
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_read_from_a_word_s_first_bytes_as_num_get_reads_them() {
        // (text, type, read, the bytes taken)
        let cases: [(&str, Number, bool, usize); 16] = [
            ("1.5x", Number::INT, true, 1),
            ("1.5x", Number::Double, true, 3),
            (" \n\n 7 ", Number::INT, true, 1),
            ("-", Number::INT, false, 1),
            ("+x", Number::Double, false, 1),
            ("1e", Number::Double, false, 2),
            ("1e+x", Number::Double, false, 3),
            ("1e5.3", Number::Double, true, 3),
            ("1.2.3", Number::Double, true, 3),
            (".e5", Number::Double, false, 1),
            ("1e999", Number::Double, false, 5),
            ("inf", Number::Double, false, 0),
            ("2147483648", Number::INT, false, 10),
            ("-2147483648", Number::INT, true, 11),
            ("-1", Number::UNSIGNED_LONG, true, 2),
            ("18446744073709551616", Number::UNSIGNED_LONG, false, 20),
        ];
        for (text, ty, read, used) in cases {
            let mut s = Istream::new(text.as_bytes(), 0);
            let start = text.len() - text.trim_start().len();
            assert_eq!(s.read_number(ty), read, "{text:?} {ty:?}");
            assert_eq!(s.pos - start, used, "{text:?} {ty:?}");
            assert_eq!(s.fail, !read, "{text:?}");
        }
    }

    #[test]
    fn a_failed_read_leaves_empty_lines_forever_and_the_end_none() {
        let mut s = Istream::new(b"DATA x\nNAME a LOCATION b\n", 0);
        assert_eq!(s.read_string(), Some(&b"DATA"[..]));
        assert!(!s.read_number(Number::Double));
        assert!(s.stuck());
        for _ in 0..3 {
            assert_eq!(s.read_line(), Some(&b""[..]));
        }
        let mut s = Istream::new(b"DATA 1", 0);
        assert_eq!(s.read_string(), Some(&b"DATA"[..]));
        assert!(s.read_number(Number::INT) && s.eof && !s.stuck());
        assert_eq!(s.read_line(), None);
    }

    #[test]
    fn lines_are_read_as_read_line_reads_them() {
        let long = format!("{}\nnext\r\n\0x\r\n\n", "a".repeat(300));
        let mut s = Istream::new(long.as_bytes(), 0);
        assert_eq!(s.read_line().map(<[u8]>::len), Some(255));
        assert_eq!(s.read_line(), Some(&b"next"[..]));
        assert_eq!(s.read_line(), Some(&b""[..])); // strlen: up to the NUL
        assert_eq!(s.read_line(), Some(&b""[..]));
        assert_eq!(s.read_line(), None);
        let mut s = Istream::new(b"  \n", 0);
        assert_eq!(s.read_string(), None);
        assert!(s.eof && s.fail);
    }
}
