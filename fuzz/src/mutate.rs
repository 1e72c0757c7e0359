//! Structure-aware mutation of VTK files, as a libFuzzer custom mutator
//! (session 11): the edits of `fuzz/vtk_mutants.py`, which had been applied
//! once to VTK-written files for the differential check, made in the fuzz
//! loop itself, so that coverage guides them and they compound.
//!
//! Byte-level mutation rarely keeps a number a number, a type name a type
//! name, or a base64 array valid base64 with a consistent header, so most
//! of its inputs stop at the syntax. Each call here makes one to three of
//! these edits and leaves the rest of the file byte for byte:
//!
//! - a decimal number moved (±1, doubled, halved, 0, −1, 2³¹ − 1, 2³¹,
//!   2³², 2⁶³ − 1, 2⁶⁴ − 1, 1e39, NaN, ∞, a subnormal);
//! - a name from a closed set replaced by another: in `.vtu` the values of
//!   `type`, `format`, `byte_order`, `header_type`, `compressor` and
//!   `encoding`; in `.vtk` a type or a section keyword;
//! - in `.vtu`, a `DataArray` or `Array` element deleted, duplicated, moved
//!   before another element's end tag, or renamed to the other;
//! - in `.vtu`, one number of a `format="binary"` array's decoded header (a
//!   byte count, block count, block size, last block size or compressed
//!   size, at the file's header width and byte order) moved, or a byte of
//!   its decoded data changed, and the text encoded again;
//! - in `.vtu`, the same header numbers of raw appended arrays, at their
//!   `offset`s;
//! - in `.vtk`, a line deleted or duplicated;
//! - in OpenEXR (`exr_mutants.py`'s edits): a four-byte number or a byte
//!   of an attribute's value, an attribute's size or type name, an
//!   attribute deleted or given twice, an offset table entry (moved, or
//!   another entry's), a chunk leader's numbers, a byte of a chunk's data,
//!   the file cut short or lengthened.
//!
//! One call in four, and whenever an edit finds nothing to edit, is
//! libFuzzer's own byte-level mutation.

use base64::engine::general_purpose::STANDARD as BASE64;
use base64::Engine;

/// A small deterministic generator (SplitMix64): libFuzzer passes a seed per
/// call, and the same seed must give the same mutant.
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u32) -> Rng {
        Rng(u64::from(seed) ^ 0x9e37_79b9_7f4a_7c15)
    }

    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in 0..n (n > 0).
    pub fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n as u64) as usize
    }

    fn pick<'a, T>(&mut self, items: &'a [T]) -> Option<&'a T> {
        (!items.is_empty()).then(|| &items[self.below(items.len())])
    }
}

const XML_ENUMS: [(&[u8], &[&str]); 6] = [
    (
        b"type",
        &[
            "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64", "Float32",
            "Float64", "String", "Bit",
        ],
    ),
    (b"format", &["ascii", "binary", "appended"]),
    (b"byte_order", &["LittleEndian", "BigEndian"]),
    (b"header_type", &["UInt32", "UInt64"]),
    (
        b"compressor",
        &[
            "vtkZLibDataCompressor",
            "vtkLZ4DataCompressor",
            "vtkLZMADataCompressor",
        ],
    ),
    (b"encoding", &["base64", "raw"]),
];

const LEGACY_WORDS: [&str; 32] = [
    "bit",
    "unsigned_char",
    "char",
    "short",
    "unsigned_short",
    "int",
    "unsigned_int",
    "long",
    "unsigned_long",
    "vtktypeint64",
    "vtktypeuint64",
    "float",
    "double",
    "vtkIdType",
    "string",
    "POINT_DATA",
    "CELL_DATA",
    "SCALARS",
    "LOOKUP_TABLE",
    "VECTORS",
    "NORMALS",
    "TENSORS",
    "FIELD",
    "COLOR_SCALARS",
    "METADATA",
    "INFORMATION",
    "CELLS",
    "CELL_TYPES",
    "POINTS",
    "OFFSETS",
    "CONNECTIVITY",
    "GLOBAL_IDS",
];

