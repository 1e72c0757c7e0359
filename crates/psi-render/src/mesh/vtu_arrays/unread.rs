//! The arrays of a `.vtu` that vtkio 0.7 does not read and VTK 9 does, read
//! as VTK reads them: every array of a `FieldData` element, and in point and
//! cell data the `Array` elements (VTK's element for arrays that are not data
//! arrays, strings mostly, though any type may be given) and the `String`
//! and `Bit` data arrays. vtkio skips them, so nothing psi-render renders
//! comes from them; but VTK refuses a file whose such array does not hold
//! the values its attributes and piece declare ("Cannot read point data
//! array … The data array in the element may be too short"), reads no
//! cells at all when the array is field data, and on a `String` array with
//! too few strings it crashes (fuzz/vtk_mutants.py, session 8: 61 of 67,172
//! mutants, and 21 more that VTK refused, all read by psi-render). Such a
//! file is refused here with the array's name.
//!
//! VTK's encodings (<https://vtk.org/Wiki/VTK_XML_Formats>,
//! `vtkXMLDataParser`): ASCII text holds the values as numbers, a string
//! array's bytes among them with each string ending in a 0; binary data
//! (inline, or from the array's `offset` in the appended data) are base64
//! text of a `header_type` byte count followed by the bytes, or with a
//! compressor a block header and the compressed blocks (see
//! [`super::BlockHeader`]). A numeric array holds `size · n` bytes for its
//! `n` values, a `String` array `n` strings, a `Bit` array `⌈n / 8⌉` bytes.

use super::stream::Kind;
use super::{
    appended_stream_end, b64_len, base64_chars, check_block_header, header_number, inflate,
    lz4_block_size, type_size, BlockHeader, Compressor, Holder, UnreadArray, XmlArrays, BASE64,
    MAX_COMPRESSION_RATIO,
};
use base64::Engine as _;

/// What an array's data hold, as VTK counts it.
#[derive(Default)]
struct Held {
    /// Numbers in ASCII text, bytes in binary data.
    items: u64,
    /// Of those, how many are 0: the strings of a `String` array.
    zeros: u64,
}

/// Why an uncompressed binary array cannot be read: its header does not
/// decode as base64, or its text does not.
const NO_HEADER: &str = "has no readable binary header";
const NOT_BASE64: &str = "is not base64";

impl Held {
    fn add(&mut self, bytes: &[u8]) {
        self.items += bytes.len() as u64;
        self.zeros += bytes.iter().filter(|&&b| b == 0).count() as u64;
    }
}

impl XmlArrays {
    /// The first array vtkio does not read whose data do not hold what VTK
    /// reads of them, as a refusal.
    pub(super) fn check_unread(&self, xml: &[u8]) -> Option<String> {
        let limit = (xml.len() as u64)
            .saturating_mul(MAX_COMPRESSION_RATIO)
            .saturating_add(1 << 16);
        let blob = self.appended_blob(xml);
        for a in &self.unread {
            let Some(wanted) = self.wanted(a) else {
                continue;
            };
            let (kind, count, consequence) = match a.holder {
                Holder::FieldData => (
                    "field-data",
                    "NumberOfTuples",
                    "VTK reads nothing of such a file",
                ),
                Holder::PointData => ("point-data", "NumberOfPoints", "VTK cannot read the file"),
                _ => ("cell-data", "NumberOfCells", "VTK cannot read the file"),
            };
            let name = &a.name;
            let held = match (a.format.as_str(), a.offset) {
                ("ascii", _) => ascii(a, wanted),
                ("binary", _) => {
                    let chars = base64_chars(&a.text);
                    if let Some(at) = self.space_in_base64(&a.text, &chars) {
                        return Some(format!(
                            "the {kind} array \"{name}\" has white space in its base64 text \
                             (after {at} characters), which VTK's decoder does not skip: VTK \
                             refuses such a file, reads no cells of it, crashes or misreads the \
                             array"
                        ));
                    }
                    self.binary(a, &chars, xml.len(), limit)
                }
                ("appended", Some(offset)) => match blob.map(|b| b.get(offset..)) {
                    Some(Some(text)) => self.binary(a, text, xml.len(), limit),
                    Some(None) => Err(format!(
                        "starts at offset {offset}, past the appended data's {} bytes",
                        blob.map_or(0, <[u8]>::len)
                    )),
                    None => continue, // vtkio refuses the file
                },
                // VTK crashes on `offset="-1"` (fuzz/vtk_mutants.py).
                ("appended", None) => Err("has an offset that is not a byte count".to_string()),
                // Refused with the array's attributes.
                _ => continue,
            };
            // What it holds when that is not what it should; why it cannot
            // be read at all.
            let more_strings = a.ty == "String" && matches!(&held, Ok(Some(h)) if h.zeros > wanted);
            let (what, unreadable) = match held {
                Ok(Some(held)) => match held_right(a, &held, wanted) {
                    Ok(()) => continue,
                    Err(what) => (what, false),
                },
                Ok(None) => continue,
                Err(why) => (why, true),
            };
            // VTK crashed on a `String` array of 5 strings for 4 (session
            // 11) and read all 7 files of a later probe whose piece declared
            // fewer than its `String` arrays held (session 24): not
            // memory-safe, and not "cannot read".
            let consequence = if more_strings {
                "VTK crashes on or misreads such files"
            } else if unreadable && [NOT_BASE64, NO_HEADER].contains(&what.as_str()) {
                // VTK's decoder reads `=` in a quartet's first two places
                // as `A`, and ends its stream at one in the last two or at
                // a byte that is not base64 (`vtkBase64Utilities::
                // DecodeTriplet`): of 216 such files of session 24's
                // `base64-padding` probe VTK read 103 as a mesh, the array
                // misread, and refused the others.
                "VTK's decoder misreads such text: it refuses the file or reads other values"
            } else {
                consequence
            };
            return Some(if unreadable {
                format!("the {kind} array \"{name}\" {what} ({consequence})")
            } else {
                format!(
                    "the {kind} array \"{name}\" {what}, where {count} × NumberOfComponents \
                     = {wanted} ({consequence})"
                )
            });
        }
        None
    }

