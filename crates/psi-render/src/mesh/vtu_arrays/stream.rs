//! The numbers of a `.vtu` array's ASCII text as VTK 9.7.2 reads them:
//! from one C++ stream, `>>` into the array's type (or a wider one) until
//! it fails (`vtkXMLParseAsciiData`), and VTK takes the array when that
//! gives at least the values it wants. Numbers are not words: `1-1` is two
//! numbers, and `10NumberOfPoints="` a last value of 10. The arrays vtkio
//! does not read are checked with this ([`super::unread`]), and those it
//! reads are handed to it as the words of the numbers VTK reads
//! ([`as_vtk_reads`]): vtkio parses them word by word (the type's
//! `FromStr`), and refused `1-1`, `+5` and `-0` in an unsigned type, a
//! value glued to text, and `200` in an `Int8` (VTK: −56), and read `-inf`
//! as −∞ (VTK: +∞) and `1e39` in a `Float32` as +∞ (VTK refuses it).
//! Every rule here was probed with VTK 9.7.2 (session 19 with field-data
//! arrays, session 20 with point data, `Points` and `connectivity`).

use std::borrow::Cow;
use std::ops::{Range, RangeInclusive};

/// How VTK reads one number of an array's type.
#[derive(Clone, Copy)]
pub(super) enum Kind {
    /// `>>` into an integer type whose values are this range
    /// ([`Kind::of`]).
    Integer(i128, i128),
    /// `>>` into a floating-point type of this many bytes, and where that
    /// fails a word `inf` or `nan`.
    Float(usize),
}

/// A number VTK reads: where its text is, and its value.
pub(super) struct Number {
    /// From its first byte to the byte after the last one read for it.
    pub(super) span: Range<usize>,
    pub(super) value: Value,
}

pub(super) enum Value {
    Integer(i128),
    /// The decimal `text[span]`, finite in its type.
    Decimal,
    /// A word `inf` (any case, whatever sign was before it: VTK reads
    /// `-inf` as +∞), or `nan`.
    Infinite,
    NotANumber,
}

/// Where VTK reads no number: the text from where it failed.
pub(super) struct Fault {
    span: Range<usize>,
    out_of_range: bool,
}

impl Kind {
    /// How VTK 9.7.2 reads a number of type `ty` (probed, sessions 19 and
    /// 20): `Int8`, `UInt8` and `Int16` as a `short` (and keeps the low
    /// byte of an 8-bit type's: `200` is −56 in an `Int8`, `-1` 255 in a
    /// `UInt8`), `Bit` as an `int`, the others as their own type; an
    /// unsigned type takes a negative number whose magnitude fits it, as
    /// C++'s `>>` does (`-65535` is 1 in a `UInt16`). `None` for a type
    /// that holds no numbers.
    pub(super) fn of(ty: &str) -> Option<Kind> {
        let signed = |bits: u32| Kind::Integer(-(1i128 << (bits - 1)), (1i128 << (bits - 1)) - 1);
        let unsigned = |bits: u32| Kind::Integer(-((1i128 << bits) - 1), (1i128 << bits) - 1);
        Some(match ty {
            "Int8" | "UInt8" | "Int16" => signed(16),
            "UInt16" => unsigned(16),
            "Int32" | "Bit" => signed(32),
            "UInt32" => unsigned(32),
            "Int64" => signed(64),
            "UInt64" => unsigned(64),
            "Float32" => Kind::Float(4),
            "Float64" => Kind::Float(8),
            _ => return None,
        })
    }