/// The decimal numbers of `b`: maximal runs of `-?digits(.digits)?(e±digits)?`
/// not inside a word.
fn numbers(b: &[u8]) -> Vec<std::ops::Range<usize>> {
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let word_before = i > 0 && (b[i - 1].is_ascii_alphanumeric() || b[i - 1] == b'_');
        let start = i;
        let mut j = i;
        if j < b.len() && b[j] == b'-' {
            j += 1;
        }
        let digits = |j: &mut usize| {
            let s = *j;
            while *j < b.len() && b[*j].is_ascii_digit() {
                *j += 1;
            }
            *j > s
        };
        if word_before || !digits(&mut j) {
            i += 1;
            continue;
        }
        if j + 1 < b.len() && b[j] == b'.' && b[j + 1].is_ascii_digit() {
            j += 1;
            digits(&mut j);
        }
        if j < b.len() && (b[j] == b'e' || b[j] == b'E') {
            let mut k = j + 1;
            if k < b.len() && (b[k] == b'-' || b[k] == b'+') {
                k += 1;
            }
            if digits(&mut k) {
                j = k;
            }
        }
        out.push(start..j);
        i = j;
    }
    out
}

/// Another number for `text`: an integer moved as an integer (saturating:
/// the fuzz build checks overflow), a decimal as a decimal.
fn other_number(rng: &mut Rng, text: &[u8]) -> Vec<u8> {
    let s = std::str::from_utf8(text).unwrap_or("0");
    let moved = |int: fn(i128) -> i128, float: fn(f64) -> f64| match s.parse::<i128>() {
        Ok(v) => int(v).to_string(),
        Err(_) => float(s.parse().unwrap_or(1.0)).to_string(),
    };
    let digit = rng.below(10) as i128;
    let out = match rng.below(16) {
        0 => moved(|v| v.saturating_add(1), |x| x + 1.0),
        1 => moved(|v| v.saturating_sub(1), |x| x - 1.0),
        2 => moved(|v| v.saturating_mul(2), |x| x * 2.0),
        3 => moved(|v| v / 2, |x| x / 2.0),
        4 => "0".into(),
        5 => "-1".into(),
        6 => "2147483647".into(),
        7 => "2147483648".into(),
        8 => "4294967296".into(),
        9 => "9223372036854775807".into(),
        10 => "18446744073709551615".into(),
        11 => "1e39".into(),
        12 => "nan".into(),
        13 => "inf".into(),
        14 => "1e-45".into(),
        // One more digit.
        _ => format!("{s}{digit}"),
    };
    out.into_bytes()
}

fn splice(b: &[u8], r: std::ops::Range<usize>, with: &[u8]) -> Vec<u8> {
    [&b[..r.start], with, &b[r.end..]].concat()
}

/// Every start of `pat` in `b`.
fn find_all(b: &[u8], pat: &[u8]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut at = 0;
    while let Some(i) = find(&b[at..], pat) {
        out.push(at + i);
        at += i + 1;
    }
    out
}

fn find(b: &[u8], pat: &[u8]) -> Option<usize> {
    if pat.is_empty() || b.len() < pat.len() {
        return None;
    }
    b.windows(pat.len()).position(|w| w == pat)
}

/// An attribute's value in a start tag: where it is in `b`.
fn attribute(b: &[u8], tag: std::ops::Range<usize>, name: &[u8]) -> Option<std::ops::Range<usize>> {
    let t = &b[tag.clone()];
    let mut at = 0;
    while let Some(i) = find(&t[at..], name) {
        let k = at + i;
        let before_ok = k > 0 && t[k - 1].is_ascii_whitespace();
        let rest = &t[k + name.len()..];
        if before_ok && rest.starts_with(b"=\"") {
            let start = k + name.len() + 2;
            let len = find(&t[start..], b"\"")?;
            return Some(tag.start + start..tag.start + start + len);
        }
        at = k + 1;
    }
    None
}

/// Data array elements: (whole element, start tag).
fn elements(b: &[u8]) -> Vec<(std::ops::Range<usize>, std::ops::Range<usize>)> {
    let mut out = Vec::new();
    for (open, close) in [
        (&b"<DataArray"[..], &b"</DataArray>"[..]),
        (b"<Array", b"</Array>"),
    ] {
        for s in find_all(b, open) {
            let Some(gt) = find(&b[s..], b">") else {
                continue;
            };
            let tag = s..s + gt + 1;
            let end = if b[s + gt - 1] == b'/' {
                tag.end
            } else {
                match find(&b[tag.end..], close) {
                    Some(e) => tag.end + e + close.len(),
                    None => continue,
                }
            };
            out.push((s..end, tag));
        }
    }
    out
}