    /// Where an inline array's base64 `text` (`chars` without its white
    /// space) has white space before the end of what VTK decodes of it, in
    /// characters from its start: VTK 9.7.2's decoder does not skip white
    /// space, where the counting here does. Finding 85, session 22: a space
    /// or line break put inside the base64 text of such arrays of 4 seeds
    /// (`fuzz/vtk_edits.py base64-space`: 880 files, 778 of which
    /// psi-render read) made VTK crash on 283 and refuse or read no cells
    /// of 376; the 119 it read were uncompressed ones with the break past
    /// the header, their values misread. (As finding 82's
    /// `check_inline_space` for the arrays vtkio reads.) An uncompressed
    /// array's stream ends after its header and the bytes the header gives;
    /// a compressed one is read to its end.
    fn space_in_base64(&self, text: &[u8], chars: &[u8]) -> Option<usize> {
        let space = text.trim_ascii().iter().position(u8::is_ascii_whitespace)?;
        let end = if self.compressors.is_empty() {
            let hb: usize = if self.header64 { 8 } else { 4 };
            match chars.get(..b64_len(hb)).map(|c| BASE64.decode(c)) {
                Some(Ok(header)) if header.len() >= hb && space >= b64_len(hb) => {
                    let bytes = header_number(&header[..hb], self.big_endian_root);
                    appended_stream_end(chars, hb, bytes)
                }
                _ => chars.len(),
            }
        } else {
            chars.len()
        };
        (space < end).then_some(space)
    }

    /// The number of values VTK reads of an array: its tuples (field data)
    /// or its piece's points or cells, times its components; `None` where
    /// the piece does not say (vtkio refuses the file).
    fn wanted(&self, a: &UnreadArray) -> Option<u64> {
        let tuples = match a.holder {
            Holder::FieldData => a.tuples?,
            Holder::PointData => self.piece_sizes.get(a.piece)?[0]?,
            Holder::CellData => self.piece_sizes.get(a.piece)?[1]?,
            _ => return None,
        };
        tuples.checked_mul(a.components)
    }