    /// The number VTK reads from byte `at` of `text`; `Ok(None)` where
    /// only white space is left.
    ///
    /// Integers: white space skipped, an optional sign, the longest run of
    /// decimal digits (leading zeros of any number), and the next number
    /// read from the byte after it, so `1.5` is a 1 and then a failure;
    /// the value must lie in the type's range (VTK refused `32768` in an
    /// `Int8` array and `2147483648` in a `Bit` one).
    ///
    /// Floats: the longest run of a sign, digits, a point, digits and an
    /// exponent (`e`, a sign, digits), the next number read from the byte
    /// after it (`1.5-2` and `1.5.5` are two numbers, and a last one may
    /// be followed by anything: `1.5x`). Where that run is no number (no
    /// digit, or an exponent without one: `1e`) or one the type cannot
    /// hold (`1e39` in a `Float32`; underflow is 0), VTK reads the next
    /// word instead, white space first skipped, and takes it if it is
    /// `inf` or `nan` in any case and not the end of the text (`1e inf 2`
    /// is ∞ and 2, `-inf` and `- inf` are +∞; `1 inf` with nothing after
    /// it, `infinity`, `nan(1)` and `infx` it refuses).
    pub(super) fn next(self, text: &[u8], at: usize) -> Result<Option<Number>, Fault> {
        let start = skip_space(text, at);
        if start == text.len() {
            return Ok(None);
        }
        let mut at = start;
        if matches!(text[at], b'+' | b'-') {
            at += 1;
        }
        let size = match self {
            Kind::Float(size) => size,
            Kind::Integer(lo, hi) => return integer(text, start, at, lo..=hi),
        };
        let whole = at;
        at = skip_digits(text, at);
        let mut mantissa = at - whole;
        if text.get(at) == Some(&b'.') {
            let fraction = at + 1;
            at = skip_digits(text, fraction);
            mantissa += at - fraction;
        }
        let mut number = mantissa > 0;
        if number && matches!(text.get(at), Some(b'e' | b'E')) {
            at += 1;
            if matches!(text.get(at), Some(b'+' | b'-')) {
                at += 1;
            }
            let exponent = at;
            at = skip_digits(text, exponent);
            number = at > exponent;
        }
        if number && super::super::legacy_layout::decimal(&text[start..at], size) {
            return Ok(Some(Number {
                span: start..at,
                value: Value::Decimal,
            }));
        }
        // The word VTK reads instead.
        let run_end = at;
        let word = skip_space(text, at);
        let end = word_end(text, word);
        let value = match &text[word..end] {
            w if w.eq_ignore_ascii_case(b"inf") => Value::Infinite,
            w if w.eq_ignore_ascii_case(b"nan") => Value::NotANumber,
            _ => {
                return Err(Fault {
                    span: start..if number {
                        run_end
                    } else {
                        word_end(text, start)
                    },
                    out_of_range: number,
                })
            }
        };
        if end == text.len() {
            return Err(Fault {
                span: start..word_end(text, start),
                out_of_range: false,
            });
        }
        Ok(Some(Number {
            span: start..end,
            value,
        }))
    }

    /// What `fault` in `text` is, for a message about an array of type
    /// `ty`: "holds "…", not a number VTK reads" or "holds "…", which VTK
    /// cannot read as a `ty` value (its range)"; where the fault is inside
    /// a word, that word and what VTK read of it first.
    pub(super) fn describe(self, ty: &str, text: &[u8], fault: &Fault) -> String {
        let Range { start, end } = fault.span;
        let cannot = match self {
            Kind::Integer(lo, hi) => format!("({lo} to {hi})"),
            Kind::Float(_) => "(out of its range)".to_string(),
        };
        let shown = shown(text, start, end);
        let word = text[..start]
            .iter()
            .rposition(u8::is_ascii_whitespace)
            .map_or(0, |i| i + 1);
        match (word == start, fault.out_of_range) {
            (true, false) => format!("holds \"{shown}\", not a number VTK reads"),
            (true, true) => {
                format!("holds \"{shown}\", which VTK cannot read as a {ty} value {cannot}")
            }
            (false, out) => {
                let whole = self::shown(text, word, word_end(text, start));
                let read = self::shown(text, word, start);
                let then = if out {
                    format!("which it cannot read as a {ty} value {cannot}")
                } else {
                    "not a number it reads".to_string()
                };
                format!(
                    "holds \"{whole}\", of which VTK reads \"{read}\" and then \"{shown}\", {then}"
                )
            }
        }
    }
}