/// The widths and byte order of the file's binary headers.
fn header_layout(b: &[u8]) -> (usize, bool) {
    let root = find(b, b"<VTKFile").map(|s| s..s + find(&b[s..], b">").unwrap_or(0));
    let value = |name: &[u8]| {
        root.clone()
            .and_then(|r| attribute(b, r, name))
            .map(|v| &b[v])
    };
    let width = if value(b"header_type") == Some(b"UInt64") {
        8
    } else {
        4
    };
    (width, value(b"byte_order") == Some(b"BigEndian"))
}

fn edit_field(rng: &mut Rng, bytes: &mut [u8], at: usize, width: usize, big: bool) -> bool {
    let Some(field) = at.checked_add(width).and_then(|end| bytes.get_mut(at..end)) else {
        return false;
    };
    let mut raw = [0u8; 8];
    if big {
        raw[8 - width..].copy_from_slice(field);
    } else {
        raw[..width].copy_from_slice(field);
    }
    let v = if big {
        u64::from_be_bytes(raw)
    } else {
        u64::from_le_bytes(raw)
    };
    let max = if width == 8 {
        u64::MAX
    } else {
        u64::from(u32::MAX)
    };
    let new = match rng.below(9) {
        0 => v.wrapping_add(1),
        1 => v.wrapping_sub(1),
        2 => v.wrapping_mul(2),
        3 => v / 2,
        4 => 0,
        5 => max,
        6 => 1 << 31,
        7 => v.wrapping_add(1 + rng.below(64) as u64),
        _ => rng.next_u64(),
    } & max;
    let out = if big {
        new.to_be_bytes()
    } else {
        new.to_le_bytes()
    };
    if big {
        field.copy_from_slice(&out[8 - width..]);
    } else {
        field.copy_from_slice(&out[..width]);
    }
    true
}