    /// The appended data's base64 text past its leading `_`, if the file
    /// has an `AppendedData` element.
    pub(super) fn appended_blob<'a>(&self, xml: &'a [u8]) -> Option<&'a [u8]> {
        let mut at = self.appended_at?;
        while xml.get(at).is_some_and(u8::is_ascii_whitespace) {
            at += 1;
        }
        xml.get(at..)?.strip_prefix(b"_")
    }

    /// Count what binary data hold, from base64 `text` that starts with
    /// their header (and may run on past them: appended data). `Ok(None)`
    /// where this is not read: an LZMA compressor (vtkio is built without
    /// it), or root attributes that allow more than one header layout.
    fn binary(
        &self,
        a: &UnreadArray,
        text: &[u8],
        file_len: usize,
        limit: u64,
    ) -> Result<Option<Held>, String> {
        let mut held = Held::default();
        if self.compressors.is_empty() {
            // One base64 stream: the byte count, then the bytes.
            let hb: usize = if self.header64 { 8 } else { 4 };
            let header = text
                .get(..b64_len(hb))
                .and_then(|c| BASE64.decode(c).ok())
                .filter(|h| h.len() >= hb)
                .ok_or(NO_HEADER)?;
            // VTK reads the bytes it wants where the header gives at least
            // as many and the text holds them: a header that gives more than
            // the text holds is no fault of itself (session 11: VTK 9.7.2
            // read a field array whose header gave 2³⁰ bytes for its 4).
            let bytes = header_number(&header[..hb], self.big_endian_root);
            let end = appended_stream_end(text, hb, bytes);
            let decoded = BASE64
                .decode(&text[..end])
                .map_err(|_| NOT_BASE64.to_string())?;
            let present = decoded.len().saturating_sub(hb) as u64;
            // But of a string array, whose bytes VTK cannot know from its
            // values, it reads all the header gives: past its data (VTK
            // 9.7.2 crashed on a cell-data `String` array whose header
            // gave 100 bytes more than its 23, and read it with 8 more;
            // session 20, 6 fuzzed files psi-render had read).
            if a.ty == "String" && bytes > present {
                return Err(format!(
                    "has a header giving {bytes} bytes, where {present} follow it: VTK reads a \
                     string array to its header's count, past its data"
                ));
            }
            held.add(
                decoded
                    .get(hb..hb + bytes.min(present) as usize)
                    .unwrap_or_default(),
            );
            return Ok(Some(held));
        }
        let ([layout], [codec]) = (self.layouts.as_slice(), self.compressors.as_slice()) else {
            return Ok(None);
        };
        if *codec == Compressor::Lzma {
            return Ok(None);
        }
        // An empty array as VTK writes it, 0 blocks of its block size,
        // holds nothing. (vtkio's trouble with such a header, which
        // `check_block_header` refuses, is its own: it does not read this
        // array. Session 18: a fuzzed file's empty compressed cell array
        // of another type was refused for it, in words that did not parse.)
        let header = BlockHeader::read(text, *layout);
        if header.as_ref().is_some_and(|h| h.nb == 0) {
            return Ok(Some(held));
        }
        check_block_header(text, *layout, limit, file_len)
            .map_err(|why| format!("cannot be read: {why}"))?;
        let header = header.ok_or("has no readable block header")?;
        // (Padding inside the text decodes to fewer bytes than the sizes sum
        // to: AFL++, session 9, when these slices were taken unchecked.)
        let (blocks, starts) = header
            .blocks(text)
            .ok_or("ends before the compressed blocks its header gives")?;
        let mut scratch = vec![0u8; 1 << 15];
        let mut z = flate2::Decompress::new(true);
        let mut out = Vec::new();
        for i in 0..header.nb {
            let block = &blocks[starts[i]..starts[i + 1]];
            let want = header.block_size(i);
            let decoded = if *codec == Compressor::Lz4 {
                out.clear();
                let n = lz4_block_size(block, want, Some(&mut out));
                held.add(&out);
                n
            } else {
                inflate(&mut z, block, want, &mut scratch, &mut |bytes| {
                    held.add(bytes)
                })
            };
            match decoded {
                Ok(n) if n == want => {}
                Ok(n) => {
                    return Err(format!(
                        "has a compressed block that holds {n} bytes, not {want} (block {} of {})",
                        i + 1,
                        header.nb
                    ))
                }
                Err(why) => {
                    return Err(format!(
                        "has corrupt compressed data (block {} of {}: {why})",
                        i + 1,
                        header.nb
                    ))
                }
            }
        }
        Ok(Some(held))
    }
}