impl Number {
    /// The value VTK keeps of this integer in an array of type `ty`: an
    /// 8-bit type's low byte, an unsigned type's value modulo its range;
    /// `None` for a float.
    pub(super) fn integer(&self, ty: &str) -> Option<i128> {
        let Value::Integer(v) = self.value else {
            return None;
        };
        // (`v` is in `Kind::of(ty)`'s range: a `short` for 8 bits.)
        Some(match ty {
            "Int8" => i128::from(v as i16 as i8),
            "UInt8" => i128::from(v as i16 as u8),
            "UInt16" => v.rem_euclid(1 << 16),
            "UInt32" => v.rem_euclid(1 << 32),
            "UInt64" => v.rem_euclid(1 << 64),
            _ => v,
        })
    }

    /// This number as a word vtkio reads (the `FromStr` of array type
    /// `ty`) as the value VTK reads, where that is not its text in `text`,
    /// the array's (`None` where it is). VTK keeps a cell type (`types`) as
    /// an `unsigned char` ([`Values::CellTypes`]).
    fn word<'t>(&self, ty: &str, text: &'t [u8], values: Values) -> Option<Cow<'t, [u8]>> {
        let t = &text[self.span.clone()];
        // Where the number's text is not a whole word, its word is new.
        let whole = text.get(self.span.end).is_none_or(u8::is_ascii_whitespace);
        match self.value {
            Value::Integer(read) => {
                let v = self.integer(ty).unwrap_or_default();
                let v = match values {
                    Values::CellTypes => v.rem_euclid(256),
                    Values::AsRead => v,
                };
                // The text itself where it is how Rust writes `v` (no `+`,
                // no leading zero, no `-0`): the value of nearly every
                // number, which is then not written anew.
                let digits = t.strip_prefix(b"-").unwrap_or(t);
                let plain = t.first() != Some(&b'+')
                    && (digits.len() == 1 || digits.first() != Some(&b'0'))
                    && t != b"-0";
                (!(whole && plain && v == read)).then(|| Cow::Owned(v.to_string().into_bytes()))
            }
            Value::Decimal => (!whole).then_some(Cow::Borrowed(t)),
            Value::Infinite => (!(whole && t == b"inf")).then_some(Cow::Borrowed(b"inf")),
            Value::NotANumber => (!(whole && t == b"NaN")).then_some(Cow::Borrowed(b"NaN")),
        }
    }
}

/// The numbers VTK reads of `text`, an array of type `ty` (one of
/// [`super::type_size`]'s), until a fault or the end: at most `n` of
/// them. (VTK reads on to a fault, and wants as many values as its piece
/// says.)
pub(super) fn numbers<'t>(text: &'t [u8], ty: &str, n: u64) -> impl Iterator<Item = Number> + 't {
    let kind = Kind::of(ty);
    let mut at = 0;
    (0..n).map_while(move |_| {
        let number = kind?.next(text, at).ok()??;
        at = number.span.end;
        Some(number)
    })
}

/// What VTK keeps of the numbers it reads of an array.
#[derive(Clone, Copy)]
pub(super) enum Values {
    /// The values of the array's type.
    AsRead,
    /// Each integer's low byte: VTK 9.7.2 converts a `Cells` `types` array
    /// to `unsigned char` (session 20: `266` and `-246` in a `UInt16`,
    /// `UInt32`, `Int64` or `UInt64` array are tetrahedra, 10).
    CellTypes,
}

/// Why VTK refuses an array's ASCII text ([`as_vtk_reads`]).
#[derive(Debug, PartialEq)]
pub(super) enum Refusal {
    /// A fault before its last wanted value, as "holds …"
    /// ([`Kind::describe`]).
    Fault(String),
    /// It holds only this many numbers as VTK reads them.
    TooFew(u64),
}