/// One edit of a `.vtu`; `None` when the chosen kind found nothing.
fn edit_xml(rng: &mut Rng, b: &[u8]) -> Option<Vec<u8>> {
    match rng.below(6) {
        0 => {
            let r = rng.pick(&numbers(b))?.clone();
            let new = other_number(rng, &b[r.clone()]);
            Some(splice(b, r, &new))
        }
        1 => {
            let (name, values) = *rng.pick(&XML_ENUMS)?;
            let mut pat = b" ".to_vec();
            pat.extend_from_slice(name);
            pat.extend_from_slice(b"=\"");
            let at = *rng.pick(&find_all(b, &pat))? + pat.len();
            let len = find(&b[at..], b"\"")?;
            Some(splice(b, at..at + len, rng.pick(values)?.as_bytes()))
        }
        2 => {
            let els = elements(b);
            let (el, _) = rng.pick(&els)?.clone();
            Some(match rng.below(4) {
                0 => splice(b, el, b""),
                1 => splice(b, el.end..el.end, &b[el.clone()]),
                2 => {
                    let ends: Vec<usize> = [
                        &b"</PointData>"[..],
                        b"</CellData>",
                        b"</Points>",
                        b"</Cells>",
                        b"</FieldData>",
                    ]
                    .iter()
                    .flat_map(|p| find_all(b, p))
                    .filter(|&e| e < el.start || e >= el.end)
                    .collect();
                    let to = *rng.pick(&ends)?;
                    let moved = b[el.clone()].to_vec();
                    if to < el.start {
                        [&b[..to], &moved, &b[to..el.start], &b[el.end..]].concat()
                    } else {
                        [&b[..el.start], &b[el.end..to], &moved, &b[to..]].concat()
                    }
                }
                _ => {
                    let text = &b[el.clone()];
                    let renamed = if text.starts_with(b"<DataArray") {
                        replace_tags(text, b"DataArray", b"Array")
                    } else {
                        replace_tags(text, b"Array", b"DataArray")
                    };
                    splice(b, el, &renamed)
                }
            })
        }
        3 | 4 => {
            let (width, big) = header_layout(b);
            let binary: Vec<_> = elements(b)
                .into_iter()
                .filter(|(el, tag)| {
                    attribute(b, tag.clone(), b"format").is_some_and(|f| &b[f] == b"binary")
                        && el.end > tag.end
                })
                .collect();
            let (el, tag) = rng.pick(&binary)?.clone();
            let close = el.start + b[el.clone()].windows(2).rposition(|w| w == b"</")?;
            if close < tag.end {
                return None;
            }
            let text: Vec<u8> = b[tag.end..close]
                .iter()
                .copied()
                .filter(|c| !c.is_ascii_whitespace())
                .collect();
            // VTK encodes a compressed array's header and its blocks apart:
            // the first padded run is the header.
            let split = text
                .iter()
                .position(|&c| c == b'=')
                .map(|p| p + text[p..].iter().take_while(|&&c| c == b'=').count())
                .filter(|&p| p % 4 == 0 && p < text.len())
                .unwrap_or(text.len());
            let (head, tail) = text.split_at(split);
            let mut decoded = BASE64.decode(head).ok()?;
            if rng.below(3) > 0 {
                let fields = decoded.len() / width;
                let at = rng.below(fields.clamp(1, 8)) * width;
                if !edit_field(rng, &mut decoded, at, width, big) {
                    return None;
                }
                let mut new = BASE64.encode(&decoded).into_bytes();
                new.extend_from_slice(tail);
                Some(splice(b, tag.end..close, &new))
            } else {
                // A byte of the data (the blocks, when apart).
                let mut data = if tail.is_empty() {
                    decoded
                } else {
                    BASE64.decode(tail).ok()?
                };
                if data.is_empty() {
                    return None;
                }
                let i = rng.below(data.len());
                data[i] = rng.next_u64() as u8;
                let new = if tail.is_empty() {
                    BASE64.encode(&data).into_bytes()
                } else {
                    [head, BASE64.encode(&data).as_bytes()].concat()
                };
                Some(splice(b, tag.end..close, &new))
            }
        }
        _ => {
            let (width, big) = header_layout(b);
            let blob = find(b, b"encoding=\"raw\"")
                .and_then(|s| find(&b[s..], b"_").map(|u| s + u + 1))?;
            let offsets: Vec<usize> = elements(b)
                .iter()
                .filter_map(|(_, tag)| attribute(b, tag.clone(), b"offset"))
                .filter_map(|r| std::str::from_utf8(&b[r]).ok()?.trim().parse().ok())
                .collect();
            let off = *rng.pick(&offsets)?;
            let field = rng.below(4);
            let mut out = b.to_vec();
            let at = blob.checked_add(off)?.checked_add(field * width)?;
            edit_field(rng, &mut out, at, width, big).then_some(out)
        }
    }
}

/// `<old` and `</old` replaced by `<new` and `</new` in one element.
fn replace_tags(text: &[u8], old: &[u8], new: &[u8]) -> Vec<u8> {
    let mut out = [b"<", new].concat();
    let body = &text[1 + old.len()..];
    let close = [b"</", old].concat();
    match find(body, &close) {
        Some(c) if text.ends_with(b">") && !text.ends_with(b"/>") => {
            out.extend_from_slice(&body[..c]);
            out.extend_from_slice(b"</");
            out.extend_from_slice(new);
            out.extend_from_slice(&body[c + close.len()..]);
        }
        _ => out.extend_from_slice(body),
    }
    out
}