/// Count the numbers of an ASCII array (numeric and `Bit` arrays by
/// [`ascii_numbers`], `String` ones here, word by word), each read whole as C++'s `>>` reads it (as
/// for legacy files), up to the `wanted` values VTK reads: it reads no
/// further, so what follows them is not looked at (session 11,
/// `vtk_differential.py --refused`: VTK 9.7.2 read arrays with numbers, or
/// a word, after their last value, which psi-render had refused as files
/// VTK cannot read). The bytes of a `String` array VTK reads as `short`s
/// and keeps the low byte of: a number outside −32768..=32767 fails (VTK
/// 9.7.2 crashes on it), and every multiple of 256 ends a string (tried
/// with VTK: 256 and −32768 end one, 1000 and −1000 do not). VTK reads a
/// string array's numbers to the first word that is not one, and crashes
/// when they hold more strings than wanted, as when they hold fewer.
fn ascii(a: &UnreadArray, wanted: u64) -> Result<Option<Held>, String> {
    if let Some(kind) = Kind::of(&a.ty) {
        return ascii_numbers(a, wanted, kind);
    }
    let string = a.ty == "String";
    let mut held = Held::default();
    for word in a
        .text
        .split(u8::is_ascii_whitespace)
        .filter(|w| !w.is_empty())
    {
        if !string && held.items == wanted {
            break;
        }
        let v = super::super::legacy_layout::integer(word);
        let v = v.filter(|v| !string || i16::try_from(*v).is_ok());
        let (number, zero) = (v.is_some(), v.is_some_and(|v| v % 256 == 0));
        if !number && string && held.zeros == wanted {
            break;
        }
        if !number {
            let shown = String::from_utf8_lossy(&word[..word.len().min(20)]);
            let what = if string {
                "a byte VTK reads"
            } else {
                "a number"
            };
            return Err(format!("holds \"{shown}\", not {what}"));
        }
        held.items += 1;
        held.zeros += u64::from(zero);
    }
    Ok(Some(held))
}

/// How many numbers VTK 9.7.2 reads of a `Bit` array's ASCII text for its
/// `n` values: up to the first of the last byte's 8, `8·⌊(n − 1)/8⌋ + 1`
/// (probed for n = 1 to 25 and 40, 80, 120; the numbers after those are
/// not looked at). Every other type's: `n`.
fn ascii_numbers_read(ty: &str, n: u64) -> u64 {
    match (ty, n) {
        ("Bit", 1..) => (n - 1) / 8 * 8 + 1,
        _ => n,
    }
}

/// Count the numbers of an integer, `Bit` or floating-point ASCII array
/// as C++'s `>>` reads them from one stream ([`Kind::next`]), up to those
/// VTK reads ([`ascii_numbers_read`]). Probed with VTK 9.7.2 (session
/// 19): it refused `32768` in an `Int8` array and `2147483648` in a `Bit`
/// one, and read `1-1` as two values, `1e3` as a last value, a word after
/// a `Bit` array's last byte, `1.5-2`, `inf` and `nan`, which psi-render
/// had read word by word and refused the other way round (finding 75).
fn ascii_numbers(a: &UnreadArray, wanted: u64, kind: Kind) -> Result<Option<Held>, String> {
    let reads = ascii_numbers_read(&a.ty, wanted);
    let mut held = Held::default();
    let mut at = 0;
    while held.items < reads {
        match kind.next(&a.text, at) {
            Ok(Some(number)) => at = number.span.end,
            Ok(None) => break, // too few: said with the count
            Err(fault) => return Err(kind.describe(&a.ty, &a.text, &fault)),
        }
        held.items += 1;
    }
    Ok(Some(held))
}

/// Whether an array holds the `wanted` values of its type; if not, what
/// it holds. VTK reads the values it wants and ignores any after them
/// (VTK 9.7.2, session 11: more numbers, more bytes, a header giving more
/// bytes than the text holds); fewer it refuses. Strings must be exactly
/// as many: VTK crashes on more, as on fewer; but of a field array of no
/// tuples it reads none, whatever it holds (VTK 9.7.2, session 23: 6 of 6
/// files whose `String` field array's `NumberOfTuples` VTK reads as 0).
fn held_right(a: &UnreadArray, held: &Held, wanted: u64) -> Result<(), String> {
    let ascii = a.format == "ascii";
    let none_read = wanted == 0 && a.holder == Holder::FieldData;
    match (a.ty.as_str(), type_size(&a.ty)) {
        ("String", _) if held.zeros != wanted && !none_read => {
            Err(format!("holds {} strings", held.zeros))
        }
        ("Bit", _) if ascii && held.items < ascii_numbers_read("Bit", wanted) => {
            Err(format!("holds {} numbers", held.items))
        }
        ("Bit", _) if !ascii && held.items < wanted.div_ceil(8) => {
            Err(format!("holds {} bytes of bits", held.items))
        }
        (_, Some(_)) if ascii && held.items < wanted => {
            Err(format!("holds {} numbers", held.items))
        }
        (_, Some(size))
            if !ascii
                && wanted
                    .checked_mul(size as u64)
                    .is_none_or(|w| held.items < w) =>
        {
            Err(format!("holds {} bytes of {size}-byte values", held.items))
        }
        _ => Ok(()),
    }
}