/// The text vtkio should be handed for an array of type `ty` whose ASCII
/// text is `text` and of which VTK reads `wanted` values: the words of the
/// numbers VTK reads for them, and nothing after; `Ok(None)` where `text`
/// is that already. Where the text changes, what comes before its first
/// change is kept as it is. Where VTK cannot read `wanted` values it
/// refuses the file, and so does psi-render, whatever vtkio would read:
/// vtkio reads `1e39 inf 2 3` in a `Float32` as 4 values (VTK: 3, an ∞
/// for `1e39 inf`).
pub(super) fn as_vtk_reads(
    text: &[u8],
    ty: &str,
    wanted: u64,
    values: Values,
) -> Result<Option<Vec<u8>>, Refusal> {
    let Some(kind) = Kind::of(ty) else {
        return Ok(None);
    };
    let mut out: Option<Vec<u8>> = None;
    let mut at = 0;
    for read in 0..wanted {
        let number = match kind.next(text, at) {
            Ok(Some(number)) => number,
            Ok(None) => return Err(Refusal::TooFew(read)),
            Err(fault) => return Err(Refusal::Fault(kind.describe(ty, text, &fault))),
        };
        let span = number.span.clone();
        match (&mut out, number.word(ty, text, values)) {
            (Some(out), word) => {
                out.push(b' ');
                out.extend_from_slice(word.as_deref().unwrap_or(&text[span.clone()]));
            }
            (None, None) => {}
            (None, Some(word)) => {
                let mut new = text[..span.start].to_vec();
                new.extend_from_slice(&word);
                out = Some(new);
            }
        }
        at = span.end;
    }
    if out.is_none() && text[at..].trim_ascii().is_empty() {
        return Ok(None);
    }
    Ok(Some(out.unwrap_or_else(|| text[..at].to_vec())))
}

/// The integer VTK reads from `text` at `start`, its sign (if any) ending
/// at `at`: see [`Kind::next`].
fn integer(
    text: &[u8],
    start: usize,
    at: usize,
    range: RangeInclusive<i128>,
) -> Result<Option<Number>, Fault> {
    let end = skip_digits(text, at);
    if end == at {
        return Err(Fault {
            span: start..word_end(text, start),
            out_of_range: false,
        });
    }
    // (`None` past every type's range; 18 digits or fewer fit a `u64`.)
    let digits = &text[at..end];
    let value = if digits.len() <= 18 {
        let v = digits
            .iter()
            .fold(0u64, |v, d| v * 10 + u64::from(d - b'0'));
        Some(i128::from(v))
    } else {
        digits.iter().try_fold(0i128, |v, d| {
            v.checked_mul(10)?.checked_add(i128::from(d - b'0'))
        })
    };
    let value = value.map(|v| if text[start] == b'-' { -v } else { v });
    match value.filter(|v| range.contains(v)) {
        Some(v) => Ok(Some(Number {
            span: start..end,
            value: Value::Integer(v),
        })),
        None => Err(Fault {
            span: start..end,
            out_of_range: true,
        }),
    }
}

/// The first byte at or after `at` of `text` that is not white space.
fn skip_space(text: &[u8], mut at: usize) -> usize {
    while text.get(at).is_some_and(u8::is_ascii_whitespace) {
        at += 1;
    }
    at
}

/// The end of the run of decimal digits at `at` of `text`.
fn skip_digits(text: &[u8], mut at: usize) -> usize {
    while text.get(at).is_some_and(u8::is_ascii_digit) {
        at += 1;
    }
    at
}

/// The end of the word (up to white space) at `at` of `text`.
fn word_end(text: &[u8], at: usize) -> usize {
    text.get(at..)
        .and_then(|rest| rest.iter().position(u8::is_ascii_whitespace))
        .map_or(text.len(), |n| at + n)
}

/// `text[start..end]`, at most 20 bytes of it and then `…`, for a message.
fn shown(text: &[u8], start: usize, end: usize) -> String {
    const SHOWN: usize = 20;
    let part = text.get(start..end.min(start + SHOWN)).unwrap_or_default();
    let mut shown = String::from_utf8_lossy(part).into_owned();
    if end > start + SHOWN {
        shown.push('…');
    }
    shown
}

#[cfg(test)]
mod tests {
    use super::{as_vtk_reads, Refusal, Values};

    fn handed(text: &str, ty: &str, wanted: u64) -> Result<Option<String>, Refusal> {
        as_vtk_reads(text.as_bytes(), ty, wanted, Values::AsRead)
            .map(|t| t.map(|t| String::from_utf8(t).unwrap()))
    }