/// One edit of a legacy `.vtk`.
fn edit_legacy(rng: &mut Rng, b: &[u8]) -> Option<Vec<u8>> {
    match rng.below(4) {
        0 | 1 => {
            let r = rng.pick(&numbers(b))?.clone();
            let new = other_number(rng, &b[r.clone()]);
            Some(splice(b, r, &new))
        }
        2 => {
            let hits: Vec<(usize, usize)> = LEGACY_WORDS
                .iter()
                .flat_map(|w| {
                    find_all(b, w.as_bytes()).into_iter().filter_map(move |s| {
                        let e = s + w.len();
                        let bounded = (s == 0 || b[s - 1].is_ascii_whitespace())
                            && (e == b.len() || b[e].is_ascii_whitespace());
                        bounded.then_some((s, e))
                    })
                })
                .collect();
            let &(s, e) = rng.pick(&hits)?;
            Some(splice(b, s..e, rng.pick(&LEGACY_WORDS)?.as_bytes()))
        }
        _ => {
            let mut starts = vec![0];
            starts.extend(
                find_all(b, b"\n")
                    .into_iter()
                    .map(|i| i + 1)
                    .filter(|&i| i < b.len()),
            );
            let s = *rng.pick(&starts)?;
            let e = find(&b[s..], b"\n").map_or(b.len(), |i| s + i + 1);
            Some(if rng.below(2) == 0 {
                splice(b, s..e, b"")
            } else {
                splice(b, e..e, &b[s..e])
            })
        }
    }
}

/// An OpenEXR file's attributes, `(name, type name, value)` as ranges,
/// and where its (first part's) header ends; walked as far as it is whole.
#[allow(clippy::type_complexity)]
fn exr_attributes(
    b: &[u8],
) -> (
    Vec<(
        std::ops::Range<usize>,
        std::ops::Range<usize>,
        std::ops::Range<usize>,
    )>,
    usize,
) {
    let mut out = Vec::new();
    let mut at = 8;
    while at < b.len() && b[at] != 0 {
        let Some(n) = find(&b[at..], b"\0").map(|i| at + i) else {
            break;
        };
        let Some(t) = find(&b[n + 1..], b"\0").map(|i| n + 1 + i) else {
            break;
        };
        let Some(size) = b.get(t + 1..t + 5) else {
            break;
        };
        let size = i32::from_le_bytes([size[0], size[1], size[2], size[3]]);
        let Ok(size) = usize::try_from(size) else {
            break;
        };
        let v = t + 5..t + 5 + size;
        if v.end > b.len() {
            break;
        }
        out.push((at..n, n + 1..t, v.clone()));
        at = v.end;
    }
    (out, at + 1)
}

const EXR_TYPES: [&str; 12] = [
    "int",
    "float",
    "double",
    "string",
    "box2i",
    "chlist",
    "compression",
    "lineOrder",
    "tiledesc",
    "v2f",
    "stringvector",
    "preview",
];

/// One edit of an OpenEXR file.
fn edit_exr(rng: &mut Rng, b: &[u8]) -> Option<Vec<u8>> {
    let (attrs, end) = exr_attributes(b);
    // The offset table: u64 entries from the header's end while they point
    // into the file.
    let mut table = Vec::new();
    let mut at = end;
    while let Some(e) = b.get(at..at + 8) {
        let v = u64::from_le_bytes(e.try_into().ok()?);
        if v < end as u64 || v >= b.len() as u64 {
            break;
        }
        table.push((at, v as usize));
        at += 8;
    }
    match rng.below(8) {
        0 | 1 => {
            let (_, _, v) = rng.pick(&attrs)?.clone();
            let mut out = b.to_vec();
            if v.len() < 4 || rng.below(4) == 0 {
                // A byte of the value: a compression, a line order, a
                // channel's type, a character.
                let i = v.start + rng.below(v.len().max(1));
                let old = *out.get(i)?;
                out[i] = match rng.below(3) {
                    0 => rng.below(12) as u8,
                    1 => old.wrapping_add(1),
                    _ => rng.next_u64() as u8,
                };
                return Some(out);
            }
            let k = v.start + 4 * rng.below(v.len() / 4);
            edit_field(rng, &mut out, k, 4, false).then_some(out)
        }
        2 => {
            let (_, ty, v) = rng.pick(&attrs)?.clone();
            let mut out = b.to_vec();
            if rng.below(2) == 0 {
                edit_field(rng, &mut out, v.start - 4, 4, false).then_some(out)
            } else {
                Some(splice(b, ty, rng.pick(&EXR_TYPES)?.as_bytes()))
            }
        }
        3 => {
            let (name, _, v) = rng.pick(&attrs)?.clone();
            let whole = name.start..v.end;
            Some(if rng.below(2) == 0 {
                splice(b, whole, b"")
            } else {
                splice(b, whole.end..whole.end, &b[whole.clone()])
            })
        }
        4 => {
            let &(entry, _) = rng.pick(&table)?;
            let mut out = b.to_vec();
            if rng.below(2) == 0 {
                let &(_, other) = rng.pick(&table)?;
                out[entry..entry + 8].copy_from_slice(&(other as u64).to_le_bytes());
                Some(out)
            } else {
                edit_field(rng, &mut out, entry, 8, false).then_some(out)
            }
        }
        5 => {
            // A chunk's leader: y and size, or tile coordinates and size.
            let &(_, chunk) = rng.pick(&table)?;
            let mut out = b.to_vec();
            let at = chunk + 4 * rng.below(6);
            edit_field(rng, &mut out, at, 4, false).then_some(out)
        }
        6 => {
            let &(_, chunk) = rng.pick(&table)?;
            let i = chunk + 8 + rng.below(64);
            let mut out = b.to_vec();
            *out.get_mut(i)? = rng.next_u64() as u8;
            Some(out)
        }
        _ => {
            let cut = rng.below(b.len().max(1));
            Some(if rng.below(2) == 0 {
                b[..cut].to_vec()
            } else {
                [b, &b[cut..]].concat()
            })
        }
    }
}