    /// What VTK 9.7.2 read of a point-data array of 4 values (session 20,
    /// `vtkXMLUnstructuredGridReader`), as vtkio is handed it.
    #[test]
    fn vtkio_is_handed_the_numbers_vtk_reads() {
        for (ty, text, vtk) in [
            ("Int8", "200 1 2 3", "-56 1 2 3"),
            ("Int8", "-200 1 2 32767", "56 1 2 -1"),
            ("UInt8", "-1 300 2 3", "255 44 2 3"),
            ("UInt16", "-65535 -1 2 3", "1 65535 2 3"),
            ("UInt32", "-1 1 2 3", "4294967295 1 2 3"),
            ("UInt64", "-1 1 2 3", "18446744073709551615 1 2 3"),
            ("Int32", "1-1 2 3", "1 -1 2 3"),
            ("Int32", "1 2 3 4x", "1 2 3 4"),
            ("Int32", "1 2 3 4NumberOfPoints=\"", "1 2 3 4"),
            ("Int16", "+5 0007 -0 3", "5 7 0 3"),
            ("Float32", "1.5-2 3 4", "1.5 -2 3 4"),
            ("Float32", "-inf 1 2 3", "inf 1 2 3"),
            ("Float32", "- inf 1 2 3", "inf 1 2 3"),
            ("Float32", "NaN -nan 2 3", "NaN NaN 2 3"),
            ("Float32", "1 2 3 4.5x", "1 2 3 4.5"),
            ("Float32", "1 2 3 +inf 5", "1 2 3 inf"),
            ("Float64", "1 2 3 4 5 6", "1 2 3 4"),
        ] {
            assert_eq!(
                handed(text, ty, 4),
                Ok(Some(vtk.to_string())),
                "{ty} {text}"
            );
        }
        // Numbers written as vtkio reads them, where VTK reads them.
        for (ty, text) in [
            ("Float64", ".5 5. +.5 1E+2"),
            ("Float32", "1e-50 1 2 3"),
            ("Float32", "1e-45 1 2\n3 \n"),
        ] {
            assert_eq!(handed(text, ty, 4), Ok(None), "{ty} {text}");
        }
        // Cell types as VTK keeps them.
        let types = as_vtk_reads(b"266 -246 10 +10", "Int64", 4, Values::CellTypes);
        assert_eq!(types, Ok(Some(b"10 10 10 10".to_vec())));
        // The text before the first change is kept.
        assert_eq!(
            handed("0  1\t2 3-4", "Int64", 5),
            Ok(Some("0  1\t2 3 -4".to_string()))
        );
    }

    /// What VTK 9.7.2 refused in the same arrays.
    #[test]
    fn a_fault_before_the_last_wanted_value_is_said() {
        for (ty, text, says) in [
            (
                "UInt8",
                "65535 1 2 3",
                "holds \"65535\", which VTK cannot read as a UInt8 value (-32768 to 32767)",
            ),
            (
                "Float32",
                "1e39 1 2 3",
                "holds \"1e39\", which VTK cannot read as a Float32 value (out of its range)",
            ),
            (
                "Float32",
                "1 2 3 inf",
                "holds \"inf\", not a number VTK reads",
            ),
            (
                "Float64",
                "1e 1 2 3",
                "holds \"1e\", not a number VTK reads",
            ),
            (
                "Int32",
                "1 2 3.5 4",
                "holds \"3.5\", of which VTK reads \"3\" and then \".5\", not a number it reads",
            ),
            ("Int32", "1 x 3 4", "holds \"x\", not a number VTK reads"),
        ] {
            assert_eq!(
                handed(text, ty, 4),
                Err(Refusal::Fault(says.to_string())),
                "{ty} {text}"
            );
        }
        // Fewer numbers than wanted, as VTK reads them (vtkio reads 4 of
        // the first two).
        for (ty, text, read) in [
            ("Float32", "1e39 inf 2 3", 3),
            ("Float32", "-1e inf 2 3", 3),
            ("Int32", "1 2 3", 3),
            ("Int32", "", 0),
        ] {
            assert_eq!(
                handed(text, ty, 4),
                Err(Refusal::TooFew(read)),
                "{ty} {text}"
            );
        }
        // After the last wanted value, nothing is read.
        assert_eq!(
            handed("1 2 3 4 x", "Int32", 4),
            Ok(Some("1 2 3 4".to_string()))
        );
    }
}