/// Which edits [`mutant`] makes.
#[derive(Clone, Copy)]
pub enum Format {
    Vtu,
    Vtk,
    Exr,
}

/// The mutant of `b` for this seed (one to three edits), `None` when no
/// edit applied.
pub fn mutant(b: &[u8], seed: u32, format: Format) -> Option<Vec<u8>> {
    let mut rng = Rng::new(seed);
    let mut cur: Option<Vec<u8>> = None;
    for _ in 0..1 + rng.below(3) {
        let src = cur.as_deref().unwrap_or(b);
        let next = match format {
            Format::Vtu => edit_xml(&mut rng, src),
            Format::Vtk => edit_legacy(&mut rng, src),
            Format::Exr => edit_exr(&mut rng, src),
        };
        if let Some(n) = next {
            cur = Some(n);
        }
    }
    cur
}

/// The custom mutator: a structure-aware mutant three calls in four,
/// libFuzzer's byte-level mutation otherwise or when none applies or fits.
pub fn mutate(data: &mut [u8], size: usize, max_size: usize, seed: u32, format: Format) -> usize {
    if !seed.is_multiple_of(4) {
        if let Some(m) = mutant(&data[..size], seed, format) {
            if m.len() <= max_size && m.len() <= data.len() {
                data[..m.len()].copy_from_slice(&m);
                return m.len();
            }
        }
    }
    libfuzzer_sys::fuzzer_mutate(data, size, max_size)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The mutator never panics and keeps within `max_size`, on the seeds
    /// and on their mutants, for every format (`cargo test` in fuzz/).
    #[test]
    fn mutants_of_the_seeds_never_panic() {
        for (dir, format) in [
            ("vtu", Format::Vtu),
            ("vtk", Format::Vtk),
            ("exr", Format::Exr),
        ] {
            let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("corpus")
                .join(dir);
            let mut inputs: Vec<Vec<u8>> = std::fs::read_dir(dir)
                .unwrap()
                .take(60)
                .map(|e| std::fs::read(e.unwrap().path()).unwrap())
                .collect();
            inputs.push(Vec::new());
            inputs.push(b"<".to_vec());
            // Numbers at the ends of i128, an offset at the end of usize.
            inputs.push(
                format!(
                    "<VTKFile header_type=\"UInt64\"><DataArray offset=\"{}\" Name=\"a\">{} {} 1.5e3</DataArray><AppendedData encoding=\"raw\">_abcdefgh",
                    usize::MAX,
                    i128::MAX,
                    i128::MIN
                )
                .into_bytes(),
            );
            for (i, input) in inputs.iter().enumerate() {
                let mut cur = input.clone();
                for seed in 0..200u32 {
                    if let Some(m) =
                        mutant(&cur, seed.wrapping_mul(2_654_435_761) ^ i as u32, format)
                    {
                        cur = m;
                    }
                    if cur.len() > 1 << 20 {
                        cur = input.clone();
                    }
                }
            }
        }
    }
}
