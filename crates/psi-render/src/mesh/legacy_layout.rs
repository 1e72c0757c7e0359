//! The layout of a legacy `.vtk` unstructured grid, walked as VTK 9's
//! `vtkUnstructuredGridReader` and `vtkDataReader` walk it, so that a file
//! VTK would refuse, or read other numbers from, is refused.
//!
//! vtkio 0.7's legacy parser reads some files VTK does not (found by the
//! differential check against VTK 9.7.2, `fuzz/vtk_differential.py`):
//! - a binary array whose header line has words after its last one
//!   (`LOOKUP_TABLE dIELD   efault`): VTK reads the first word and skips
//!   the rest of the line; vtkio's optional `LOOKUP_TABLE` line fails to
//!   parse and it reads the line's own bytes as the first values (28
//!   doubles of 28 wrong, finding 18);
//! - `SCALARS` without its `LOOKUP_TABLE` line, which VTK requires;
//! - more values than a section declares ("Unsupported point attribute
//!   type: 0.143" in VTK, which keeps what it read before);
//! - cells in the layout of a file version other than the header's (VTK
//!   reads `OFFSETS`/`CONNECTIVITY` only from version 5 on);
//! - a `METADATA` block whose `INFORMATION` keys are fewer than it says or
//!   lack their values (VTK reads on into the next sections:
//!   `fuzz/vtk_mutants.py`);
//! - a `bit` scalar (VTK reads 0 and 1, vtkio the ASCII numbers).
//!
//! The walk reads no values for the mesh; it checks the file's words. A
//! word is what C++'s `>>` reads: bytes between ASCII white space (VTK
//! reads at most 255 bytes at once, so a longer word is refused). Header
//! words are compared case-insensitively and exactly (VTK compares
//! prefixes: `scalarsX` is `scalars` to it). ASCII values must be numbers
//! of their array's type as `>>` reads them whole (no `nan`, `inf`, hex
//! or trailing bytes; integers within the type's range), but for the last
//! glued to its `METADATA` block (`0.4METADATA`). Binary values
//! start after the header's line, which must end at its last word (VTK
//! skips up to 255 bytes there, and fails on more), and must lie inside the
//! file. No 256 spaces or carriage returns may follow an array's values on
//! their line (VTK's search for a `METADATA` block loops forever on them).
//!
//! After each array a `METADATA` block may follow (VTK 8+ writes one), on
//! the next line or right after the last value: it ends at an empty line,
//! and its `INFORMATION` keys are read by their counts, and each by the
//! type VTK reads it as (`legacy_keys.rs`, VTK 9.7.2's 157 keys), as VTK
//! reads them ([`Walker::metadata`]), through a model of its stream
//! (`cpp_istream.rs`). The version line VTK reads with `sscanf("%d.%d")`
//! ([`header_major`]).

use super::cpp_istream::{Istream, Number};
use super::{MAX_CELLS, MAX_POINTS};

/// C's `isspace` in the "C" locale, which `>>` skips.
pub(super) fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\r' | 0x0b | 0x0c)
}

/// Whether a line VTK read is empty to it: `strlen(line) == 0`, so empty
/// or starting with a NUL byte.
fn c_empty(line: &[u8]) -> bool {
    line.first().is_none_or(|&b| b == 0)
}

/// The longest word VTK's `ReadString` reads in one piece.
const MAX_WORD: usize = 255;

/// How an array's values are stored.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    /// Bits, packed in binary files, integers in ASCII ones.
    Bit,
    /// An integer of `bytes` bytes in binary files and the range
    /// `min..=max` in ASCII ones.
    Int { bytes: usize, min: i128, max: i128 },
    /// A float of `bytes` bytes (4 or 8).
    Float { bytes: usize },
    /// Strings: in ASCII files one line each, after the header's line; in
    /// binary files length-prefixed ([`binary_strings_len`]).
    Text,
}

/// The array type named `word` (VTK's names, `vtkDataReader::ReadArray`).
fn kind(word: &[u8]) -> Result<Kind, String> {
    let int = |bytes: usize, signed: bool| {
        let bits = 8 * bytes as u32;
        let (min, max) = if signed {
            (-(1i128 << (bits - 1)), (1i128 << (bits - 1)) - 1)
        } else {
            (0, (1i128 << bits) - 1)
        };
        Kind::Int { bytes, min, max }
    };
    Ok(match &word.to_ascii_lowercase()[..] {
        b"bit" => Kind::Bit,
        b"char" | b"signed_char" => int(1, true),
        b"unsigned_char" => int(1, false),
        b"short" => int(2, true),
        b"unsigned_short" => int(2, false),
        // VTK writes vtkIdType arrays as 32-bit integers.
        b"int" | b"vtkidtype" => int(4, true),
        b"unsigned_int" => int(4, false),
        b"long" | b"vtktypeint64" => int(8, true),
        b"unsigned_long" | b"vtktypeuint64" => int(8, false),
        b"float" => Kind::Float { bytes: 4 },
        b"double" => Kind::Float { bytes: 8 },
        b"string" | b"utf8_string" => Kind::Text,
        _ => {
            return Err(format!(
                "array type \"{}\" is not one psi-render reads",
                String::from_utf8_lossy(word)
            ))
        }
    })
}

/// Walk `bytes`, a legacy VTK file, as VTK reads it. The verdict: that it
/// is laid out as VTK reads it, and that point array `scalar` is not a bit
/// array (VTK reads its values as 0 and 1, vtkio an ASCII file's numbers as
/// written) or a string array.
///
/// `Ok(Some(place))` where VTK ends a `METADATA` block (the first such
/// at `place`, "line N" or "byte N") at another line than vtkio's parser,
/// which ends it at its first empty line: where an empty component name
/// or string, or empty lines before a key or among its values, lie inside
/// the block as VTK reads it, or a vector's `DATA 0` ends it early. vtkio
/// would read lines VTK takes for the block's as sections, or the other
/// way round, so the file is handed to vtkio without its blocks
/// ([`metadata_blocks`]).
///
/// With that verdict, the edits that make the file one vtkio 0.7
/// parses, each a byte range and what replaces it (in order, as the walk
/// gives them; those found before the walk's error, if it has one). They
/// cut what VTK reads and vtkio does not, which psi-render does not use:
/// - the data set's own field data (VTK, and ParaView for its time value,
///   write it between the `DATASET` line and `POINTS`, where vtkio's
///   parser requires `POINTS`), cut where VTK ends it;
/// - the attribute sections `GLOBAL_IDS`, `PEDIGREE_IDS` and `EDGE_FLAGS`,
///   at which vtkio stops reading without a word (so every array after one
///   was missing: VTK's own files with cell global ids had no point data),
///   and `TENSORS6`, which it fails on (found writing VTK's attribute kinds
///   with VTK, session 9);
/// - a `FIELD`'s string arrays (`string`, `utf8_string`), which vtkio fails
///   on, with the `FIELD`'s count lowered by as many, or the whole `FIELD`
///   where it holds nothing else (session 27).
///
/// Each cut runs from the keyword or array name to the end of the array's
/// values and `METADATA` block.
pub(crate) fn walk(bytes: &[u8], scalar: &str) -> (Result<Option<String>, String>, Edits) {
    let mut w = Walker::new(bytes, scalar);
    let verdict = w.walk().map(|()| w.divergent.take());
    (verdict, w.foreign)
}

/// [`walk`]'s verdict alone.
#[cfg(test)]
pub(crate) fn check(bytes: &[u8], scalar: &str) -> Result<Option<String>, String> {
    walk(bytes, scalar).0
}

/// Byte ranges of a file and what replaces each.
pub(crate) type Edits = Vec<(std::ops::Range<usize>, Vec<u8>)>;

/// The bytes `n` strings of a binary array take, as
/// `vtkDataReader::ReadArray` reads them: each a big-endian length and its
/// bytes, the length's size in its first byte's top two bits (`11`: 1 byte,
/// the other 6 bits the length; `10`: 2 bytes, 14 bits; `01`: 4 bytes, 30
/// bits; `00`: 8 bytes, all 64), as `vtkDataWriter` writes them. `None`
/// where the file `b` ends first: VTK then reads the rest as empty or
/// partial strings, silently, or for a length past what the machine holds
/// throws (`std::vector<char>(length)`).
pub(crate) fn binary_strings_len(b: &[u8], n: usize) -> Option<usize> {
    let mut at = 0usize;
    for _ in 0..n {
        let first = *b.get(at)?;
        let (head, len) = match first >> 6 {
            3 => (1, u64::from(first & 0x3f)),
            2 => (
                2,
                u64::from(u16::from_be_bytes(*b.get(at..)?.first_chunk()?) & 0x3fff),
            ),
            1 => (
                4,
                u64::from(u32::from_be_bytes(*b.get(at..)?.first_chunk()?) & 0x3fff_ffff),
            ),
            _ => (8, u64::from_be_bytes(*b.get(at..)?.first_chunk()?)),
        };
        at = at
            .checked_add(head)?
            .checked_add(usize::try_from(len).ok()?)?;
        if at > b.len() {
            return None;
        }
    }
    Some(at)
}

/// The byte ranges of the `METADATA` blocks VTK reads, each from its
/// keyword to the end of the empty line that ends it (or of the file).
/// VTK reads a block's `COMPONENT_NAMES` and `INFORMATION` keys, skips any
/// other line and ends the block at an empty line or the file's end;
/// vtkio 0.7's parser stops at a last block that ends the file in a line
/// without its line end ("Parse error: CrLf" on `INFORMATION 0\n\r` and
/// `INFORMATION 0\na` at the end, two fuzzed files VTK 9.7.2 reads,
/// session 14). psi-render uses nothing of the blocks, and hands vtkio the
/// file without them when vtkio's parser fails on it (`mesh.rs`).
pub(crate) fn metadata_blocks(bytes: &[u8]) -> Vec<std::ops::Range<usize>> {
    let mut w = Walker::new(bytes, "");
    let _ = w.walk();
    w.metadata
}

/// `bytes` without the byte ranges `cut` (in order, as the walk gives
/// them; a range that is not past the last one is skipped).
pub(crate) fn without(bytes: &[u8], cut: &[std::ops::Range<usize>]) -> Vec<u8> {
    splice(bytes, cut.iter().map(|r| (r, &[][..])))
}

/// `bytes` with [`walk`]'s `edits` made: each byte range replaced by its
/// bytes (in order; a range that is not past the last one is skipped).
pub(crate) fn spliced(bytes: &[u8], edits: &Edits) -> Vec<u8> {
    splice(bytes, edits.iter().map(|(r, with)| (r, &with[..])))
}

fn splice<'e>(
    bytes: &[u8],
    edits: impl IntoIterator<Item = (&'e std::ops::Range<usize>, &'e [u8])>,
) -> Vec<u8> {
    let mut kept = Vec::with_capacity(bytes.len());
    let mut at = 0;
    for (r, with) in edits {
        if let Some(part) = bytes.get(at..r.start) {
            kept.extend_from_slice(part);
            kept.extend_from_slice(with);
            at = r.end;
        }
    }
    kept.extend_from_slice(bytes.get(at..).unwrap_or_default());
    kept
}

struct Walker<'a> {
    b: &'a [u8],
    pos: usize,
    binary: bool,
    scalar: &'a str,
    /// See [`walk`].
    foreign: Edits,
    /// See [`metadata_blocks`].
    metadata: Vec<std::ops::Range<usize>>,
    /// See [`walk`].
    divergent: Option<String>,
}

/// The type `vtkDataReader::ReadInformation` reads a key it finds as
/// (`SafeDownCast`, in its order), from `super::legacy_keys`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum KeyType {
    /// `DATA v`, a double.
    Double,
    /// `DATA n v₁ … vₙ`, doubles.
    DoubleVector,
    /// `DATA v`, a 64-bit integer.
    IdType,
    /// `DATA v`, an `int`.
    Integer,
    /// `DATA n v₁ … vₙ`, `int`s.
    IntegerVector,
    /// A line `DATA word`.
    String,
    /// `DATA n`, then n lines.
    StringVector,
    /// `DATA v`, an `unsigned long` (VTK 9.7.2 has no key of this type;
    /// `fuzz/vtk_keys.py` writes one a later VTK may have).
    #[allow(dead_code)]
    UnsignedLong,
    /// A key VTK finds and does not read ("is not serializable").
    NotRead,
}

/// The type of the key VTK finds by `name` and `location`, if it finds one.
fn key_type(name: &[u8], location: &[u8]) -> Option<KeyType> {
    let keys = super::legacy_keys::KEYS;
    keys.binary_search_by(|&(n, l, _)| (n.as_bytes(), l.as_bytes()).cmp(&(name, location)))
        .ok()
        .map(|i| keys[i].2)
}

/// `sscanf(line, "NAME %s LOCATION %s")` of a line that starts with
/// `NAME `: both words, or `None` where it reads fewer than two.
fn name_and_location(rest: &[u8]) -> Option<(&[u8], &[u8])> {
    let word = |t: &[u8]| -> Option<(usize, usize)> {
        let start = t.iter().position(|&b| !is_space(b))?;
        let len = t[start..].iter().take_while(|&&b| !is_space(b)).count();
        Some((start, start + len))
    };
    let (s, e) = word(rest)?;
    let after = &rest[e..];
    let after = &after[after.iter().take_while(|&&b| is_space(b)).count()..];
    let after = after.strip_prefix(b"LOCATION")?;
    let (ls, le) = word(after)?;
    Some((&rest[s..e], &after[ls..le]))
}

/// What VTK reads a number key's value, or a vector key's values, into.
fn element(ty: KeyType) -> Number {
    match ty {
        KeyType::Double | KeyType::DoubleVector => Number::Double,
        KeyType::IdType => Number::LONG_LONG,
        KeyType::UnsignedLong => Number::UNSIGNED_LONG,
        _ => Number::INT,
    }
}

/// The white space vtkio 0.7's parser skips before a section
/// (`multispace0`).
fn vtkio_space(c: &u8) -> bool {
    matches!(c, b' ' | b'\t' | b'\r' | b'\n')
}

/// Where vtkio 0.7's parser ends a `METADATA` block whose first line after
/// the keyword's starts at `body` (`parser::meta`): after its first empty
/// line (`\n` or `\r\n`), or at the file's end.
fn vtkio_block_end(b: &[u8], mut at: usize) -> usize {
    while let Some(rest) = b.get(at..).filter(|r| !r.is_empty()) {
        if rest[0] == b'\n' {
            return at + 1;
        }
        if rest.starts_with(b"\r\n") {
            return at + 2;
        }
        at += memchr::memchr(b'\n', rest).map_or(rest.len(), |n| n + 1);
    }
    b.len()
}

/// Which attribute section is being walked.
#[derive(Clone, Copy, PartialEq)]
enum Section {
    Point,
    Cell,
}

impl<'a> Walker<'a> {
    fn new(b: &'a [u8], scalar: &'a str) -> Walker<'a> {
        Walker {
            b,
            pos: 0,
            binary: false,
            scalar,
            foreign: Vec::new(),
            metadata: Vec::new(),
            divergent: None,
        }
    }

    fn walk(&mut self) -> Result<(), String> {
        // `vtkDataReader::ReadHeader`: version line, title line, file type.
        let first = self.line().ok_or("the file is empty")?;
        let version = first
            .strip_prefix(b"# vtk DataFile Version")
            .ok_or("the first line is not \"# vtk DataFile Version x.y\"")?;
        let major = header_major(version);
        self.line().ok_or("the file ends after its first line")?;
        let ty = self.word().ok_or("the file ends before ASCII or BINARY")?;
        self.binary = match &ty.to_ascii_lowercase()[..] {
            b"ascii" => false,
            b"binary" => true,
            _ => return Err(self.at("the file type is neither ASCII nor BINARY")),
        };
        self.keyword("DATASET")?;
        match self.word() {
            Some(w) if w.eq_ignore_ascii_case(b"UNSTRUCTURED_GRID") => {}
            // Other data sets are refused by name when the mesh is taken.
            Some(_) => return Ok(()),
            None => return Err(self.at("the file ends before its data set type")),
        }
        let mut points = None;
        let mut cells = None;
        // `vtkUnstructuredGridReader::ReadMeshSimple`.
        while let Some(word) = self.word() {
            match &word.to_ascii_lowercase()[..] {
                b"field" => self.field(None, self.pos - word.len())?,
                b"points" => {
                    let n = self.count("POINTS")?;
                    let ty = self.header_word("POINTS")?;
                    self.retyped_array("POINTS", ty, n, 3)?;
                    points = Some(n);
                }
                b"cells" => {
                    let n = self.count("CELLS")?;
                    let size = self.count("CELLS")?;
                    if major >= 5 {
                        self.cells(n, size)?;
                    } else {
                        self.legacy_cells(n, size, major)?;
                    }
                }
                b"cell_types" => {
                    let n = self.count("CELL_TYPES")?;
                    // Read as 32-bit integers, without a METADATA block.
                    self.values(kind(b"int")?, n)?;
                    cells = Some(n);
                }
                b"cell_data" => return self.attributes(Section::Cell, points, cells),
                b"point_data" => return self.attributes(Section::Point, points, cells),
                _ => return Err(self.unexpected(word, "a section keyword")),
            }
        }
        Ok(())
    }

    /// `vtkDataReader::ReadPointData` and `ReadCellData`, which continue
    /// into each other.
    fn attributes(
        &mut self,
        mut section: Section,
        points: Option<usize>,
        cells: Option<usize>,
    ) -> Result<(), String> {
        let mut n = self.section_count(section, points, cells)?;
        while let Some(word) = self.word() {
            let start = self.pos - word.len();
            let edits = self.foreign.len();
            let lower = word.to_ascii_lowercase();
            let foreign = matches!(
                &lower[..],
                b"global_ids" | b"pedigree_ids" | b"edge_flags" | b"tensors6"
            );
            match &lower[..] {
                b"scalars" => {
                    let name = self.header_word("SCALARS")?;
                    let ty = self.header_word("SCALARS")?;
                    self.not_bit_scalar(section == Section::Point, name, ty)?;
                    // The header as VTK writes it and vtkio parses it:
                    // `SCALARS name type [n]`, then `LOOKUP_TABLE table` on
                    // the next line. VTK takes any white space between the
                    // words; with a blank line before LOOKUP_TABLE vtkio
                    // read a binary file's densities a byte out of place
                    // (7.4e17 for 46; fuzz/vtk_mutants.py, session 9).
                    let mut gaps = vec![(self.pos, 0, "the SCALARS line")];
                    let mut key = self.header_word("SCALARS")?;
                    let mut components = 1;
                    if !key.eq_ignore_ascii_case(b"lookup_table") {
                        gaps[0].1 = self.pos - key.len();
                        components = self.number_word(
                            key,
                            "SCALARS' component count or its LOOKUP_TABLE line",
                        )?;
                        if components == 0 {
                            return Err(self.at("SCALARS has 0 components"));
                        }
                        gaps.push((self.pos, 0, "SCALARS and its LOOKUP_TABLE line"));
                        key = self.header_word("SCALARS")?;
                    } else {
                        gaps[0].2 = "SCALARS and its LOOKUP_TABLE line";
                    }
                    if !key.eq_ignore_ascii_case(b"lookup_table") {
                        return Err(self.unexpected(key, "LOOKUP_TABLE after SCALARS"));
                    }
                    let last = gaps.len() - 1;
                    gaps[last].1 = self.pos - key.len();
                    for (k, &(from, to, what)) in gaps.iter().enumerate() {
                        self.lines_between(from, to, usize::from(k == last), what)?;
                    }
                    self.header_word("LOOKUP_TABLE")?;
                    self.data_array("SCALARS", ty, n, components)?;
                }
                b"vectors" | b"normals" => {
                    self.header_word("VECTORS/NORMALS")?;
                    let ty = self.header_word("VECTORS/NORMALS")?;
                    self.data_array("VECTORS/NORMALS", ty, n, 3)?;
                }
                b"tensors" | b"tensors6" => {
                    let components = if word.len() == 8 { 6 } else { 9 };
                    self.header_word("TENSORS")?;
                    let ty = self.header_word("TENSORS")?;
                    self.data_array("TENSORS", ty, n, components)?;
                }
                b"texture_coordinates" => {
                    self.header_word("TEXTURE_COORDINATES")?;
                    let dim = self.count("TEXTURE_COORDINATES")?;
                    if !(1..=3).contains(&dim) {
                        return Err(self.at("TEXTURE_COORDINATES dimension is not 1, 2 or 3"));
                    }
                    let ty = self.header_word("TEXTURE_COORDINATES")?;
                    self.data_array("TEXTURE_COORDINATES", ty, n, dim)?;
                }
                b"global_ids" => {
                    self.header_word("GLOBAL_IDS")?;
                    let ty = self.header_word("GLOBAL_IDS")?;
                    self.data_array("GLOBAL_IDS", ty, n, 1)?;
                }
                // Pedigree ids may be strings (`vtkAbstractArray`).
                b"pedigree_ids" => {
                    self.header_word("PEDIGREE_IDS")?;
                    let ty = self.header_word("PEDIGREE_IDS")?;
                    self.array(ty, n, 1)?;
                }
                b"edge_flags" if section == Section::Point => {
                    self.header_word("EDGE_FLAGS")?;
                    let ty = self.header_word("EDGE_FLAGS")?;
                    self.data_array("EDGE_FLAGS", ty, n, 1)?;
                }
                b"color_scalars" => {
                    self.header_word("COLOR_SCALARS")?;
                    let components = self.count("COLOR_SCALARS")?;
                    // Bytes in binary files, floats in ASCII ones.
                    let ty: &[u8] = if self.binary {
                        b"unsigned_char"
                    } else {
                        b"float"
                    };
                    self.array(ty, n, components)?;
                }
                b"lookup_table" => {
                    self.header_word("LOOKUP_TABLE")?;
                    let size = self.count("LOOKUP_TABLE")?;
                    let ty = kind(if self.binary {
                        b"unsigned_char"
                    } else {
                        b"float"
                    })?;
                    // RGBA; no METADATA block after it.
                    let values = size
                        .checked_mul(4)
                        .ok_or_else(|| self.at("too many values"))?;
                    self.values(ty, values)?;
                }
                b"field" => self.field(Some(section), start)?,
                // `ReadPointData` goes on into cell data and `ReadCellData`
                // into point data; neither knows its own keyword again
                // ("Unsupported cell attribute type: cell_data", after which
                // VTK reads no more arrays: a mutant's doubled CELL_DATA
                // line, meshio's files, session 9).
                b"point_data" if section == Section::Cell => {
                    section = Section::Point;
                    n = self.section_count(section, points, cells)?;
                }
                b"cell_data" if section == Section::Point => {
                    section = Section::Cell;
                    n = self.section_count(section, points, cells)?;
                }
                _ => return Err(self.unexpected(word, "an attribute keyword")),
            }
            if foreign {
                self.foreign.truncate(edits); // its values' edits, if any
                self.foreign.push((start..self.pos, Vec::new()));
            }
        }
        Ok(())
    }

    /// The count after `POINT_DATA`/`CELL_DATA`, which must be the mesh's.
    fn section_count(
        &mut self,
        section: Section,
        points: Option<usize>,
        cells: Option<usize>,
    ) -> Result<usize, String> {
        let (name, mesh) = match section {
            Section::Point => ("POINT_DATA", points),
            Section::Cell => ("CELL_DATA", cells),
        };
        let n = self.count(name)?;
        // VTK counts 0 until it has read the section (`numPts`, `numCells`
        // of `vtkUnstructuredGridReader`), and stops at any other count
        // ("Number of points don't match!"): a `METADATA` block whose
        // `COMPONENT_NAMES` are one line short swallows the lines up to the
        // next empty one, `POINTS` among them, and VTK then read no mesh
        // where vtkio read one (session 11, `vtk_differential.py`).
        let m = mesh.unwrap_or(0);
        if m != n {
            return Err(self.at(&format!(
                "{name} {n} does not match the mesh's {m} {}{}",
                if section == Section::Point {
                    "points"
                } else {
                    "cells"
                },
                if mesh.is_none() {
                    " (VTK read no such section before it)"
                } else {
                    ""
                }
            )));
        }
        Ok(n)
    }

    /// `FIELD name arrays`, then per array `name components tuples type`
    /// and its values, or `NULL_ARRAY`.
    ///
    /// Cut from what vtkio 0.7 is handed ([`walk`]): the data
    /// set's field data (`section` `None`) whole, with the blank lines after
    /// it; in point and cell data the string arrays vtkio fails on (in
    /// either encoding), the `FIELD`'s count word (after `start`, its
    /// keyword) lowered by as many, or the whole `FIELD` where it holds
    /// nothing else.
    fn field(&mut self, section: Option<Section>, start: usize) -> Result<(), String> {
        let point_data = section == Some(Section::Point);
        self.header_word("FIELD")?;
        let arrays = self.count("FIELD")?;
        let count = self.word_start(self.pos)..self.pos;
        let edits = self.foreign.len();
        let mut strings = 0;
        for _ in 0..arrays {
            let name = self.header_word("FIELD array")?;
            if name == b"NULL_ARRAY" {
                continue;
            }
            let from = self.line_start(self.pos - name.len());
            let components = self.count("FIELD array")?;
            let tuples = self.count("FIELD array")?;
            let ty = self.header_word("FIELD array")?;
            self.not_bit_scalar(point_data, name, ty)?;
            let text = kind(ty) == Ok(Kind::Text);
            if text && point_data && super::legacy_name_is(name, self.scalar) {
                // `vtkFieldData::AddArray` replaces an array of the same
                // name: of a numeric array and a string one of the
                // scalar's name, VTK keeps whichever comes last.
                return Err(format!(
                    "a point-data string array is named \"{}\": psi-render needs a numeric \
                     scalar, and VTK's reader keeps the last array of a name it reads",
                    self.scalar
                ));
            }
            if tuples == 0 || components == 0 {
                // VTK reads no such array, and with it ends its reading of
                // the attributes, silently: every array after it is gone
                // (fuzz/vtk_mutants.py, session 9: `quality 1 0 float` in
                // the cell data, and VTK had no point data), and so are
                // the FIELD's arrays before it (session 25: 15 of 15 probe
                // files, VTK 9.7.2).
                return Err(self.at(&format!(
                    "the FIELD array \"{}\" has {components} components of {tuples} \
                     tuples; VTK reads none of its FIELD's arrays and no arrays after them",
                    String::from_utf8_lossy(name)
                )));
            }
            self.array(ty, tuples, components)?;
            if text {
                let to = self.line_end(self.pos);
                self.foreign.push((from..to, Vec::new()));
                strings += 1;
            }
        }
        if section.is_none() || (strings > 0 && strings == arrays) {
            let mut to = self.line_end(self.pos);
            if section.is_none() {
                // And the blank lines after it, as before `POINTS`.
                while let Some(n) = (self.b[to..].iter())
                    .position(|&c| !is_space(c) || c == b'\n')
                    .filter(|&n| self.b[to + n] == b'\n')
                {
                    to += n + 1;
                }
            }
            self.foreign.truncate(edits);
            self.foreign.push((self.line_start(start)..to, Vec::new()));
        } else if strings > 0 {
            let left = (arrays - strings).to_string().into_bytes();
            self.foreign.insert(edits, (count, left));
        }
        Ok(())
    }

    /// Where the word that ends at `end` starts.
    fn word_start(&self, end: usize) -> usize {
        let before = &self.b[..end];
        before
            .iter()
            .rposition(|&c| is_space(c))
            .map_or(0, |p| p + 1)
    }

    /// The start of the line of `at`, where only spaces and tabs lie
    /// before it on its line; else `at`.
    fn line_start(&self, at: usize) -> usize {
        let blank = self.b[..at]
            .iter()
            .rev()
            .take_while(|&&c| matches!(c, b' ' | b'\t'));
        let from = at - blank.count();
        if from == 0 || self.b[from - 1] == b'\n' {
            from
        } else {
            at
        }
    }

    /// After `at` and the spaces, tabs and carriage returns that follow
    /// it, and the line end after them if there is one.
    fn line_end(&self, at: usize) -> usize {
        let blank = self.b[at..]
            .iter()
            .take_while(|&&c| matches!(c, b' ' | b'\t' | b'\r'));
        let to = at + blank.count();
        if self.b.get(to) == Some(&b'\n') {
            to + 1
        } else {
            to
        }
    }

    /// Refuse the scalar as a bit array (found by fuzz/vtk_mutants.py).
    fn not_bit_scalar(&self, point_data: bool, name: &[u8], ty: &[u8]) -> Result<(), String> {
        let named = super::legacy_name_is(name, self.scalar);
        if point_data && named && ty.eq_ignore_ascii_case(b"bit") {
            return Err(format!(
                "point array \"{}\" is a bit array; psi-render needs a numeric scalar",
                self.scalar
            ));
        }
        Ok(())
    }

    /// Version 5 cells: `OFFSETS type` and `CONNECTIVITY type` arrays
    /// (`vtkDataReader::ReadCells`; none when there are no offsets).
    fn cells(&mut self, offsets: usize, connectivity: usize) -> Result<(), String> {
        if offsets == 0 {
            return Ok(());
        }
        self.keyword("OFFSETS")?;
        let ty = self.header_word("OFFSETS")?;
        self.retyped_array("OFFSETS", ty, offsets, 1)?;
        self.keyword("CONNECTIVITY")?;
        let ty = self.header_word("CONNECTIVITY")?;
        self.retyped_array("CONNECTIVITY", ty, connectivity, 1)
    }

    /// Cells before version 5: `size` 32-bit integers, each cell its point
    /// count and then its points. VTK reads an ASCII file's `n` cells by
    /// their counts, a binary file's `size` integers: they must agree.
    fn legacy_cells(&mut self, n: usize, size: usize, major: i32) -> Result<(), String> {
        let int = kind(b"int")?;
        if self.binary {
            return self.values(int, size).map(drop);
        }
        let mut read = 0usize;
        for _ in 0..n {
            let word = self
                .word()
                .ok_or_else(|| self.at("the file ends inside CELLS"))?;
            if word.eq_ignore_ascii_case(b"OFFSETS") {
                return Err(self.at(&format!(
                    "CELLS in OFFSETS/CONNECTIVITY form need file version 5 or later; \
                     VTK reads the header's version as {major}"
                )));
            }
            let count = self.number_word(word, "a cell's point count")?;
            self.values(int, count)?;
            read = read
                .checked_add(count)
                .and_then(|r| r.checked_add(1))
                .ok_or_else(|| self.at("too many values"))?;
        }
        if read != size {
            return Err(self.at(&format!(
                "CELLS declares {size} values but its {n} cells have {read}"
            )));
        }
        Ok(())
    }

    /// An array VTK reads as a `vtkDataArray` (points and the attribute
    /// sections other than `FIELD` and `PEDIGREE_IDS`): a string one it
    /// does not take (the cast fails), and reads on out of step; a mutant's
    /// `GLOBAL_IDS gids string` made VTK fail ("Unsupported cell attribute
    /// type: 7") where psi-render read the file (session 9).
    fn data_array(
        &mut self,
        what: &str,
        ty: &[u8],
        tuples: usize,
        components: usize,
    ) -> Result<std::ops::Range<usize>, String> {
        if kind(ty) == Ok(Kind::Text) {
            return Err(self.at(&format!(
                "a {what} array of type {}, which VTK does not read as numbers",
                String::from_utf8_lossy(ty)
            )));
        }
        self.array(ty, tuples, components)
    }

    /// A `POINTS`, `OFFSETS` or `CONNECTIVITY` array, of type `ty` (the
    /// word just read). vtkio 0.7 reads points only as `float` or `double`
    /// and cells only as `vtktypeint64`; VTK reads any numeric type, and
    /// its writer writes a `vtkPoints` of an integer type with that type
    /// (`POINTS 5 int`, `POINTS 5 unsigned_char`: 48 of 48 such files VTK
    /// 9.7.2 wrote and read were refused, finding 104, session 28). An
    /// array of another integer type is handed to vtkio as `double` or
    /// `vtktypeint64`: its type word replaced and, in a binary file, its
    /// values rewritten in 8 big-endian bytes each, the value VTK reads
    /// (an ASCII file's integers are handed over as [`Walker::values`]
    /// hands every ASCII integer: as the number VTK keeps).
    fn retyped_array(
        &mut self,
        what: &str,
        ty: &'a [u8],
        tuples: usize,
        components: usize,
    ) -> Result<(), String> {
        let word = self.pos - ty.len()..self.pos;
        let edits = self.foreign.len();
        let points = what == "POINTS";
        let kind = kind(ty);
        let values = self.data_array(what, ty, tuples, components)?;
        match kind {
            Ok(Kind::Bit) if points => {
                return Err(self.at("a POINTS array of type bit, which psi-render does not read"));
            }
            // VTK 9.7.2 reads these too (17 probe files), although its
            // writer writes `vtktypeint64` only.
            Ok(Kind::Bit | Kind::Float { .. }) if !points => {
                return Err(self.at(&format!(
                    "the {what} array has type {}; psi-render reads cells given as integers",
                    String::from_utf8_lossy(ty)
                )));
            }
            _ => {}
        }
        let (to, limit): (&[u8], _) = match what {
            "POINTS" => (b"double", MAX_POINTS),
            "OFFSETS" => (b"vtktypeint64", MAX_CELLS + 1),
            // Four points a tetrahedron; psi-render reads no other cells.
            _ => (b"vtktypeint64", 4 * MAX_CELLS),
        };
        let Ok(Kind::Int { bytes, min, .. }) = kind else {
            return Ok(()); // points of type float or double
        };
        if ty.eq_ignore_ascii_case(to) {
            return Ok(());
        }
        if tuples > limit {
            return Err(self.at(&format!(
                "{tuples} {} exceed psi-render's limit of {limit}",
                if points { "points" } else { "cell numbers" }
            )));
        }
        self.foreign.insert(edits, (word, to.to_vec()));
        if self.binary {
            let mut out = Vec::with_capacity(values.len() / bytes * 8);
            for v in self.b[values.clone()].chunks_exact(bytes) {
                let mut x = v.iter().fold(0i128, |x, &b| x << 8 | i128::from(b));
                if min < 0 && v[0] & 0x80 != 0 {
                    x -= 1 << (8 * bytes); // two's complement
                }
                out.extend_from_slice(&if points {
                    (x as f64).to_be_bytes() // rounded to nearest, as C++ converts
                } else {
                    (x as u64).to_be_bytes() // the same bits for an `unsigned_long`
                });
            }
            self.foreign.push((values, out));
        }
        Ok(())
    }

    /// An array (`vtkDataReader::ReadArray`): its values, then any
    /// `METADATA` block. The values' bytes (see [`Walker::values`]).
    fn array(
        &mut self,
        ty: &[u8],
        tuples: usize,
        components: usize,
    ) -> Result<std::ops::Range<usize>, String> {
        let kind = kind(ty).map_err(|e| self.at(&e))?;
        let values = tuples
            .checked_mul(components)
            .ok_or_else(|| self.at("too many values"))?;
        let read = self.values(kind, values)?;
        self.metadata(components)?;
        Ok(read)
    }

    /// `values` values of `kind`, and the bytes they take: in a binary
    /// file exactly theirs, in an ASCII one from the first value's start to
    /// the last one's end.
    fn values(&mut self, kind: Kind, values: usize) -> Result<std::ops::Range<usize>, String> {
        if values == 0 {
            return Ok(self.pos..self.pos); // VTK reads nothing, not even the line's end
        }
        if kind == Kind::Text && !self.binary {
            // `my_getline` for the rest of the header's line, then one
            // line per string, of any length.
            self.line()
                .ok_or_else(|| self.at("the file ends inside a string array"))?;
            let start = self.pos;
            for _ in 0..values {
                self.line()
                    .ok_or_else(|| self.at("the file ends inside a string array"))?;
            }
            return Ok(start..self.pos);
        }
        if self.binary {
            // The header's line ends at its last word.
            let after = self.pos;
            while self.pos < self.b.len() && matches!(self.b[self.pos], b' ' | b'\t' | b'\r') {
                self.pos += 1;
            }
            // Finding 94 (session 24): VTK reads the rest of the line with
            // `getline(line, 256)`, which fails on 256 bytes or more; the
            // values are then never read, and VTK refused 2 of 2 such files
            // ("Unrecognized keyword") that psi-render read.
            if self.pos - after > 255 {
                return Err(self.at(
                    "the header line before binary values has 256 or more blanks after its \
                     last word, which VTK's reader does not read past",
                ));
            }
            if self.b.get(self.pos) != Some(&b'\n') {
                return Err(
                    self.at("binary values must start on the line after their header, \
                     which has words after its last one"),
                );
            }
            // Between its words only spaces and tabs (and a carriage return
            // at its end): VTK skips any white space there, but vtkio's
            // optional `LOOKUP_TABLE` line then fails to parse and it reads
            // the line as values (`LOOKUP_TABLE \r\r\rault`: 28 densities
            // of 28 wrong, found by AFL++ and the VTK differential).
            let start = memchr::memrchr(b'\n', &self.b[..self.pos]).map_or(0, |p| p + 1);
            let line = &self.b[start..self.pos];
            let line = line.strip_suffix(b"\r").unwrap_or(line);
            if line.iter().any(|&b| matches!(b, b'\r' | 0x0b | 0x0c)) {
                return Err(self.at(
                    "the header line before binary values has a carriage return or form \
                     feed between its words",
                ));
            }
            // Nor a byte that is not ASCII: vtkio's line failed to parse on
            // `LOOKUP_TABLE l\x81okup_table`, and it read the line as the
            // densities (AFL++, session 9: 54,345,004 for 0.0039). VTK's
            // writer %-encodes such bytes in names.
            if !line.is_ascii() {
                return Err(self.at(
                    "the header line before binary values has a byte that is not ASCII \
                     (VTK's writer encodes such bytes as %XX)",
                ));
            }
            self.pos += 1;
            let start = self.pos;
            let len = match kind {
                Kind::Bit => Some(values.div_ceil(8)),
                Kind::Int { bytes, .. } | Kind::Float { bytes } => values.checked_mul(bytes),
                Kind::Text => binary_strings_len(&self.b[self.pos..], values),
            };
            let end = len
                .and_then(|l| self.pos.checked_add(l))
                .filter(|&e| e <= self.b.len())
                .ok_or_else(|| self.at("the file ends inside an array's values"))?;
            self.pos = end;
            return Ok(start..end);
        }
        let fine = |word: &[u8]| match kind {
            // VTK 9.7.2 crashes on a bit outside a 64-bit integer's range
            // (session 19: 9223372036854775808 and -9223372036854775809 in
            // a field array; 9223372036854775807 it reads).
            Kind::Bit => integer(word).is_some_and(|v| i64::try_from(v).is_ok()),
            Kind::Int { bytes, min, max } => kept_integer(word, bytes, min, max).is_some(),
            Kind::Float { bytes } => decimal(word, bytes),
            Kind::Text => true,
        };
        let mut start = self.pos;
        for k in 0..values {
            let mut word = self
                .word()
                .ok_or_else(|| self.at("the file ends inside an array's values"))?;
            if k == 0 {
                start = self.pos - word.len();
            }
            // The last value glued to a `METADATA` block (`0.4METADATA`):
            // `>>` reads the number and stops at the `M`, which no number
            // holds, and VTK finds the block there (VTK 9.7.2 read 0.4, or
            // 0 from `0.METADATA`, and the block; session 16).
            if k + 1 == values && !fine(word) {
                let glued = (word.iter())
                    .position(|&b| b.eq_ignore_ascii_case(&b'm'))
                    .filter(|&m| {
                        (word[m..].get(..8)).is_some_and(|w| w.eq_ignore_ascii_case(b"metadata"))
                    });
                if let Some(m) = glued.filter(|&m| fine(&word[..m])) {
                    self.pos -= word.len() - m;
                    word = &word[..m];
                }
            }
            if matches!(kind, Kind::Float { .. }) && non_finite(word) {
                let shown = String::from_utf8_lossy(word);
                return Err(self.at(&format!(
                    "found \"{shown}\", which VTK reads as NaN or ±∞ and the legacy parser \
                     used here (vtkio 0.7) does not read"
                )));
            }
            let Kind::Int { bytes, min, max } = kind else {
                if !fine(word) {
                    return Err(self.unexpected(word, "a number of the array's type"));
                }
                continue;
            };
            let v = integer(word)
                .filter(|&v| readable(v, bytes, min, max))
                .ok_or_else(|| self.unexpected(word, "a number of the array's type"))?;
            // Handed to vtkio as the number VTK keeps, where it is written
            // otherwise: vtkio reads no sign before an unsigned number, and
            // no number outside the type's range.
            if !(min..=max).contains(&v) || !canonical(word) {
                let kept = wrapped(v, bytes, min, max).to_string().into_bytes();
                self.foreign.push((self.pos - word.len()..self.pos, kept));
            }
        }
        Ok(start..self.pos)
    }

    /// After an array, VTK pops blank lines and reads a `METADATA` block
    /// if one follows: lines up to an empty one, of which `COMPONENT_NAMES`
    /// is followed by one line per component and `INFORMATION n` by `n`
    /// keys (`vtkDataReader::ReadInformation`): a `NAME key LOCATION
    /// class` line and its `DATA` line. VTK reads a key's values by their
    /// count, across lines, and skips empty lines between keys, so a count
    /// that is wrong makes it read the sections after the block as values
    /// (fuzz/vtk_mutants.py: 40 of 54 differences from VTK were such
    /// blocks); each is refused here.
    fn metadata(&mut self, components: usize) -> Result<(), String> {
        // VTK pops blank lines (spaces and carriage returns, then a line
        // feed) and looks for `METADATA` where the next line starts: after
        // a value on its own line (`0 METADATA`) it is not a block but an
        // unknown keyword (AFL++, session 8).
        let mut at = self.pos;
        let mut i = at;
        while i < self.b.len() && matches!(self.b[i], b' ' | b'\r' | b'\n') {
            if self.b[i] == b'\n' {
                at = i + 1;
            } else if i + 1 - at >= 256 {
                // Finding 95 (session 24): VTK peeks 256 bytes at a time
                // for the block and, where all are spaces or carriage
                // returns, peeks the same 256 again: it never returns
                // (VTK 9.7.2 ran more than 10 s on 5 of 5 such files, and
                // read those of 255).
                return Err(self.at(
                    "256 or more spaces or carriage returns follow an array's values on \
                     their line, on which VTK's reader loops forever",
                ));
            }
            i += 1;
        }
        let Some(next) = self.b.get(at..at + 8) else {
            return Ok(());
        };
        if !next.eq_ignore_ascii_case(b"metadata") {
            return Ok(());
        }
        self.pos = at;
        // (A block glued to the last value keeps the line end it closes
        // with, when it is cut from the file: the value stays apart from
        // the next line.)
        let glued = at > 0 && self.b[at - 1] != b'\n';
        // VTK reads the block's lines with `ReadLine`, which keeps 255
        // bytes of a longer line and skips the rest, and the keys' values
        // with `>>`, through one stream ([`Istream`]).
        let mut s = Istream::new(self.b, self.pos);
        s.read_line(); // METADATA
        let block = at;
        let body = s.pos;
        // vtkio 0.7 ends the block at its first empty line (`\n` or
        // `\r\n`), and reads what follows as sections, after white space.
        let io_end = vtkio_block_end(self.b, body);
        // Where VTK's block ends: after the line that ends it, or at the
        // file's end, where VTK reads no more of the file.
        let end = loop {
            let Some(line) = s.read_line() else {
                break self.b.len();
            };
            // VTK ends the block at a line whose `strlen` is 0: empty, or
            // starting with a NUL byte, as binary values after a block
            // without its blank line do (libFuzzer, session 9: VTK then
            // met "METADATA" as a keyword and read no more arrays).
            if c_empty(line) {
                break s.pos;
            }
            let lower = line.to_ascii_lowercase();
            if lower.starts_with(b"component_names") {
                // Finding 98 (session 25): VTK reads each name with
                // `ReadLine`, an empty one too (VTK writes one for a
                // component without a name), and ends the block at the
                // first empty line after them; vtkio's block ends at the
                // first empty line. Of `x`, an empty line and a FIELD, VTK
                // took the FIELD's line for a name and lost its arrays, and
                // psi-render read them (2 of 5 probe files; a third lost
                // the FIELD to vtkio and was refused saying the file had no
                // such array). Such blocks are the two ends compared below.
                for _ in 0..components {
                    if s.read_line().is_none() {
                        return Err(self.at_pos(s.pos, "the file ends inside COMPONENT_NAMES"));
                    }
                }
            } else if let Some(n) = lower.strip_prefix(b"information") {
                // `sscanf(line, "information %d", &numKeys)`: any white
                // space or none, a sign and the digits up to another byte
                // (`information1`, `INFORMATION 2\t3` and `INFORMATION 1x`
                // are 1, 2 and 1 keys). With no number `numKeys` is not
                // set; VTK 9.7.2 read the 2 corpus files of that kind
                // (`INFORMATIONA`, `INFORMATION +`) as of no keys, as the walk
                // does. (Finding 96, session 24: the walk took the first
                // word whole and read 0 keys of `2\t3`, where VTK read 2 and
                // no cells.)
                let number = stream_digits(n);
                let keys = if number.iter().any(u8::is_ascii_digit) {
                    integer(number)
                        .and_then(|k| i32::try_from(k).ok())
                        .ok_or_else(|| {
                            self.at_pos(s.pos, "an INFORMATION count out of int's range")
                        })?
                } else {
                    0
                };
                self.information(&mut s, keys)?;
                if s.fail {
                    // VTK's stream failed after the last key: VTK reads no
                    // more of the file. What follows the failed value's
                    // line and vtkio's end of the block it loses (session
                    // 26: of a key's `DATA 2`, an empty line and a FIELD,
                    // VTK read `FIELD` for a value and no FIELD arrays),
                    // unless that is white space.
                    let rest = &self.b[s.pos..];
                    let line_end = memchr::memchr(b'\n', rest).map_or(rest.len(), |n| n + 1);
                    let from = (s.pos + line_end).max(io_end);
                    if !self.b[from..].iter().all(vtkio_space) {
                        return Err(self.at_pos(
                            s.pos,
                            "an INFORMATION key's value VTK's stream fails on, after which \
                             VTK reads no more of the file",
                        ));
                    }
                    break self.b.len();
                }
            }
        };
        // Where VTK's end is elsewhere than vtkio's, with more than white
        // space between the two, the file is handed to vtkio without its
        // blocks. (Session 25 refused such binary files, whose blocks VTK
        // reads on into binary values line by line: 34 of them read so had
        // other cells than VTK. Read through the stream's model, 0 of the
        // 14,567 binary probe files of session 26 psi-render reads differ
        // from VTK.)
        let between = &self.b[end.min(io_end)..end.max(io_end)];
        if !between.iter().all(vtkio_space) && self.divergent.is_none() {
            self.divergent = Some(self.place(block));
        }
        let kept = usize::from(glued && end > body && self.b[end - 1] == b'\n');
        self.metadata.push(block..end - kept);
        self.pos = end;
        Ok(())
    }

    /// The `INFORMATION` block's `keys` keys, read as `vtkDataReader::
    /// ReadInformation` reads them, through its stream ([`Istream`]):
    /// - empty lines before a key are skipped;
    /// - a line that does not start with `NAME ` takes the key's place
    ///   ("Ignoring line in INFORMATION block"), as does a `NAME` line
    ///   without `LOCATION`, a key VTK does not find by its name and
    ///   location ([`key_type`]), and one of a type VTK does not read;
    /// - a key it finds it reads by its type: a word that starts with
    ///   `DATA` and a number, read as `>>` reads them (across lines, past
    ///   empty ones, and of a word's first bytes: `1.5x` is the `int` 1),
    ///   then the rest of the line; a count and that many numbers; a line
    ///   (a string's); a count, the rest of its line and that many lines.
    ///
    /// Where VTK's stream has failed after the last key (a number it does
    /// not read, or the file's end), `s.fail` is left set: VTK reads no
    /// more of the file.
    ///
    /// Finding 100 (session 25) read keys by their types; this reading of
    /// their values through the stream is finding 101 (session 26): the
    /// walk had refused every key whose values were not on its `DATA` line
    /// as whole words (VTK read 113 of 600 sampled refused files).
    fn information(&mut self, s: &mut Istream<'a>, keys: i32) -> Result<(), String> {
        // `ReadString`, which must start with `DATA`, before `Read` of a
        // number or count.
        let tag = |s: &mut Istream| s.read_string().is_some_and(|w| w.starts_with(b"DATA"));
        for _ in 0..keys.max(0) {
            let line = loop {
                let Some(line) = s.read_line() else {
                    // "Unexpected EOF while parsing INFORMATION section."
                    return Err(self.at_pos(
                        s.pos,
                        "INFORMATION declares more keys than its block holds (VTK reports \
                         the file's end)",
                    ));
                };
                if !c_empty(line) {
                    break line;
                }
                if s.stuck() {
                    return Err(self.at_pos(
                        s.pos,
                        "an INFORMATION key's value VTK's stream fails on, before another \
                         key: VTK's reader then reads empty lines forever and never returns",
                    ));
                }
            };
            let key = line
                .strip_prefix(b"NAME ")
                .and_then(name_and_location)
                .and_then(|(name, location)| key_type(name, location));
            let Some(ty) = key else { continue };
            match ty {
                KeyType::Double | KeyType::IdType | KeyType::Integer | KeyType::UnsignedLong => {
                    if tag(s) && s.read_number(element(ty)) {
                        s.read_line(); // "Pop off the trailing newline"
                    }
                }
                KeyType::DoubleVector | KeyType::IntegerVector | KeyType::StringVector => {
                    let Some(n) = (if tag(s) { s.read_int() } else { None }) else {
                        continue;
                    };
                    if n < 0 && ty != KeyType::StringVector {
                        // `std::vector::reserve` of a negative `int` throws:
                        // VTK 9.7.2 reported an error on 4 of 4 probe files,
                        // at the file's end too.
                        return Err(self.at_pos(
                            s.pos,
                            "an INFORMATION vector key of a negative count, on which VTK's \
                             reading fails",
                        ));
                    }
                    if n > (self.b.len() - s.pos) as i128 && ty != KeyType::StringVector {
                        // VTK reserves the count's values before it reads
                        // them (up to 16 GiB, which may fail).
                        return Err(self.at_pos(
                            s.pos,
                            "an INFORMATION vector key of a count larger than the rest of the \
                             file could hold (VTK reserves memory for that many values first)",
                        ));
                    }
                    if ty == KeyType::StringVector {
                        s.read_line();
                        if n == 0 {
                            // `info->Set(svKey, nullptr, 0)` takes the null
                            // pointer for a string: VTK 9.7.2 crashed on 16
                            // of 16 probe files, psi-render had read them.
                            return Err(self.at_pos(
                                s.pos,
                                "a string vector INFORMATION key of DATA 0, on which VTK crashes",
                            ));
                        }
                        for _ in 0..n {
                            if s.read_line().is_none() {
                                break;
                            }
                        }
                    } else if n > 0 {
                        // (Of a vector's `DATA 0` VTK reads no more: the
                        // rest of its line is left to the next read; after
                        // the last key the block's loop reads it, and an
                        // empty one ends the block: finding 96, session 24.)
                        for _ in 0..n {
                            if !s.read_number(element(ty)) {
                                break;
                            }
                        }
                        s.read_line();
                    }
                }
                // `ReadLine`, then `sscanf(line, "DATA %s")`: whatever the
                // line, VTK has read it.
                KeyType::String => {
                    s.read_line();
                }
                KeyType::NotRead => {}
            }
        }
        Ok(())
    }

    /// The rest of the current line, without its `\n`.
    fn line(&mut self) -> Option<&'a [u8]> {
        let rest = self.b.get(self.pos..).filter(|r| !r.is_empty())?;
        let (line, used) = match memchr::memchr(b'\n', rest) {
            Some(n) => (&rest[..n], n + 1),
            None => (rest, rest.len()),
        };
        self.pos += used;
        Some(line)
    }

    /// The next word, or `None` at the end of the file. A word longer than
    /// VTK reads at once ends the walk (see [`Walker::header_word`]).
    fn word(&mut self) -> Option<&'a [u8]> {
        while self.pos < self.b.len() && is_space(self.b[self.pos]) {
            self.pos += 1;
        }
        let start = self.pos;
        while self.pos < self.b.len() && !is_space(self.b[self.pos]) {
            self.pos += 1;
        }
        (self.pos > start).then(|| &self.b[start..self.pos])
    }

    /// Refuse the header unless exactly `want` line ends lie between
    /// `from` and `to`.
    fn lines_between(&self, from: usize, to: usize, want: usize, what: &str) -> Result<(), String> {
        let got = memchr::memchr_iter(b'\n', &self.b[from..to]).count();
        if got == want {
            return Ok(());
        }
        Err(self.at(&format!(
            "{got} line ends within {what}, where VTK's writer puts {want} (vtkio 0.7 reads \
             such a header otherwise)"
        )))
    }

    /// A header's next word, which must exist and be at most 255 bytes.
    fn header_word(&mut self, what: &str) -> Result<&'a [u8], String> {
        let word = self
            .word()
            .ok_or_else(|| self.at(&format!("the file ends inside a {what} header")))?;
        if word.len() > MAX_WORD {
            return Err(self.at(&format!(
                "a word of {} bytes in a {what} header (VTK reads at most {MAX_WORD})",
                word.len()
            )));
        }
        Ok(word)
    }

    /// The next word, which must be `keyword` (any case).
    fn keyword(&mut self, keyword: &str) -> Result<(), String> {
        match self.word() {
            Some(w) if w.eq_ignore_ascii_case(keyword.as_bytes()) => Ok(()),
            Some(w) => Err(self.unexpected(w, keyword)),
            None => Err(self.at(&format!("the file ends before {keyword}"))),
        }
    }

    /// A count: the next word, a non-negative decimal integer.
    fn count(&mut self, what: &str) -> Result<usize, String> {
        let word = self.header_word(what)?;
        self.number_word(word, &format!("a count in a {what} header"))
    }

    fn number_word(&self, word: &[u8], what: &str) -> Result<usize, String> {
        integer(word)
            .and_then(|v| usize::try_from(v).ok())
            .ok_or_else(|| self.unexpected(word, what))
    }

    /// Where byte `pos` is: its line in an ASCII file, else the byte.
    fn place(&self, pos: usize) -> String {
        let pos = pos.min(self.b.len());
        if self.binary {
            format!("byte {pos}")
        } else {
            format!(
                "line {}",
                1 + memchr::memchr_iter(b'\n', &self.b[..pos]).count()
            )
        }
    }

    /// `message`, placed in the file.
    fn at(&self, message: &str) -> String {
        self.at_pos(self.pos, message)
    }

    /// `message`, placed at byte `pos` of the file.
    fn at_pos(&self, pos: usize, message: &str) -> String {
        format!("{message} ({})", self.place(pos))
    }

    fn unexpected(&self, word: &[u8], expected: &str) -> String {
        let shown: String = String::from_utf8_lossy(&word[..word.len().min(40)])
            .chars()
            .map(|c| if c.is_control() { '?' } else { c })
            .collect();
        let more = if word.len() > 40 { "…" } else { "" };
        self.at(&format!("found \"{shown}{more}\" where {expected} belongs"))
    }
}

/// What a C or C++ integer read (`>>`, `sscanf("%d")`) takes of `text`:
/// white space skipped ([`is_space`]), then a sign and the digits up to
/// the first other byte. Without a digit it reads no number.
pub(super) fn stream_digits(text: &[u8]) -> &[u8] {
    let start = text
        .iter()
        .position(|&b| !is_space(b))
        .unwrap_or(text.len());
    let text = &text[start..];
    let signed = usize::from(matches!(text.first(), Some(b'+' | b'-')));
    let digits = text[signed..]
        .iter()
        .take_while(|b| b.is_ascii_digit())
        .count();
    &text[..signed + digits]
}

/// `[+-]?[0-9]+` as an integer (C++ `>>` into an integer reads this).
pub(super) fn integer(word: &[u8]) -> Option<i128> {
    let (negative, digits) = match word.first() {
        Some(b'-') => (true, &word[1..]),
        Some(b'+') => (false, &word[1..]),
        _ => (false, word),
    };
    if digits.is_empty() || digits.len() > 38 {
        return None; // 38 digits fit an i128; every VTK type is narrower
    }
    let mut v: i128 = 0;
    for &d in digits {
        if !d.is_ascii_digit() {
            return None;
        }
        v = v * 10 + i128::from(d - b'0');
    }
    Some(if negative { -v } else { v })
}

/// The integer VTK keeps of `word`, a value of an ASCII array of a type
/// of `bytes` bytes and the range `min..=max`; `None` where VTK's read
/// fails (`vtkDataReader::Read`, `>>` into the type, libstdc++'s
/// `num_get`):
/// - a byte is read as an `int` and its low 8 bits kept (`Read(char*)`):
///   VTK's writer writes a `char` array's bytes unsigned, -100 as 156
///   (finding 105, session 28: such files VTK wrote and read were
///   refused);
/// - another signed type fails outside its range;
/// - an unsigned one takes a `-` too, fails where the digits exceed its
///   range, and wraps a negative value (`-1` is its largest).
fn kept_integer(word: &[u8], bytes: usize, min: i128, max: i128) -> Option<i128> {
    integer(word)
        .filter(|&v| readable(v, bytes, min, max))
        .map(|v| wrapped(v, bytes, min, max))
}

/// Whether VTK's read of the integer `v` succeeds ([`kept_integer`]).
fn readable(v: i128, bytes: usize, min: i128, max: i128) -> bool {
    if bytes == 1 {
        (i128::from(i32::MIN)..=i128::from(i32::MAX)).contains(&v)
    } else if min < 0 {
        (min..=max).contains(&v)
    } else {
        -max <= v && v <= max
    }
}

/// The value VTK keeps of a [`readable`] integer `v`.
fn wrapped(v: i128, bytes: usize, min: i128, max: i128) -> i128 {
    if bytes == 1 {
        if min < 0 {
            i128::from(v as i8)
        } else {
            i128::from(v as u8)
        }
    } else if v < 0 && min == 0 {
        v + max + 1
    } else {
        v
    }
}

/// Whether `word`, an integer ([`integer`]), is written as Rust writes
/// its value: no `+`, no leading zero, no `-0`.
fn canonical(word: &[u8]) -> bool {
    let digits = word.strip_prefix(b"-").unwrap_or(word);
    matches!(digits, [b'1'..=b'9', ..]) || word == b"0"
}

/// Whether `word` is `[+-]?(nan|inf|infinity)` in any case, which VTK's
/// legacy reader reads as NaN or ±∞ (VTK 9.7.2, session 23: 13 such words
/// in a point coordinate and a scalar, each read; `nan(1)`, `nanx`, `na`,
/// `infx`, `infinit` and `1.#INF` it does not read, and then reads no
/// cells). vtkio 0.7's parser stops at them ("Parse error: Digit"), so
/// they are refused, saying so.
fn non_finite(word: &[u8]) -> bool {
    let unsigned = match word.first() {
        Some(b'+' | b'-') => &word[1..],
        _ => word,
    };
    [&b"nan"[..], b"inf", b"infinity"]
        .iter()
        .any(|w| unsigned.eq_ignore_ascii_case(w))
}

/// Whether `word` is `[+-]?(d+[.d*]|.d+)([eE][+-]?d+)?`, a float C++ `>>`
/// reads whole (no `nan`, `inf` or hexadecimal), finite in `bytes` bytes
/// (`>>` fails on overflow). Parsed only when it has an exponent or 39
/// digits before its point: below that every such word is finite.
pub(super) fn decimal(word: &[u8], bytes: usize) -> bool {
    let mut i = usize::from(matches!(word.first(), Some(b'+' | b'-')));
    let digits = |i: &mut usize| {
        let start = *i;
        while word.get(*i).is_some_and(u8::is_ascii_digit) {
            *i += 1;
        }
        *i - start
    };
    let whole = digits(&mut i);
    let mut mantissa = whole;
    if word.get(i) == Some(&b'.') {
        i += 1;
        mantissa += digits(&mut i);
    }
    if mantissa == 0 {
        return false;
    }
    let exponent = matches!(word.get(i), Some(b'e' | b'E'));
    if exponent {
        i += 1;
        if matches!(word.get(i), Some(b'+' | b'-')) {
            i += 1;
        }
        if digits(&mut i) == 0 {
            return false;
        }
    }
    if i != word.len() {
        return false;
    }
    if !exponent && whole < 39 {
        return true;
    }
    let Some(v) = std::str::from_utf8(word)
        .ok()
        .and_then(|w| w.parse::<f64>().ok())
    else {
        return false;
    };
    if bytes == 4 {
        (v as f32).is_finite()
    } else {
        v.is_finite()
    }
}

/// The file's major version as VTK reads it from the first line's rest,
/// after `# vtk DataFile Version` (`vtkDataReader::ReadHeader`): with
/// `sscanf("%d.%d")`, which must read both numbers, else the version is
/// 0.0. Each number is what a C integer read takes ([`stream_digits`]:
/// white space skipped, a sign, digits), and must lie in `int`'s range:
/// VTK 9.7.2 read `+5.1`, `\v5.1` and `5. 1` as 5 and `5`, `5.`,
/// `5 .1`, `2147483648.1` and `5.99999999999` as 0 (finding 99, session
/// 25: the walk had taken `2147483653.1` as a version 5 file and read its
/// cells, where VTK read version 0 and refused them, and refused `+5.1`
/// and `\v5.1`).
fn header_major(rest: &[u8]) -> i32 {
    header_version(rest).map_or(0, |(major, _)| major)
}

/// The major and minor version `sscanf(rest, "%d.%d")` reads, if it reads
/// both (see [`header_major`]).
fn header_version(rest: &[u8]) -> Option<(i32, i32)> {
    let int = |t: &[u8]| -> Option<(i32, usize)> {
        let skip = t.iter().position(|&b| !is_space(b)).unwrap_or(t.len());
        let digits = stream_digits(&t[skip..]);
        let v = i32::try_from(integer(digits)?).ok()?;
        Some((v, skip + digits.len()))
    };
    let (major, end) = int(rest)?;
    let minor = rest[end..].strip_prefix(b".")?;
    int(minor).map(|(minor, _)| (major, minor))
}

/// `bytes` with its version line written as vtkio 0.7 parses one, where
/// VTK reads it and vtkio does not (`+5.1`, `\v5.1`, `5.1x`, `5`: session
/// 25, 258 of 1,482 `fuzz/vtk_edits.py legacy-version` files VTK read had
/// been refused for vtkio's "Parse error"). vtkio does not use the
/// version; the walk reads the original line as VTK does. The version is
/// written as VTK reads it, 0.0 where VTK reads none, and a negative
/// number (VTK's `-5.1`, read as a version before 5) as 0.
pub(crate) fn vtkio_version_line(bytes: &[u8]) -> Option<Vec<u8>> {
    const PREFIX: &[u8] = b"# vtk DataFile Version";
    let end = memchr::memchr(b'\n', bytes).unwrap_or(bytes.len());
    let rest = bytes[..end].strip_prefix(PREFIX)?;
    let (major, minor) = header_version(rest).unwrap_or((0, 0));
    let line = format!(" {}.{}", major.max(0), minor.max(0));
    let trimmed = rest.strip_suffix(b"\r").unwrap_or(rest);
    if trimmed.trim_ascii_end() == line.as_bytes() {
        return None;
    }
    Some([PREFIX, line.as_bytes(), &bytes[end..]].concat())
}

#[cfg(test)]
mod tests {
    use super::{check, decimal, header_major, integer, kept_integer, kind, spliced, walk, Kind};

    const HEAD: &str = "# vtk DataFile Version 5.1\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n";

    fn check_d(bytes: &[u8]) -> Result<(), String> {
        check(bytes, "d").map(|_| ())
    }

    fn ascii(body: &str) -> Result<(), String> {
        check(format!("{HEAD}{body}").as_bytes(), "d").map(|_| ())
    }

    #[test]
    fn header_versions_are_read_as_vtk_reads_them() {
        // VTK 9.7.2's GetFileMajorVersion() of `# vtk DataFile Version` and
        // each of these (session 25).
        for (rest, major) in [
            (" 5.1", 5),
            (" +5.1", 5),
            (" \t5.1", 5),
            (" \x0b5.1", 5),
            (" 5.1x", 5),
            (" 05.1", 5),
            (" -5.1", -5),
            (" 5. 1", 5),
            (" 5.+1", 5),
            (" 5.-1", 5),
            (" 2147483647.1", 2147483647),
            (" -2147483648.1", -2147483648),
            (" 5.1.2", 5),
            ("5.1", 5),
            (" \r5.1", 5),
            (" 5", 0),
            (" 5.", 0),
            (" 5 .1", 0),
            (" +-5.1", 0),
            (" 2147483648.1", 0),
            (" -2147483649.1", 0),
            (" 99999999999.1", 0),
            (" 5.99999999999", 0),
            (" x5.1", 0),
            (" .5", 0),
            (" 0x5.1", 0),
            (" 5e0.1", 0),
            (" 5,1", 0),
            (" 5..1", 0),
            (" + 5.1", 0),
            ("", 0),
        ] {
            assert_eq!(header_major(rest.as_bytes()), major, "{rest:?}");
        }
    }

    #[test]
    fn numbers_are_read_as_cpp_reads_them_whole() {
        for ok in [
            "0", "-1.5", "+.5", "1.", "2e3", "1E-7", "-0", "3e38", "1e300", "1e-400",
        ] {
            assert!(decimal(ok.as_bytes(), 8), "{ok}");
        }
        for bad in [
            "nan", "inf", "0x1p3", "1.5a", ".", "e5", "1e", "1e+", "--1", "", "1e309",
        ] {
            assert!(!decimal(bad.as_bytes(), 8), "{bad}");
        }
        // Overflow of the type: `>>` fails, VTK refuses the file.
        assert!(decimal(b"3e38", 4) && !decimal(b"4e38", 4));
        let digits = "9".repeat(39);
        assert!(!decimal(digits.as_bytes(), 4) && decimal(digits.as_bytes(), 8));
        assert!(integer(&[b'9'; 38]).is_some_and(|v| v > 0));
        assert_eq!(integer(&[b'9'; 39]), None);
        assert_eq!(integer(b"-12"), Some(-12));
        assert_eq!(integer(b"+7"), Some(7));
        for bad in ["+-1", "-+1", "1.0", "", "-", "12a"] {
            assert!(integer(bad.as_bytes()).is_none(), "{bad}");
        }
    }

    #[test]
    fn a_well_formed_file_passes() {
        let body = "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n\
                    METADATA\nINFORMATION 0\n\n\
                    CELLS 2 4\nOFFSETS vtktypeint64\n0 4\nCONNECTIVITY vtktypeint64\n0 1 2 3\n\
                    CELL_TYPES 1\n10\n\
                    POINT_DATA 4\nSCALARS d double 1\nLOOKUP_TABLE default\n1 2 3 4\n\
                    CELL_DATA 1\nFIELD f 1\nq 1 1 int\n7\n";
        ascii(body).unwrap();
    }

    #[test]
    fn integers_are_kept_as_vtk_keeps_them() {
        // VTK 9.7.2 read each `Some` of these as a scalar's first value,
        // the same as psi-render now, and refused the files of the
        // `None`s (session 28, one file each; 387 probe files of such
        // values as coordinates, scalars and FIELD arrays read the same).
        let kept = |word: &str, ty: &str| match kind(ty.as_bytes()) {
            Ok(Kind::Int { bytes, min, max }) => kept_integer(word.as_bytes(), bytes, min, max),
            other => panic!("{ty}: {other:?}"),
        };
        for (word, ty, want) in [
            ("156", "char", Some(-100)),
            ("156", "signed_char", Some(-100)),
            ("-100", "unsigned_char", Some(156)),
            ("300", "unsigned_char", Some(44)),
            ("-129", "char", Some(127)),
            ("2147483647", "char", Some(-1)),
            ("2147483648", "char", None),
            ("-2147483648", "unsigned_char", Some(0)),
            ("+5", "unsigned_char", Some(5)),
            ("-0", "unsigned_short", Some(0)),
            ("-1", "unsigned_short", Some(65535)),
            ("-65535", "unsigned_short", Some(1)),
            ("65536", "unsigned_short", None),
            ("-65536", "unsigned_short", None),
            ("32768", "short", None),
            ("-32768", "short", Some(-32768)),
            ("-1", "unsigned_int", Some(4294967295)),
            ("4294967296", "unsigned_int", None),
            ("2147483648", "vtkIdType", None),
            ("-1", "vtktypeuint64", Some(u64::MAX.into())),
            ("18446744073709551616", "unsigned_long", None),
            ("-9223372036854775809", "long", None),
            ("0005", "int", Some(5)),
        ] {
            assert_eq!(kept(word, ty), want, "{word} as {ty}");
        }
        // Handed to vtkio as written where it reads the same number.
        let file = format!(
            "{HEAD}POINTS 1 unsigned_char\n-0 +7 300\nPOINT_DATA 1\n\
             SCALARS d unsigned_short\nLOOKUP_TABLE default\n-1\n\
             FIELD f 1\nq 1 2 char\n156 -5\n"
        );
        let (verdict, edits) = walk(file.as_bytes(), "d");
        verdict.unwrap();
        let out = String::from_utf8(spliced(file.as_bytes(), &edits)).unwrap();
        assert_eq!(
            out,
            format!(
                "{HEAD}POINTS 1 double\n0 7 44\nPOINT_DATA 1\n\
                 SCALARS d unsigned_short\nLOOKUP_TABLE default\n65535\n\
                 FIELD f 1\nq 1 2 char\n-100 -5\n"
            )
        );
    }

    #[test]
    fn what_vtk_refuses_is_refused() {
        let pts = "POINTS 1 float\n0 0 0\nPOINT_DATA 1\n";
        let cases = [
            // more values than declared
            (
                format!("{pts}SCALARS d float\nLOOKUP_TABLE default\n1 2\n"),
                "\"2\"",
            ),
            // no LOOKUP_TABLE
            (format!("{pts}SCALARS d float 1\n1\n"), "LOOKUP_TABLE"),
            // a value that is not a number of the type
            (
                format!("{pts}SCALARS d int\nLOOKUP_TABLE default\n1.5\n"),
                "\"1.5\"",
            ),
            (
                format!("{pts}SCALARS d float\nLOOKUP_TABLE default\nnan\n"),
                "\"nan\"",
            ),
            // outside a type's range (a byte VTK reads as an int, and
            // keeps its low 8 bits: `integers_are_kept_as_vtk_keeps_them`)
            (
                format!("{pts}SCALARS d short\nLOOKUP_TABLE default\n32768\n"),
                "\"32768\"",
            ),
            (
                format!("{pts}SCALARS d unsigned_char\nLOOKUP_TABLE default\n2147483648\n"),
                "\"2147483648\"",
            ),
            // a count that does not match the mesh
            (
                "POINTS 1 float\n0 0 0\nPOINT_DATA 2\n".to_string(),
                "does not match",
            ),
            // an unknown type
            (
                format!("{pts}SCALARS d variant\nLOOKUP_TABLE default\n1 a\n"),
                "variant",
            ),
        ];
        for (body, needle) in cases {
            let e = ascii(&body).unwrap_err();
            assert!(e.contains(needle), "{body:?}: {e}");
        }
    }

    #[test]
    fn bits_are_read_in_a_64_bit_integer_s_range_as_vtk_reads_them() {
        // VTK 9.7.2 reads these legacy bit values and crashes (SIGSEGV) on
        // those outside -2⁶³..2⁶³ − 1 (session 19, one file each).
        let field = |values: &str| {
            format!("POINTS 1 float\n0 0 0\nCELL_DATA 0\nFIELD f 1\nq 1 2 bit\n{values}\n")
        };
        for fine in [
            "9223372036854775807 1",
            "-9223372036854775808 1",
            "4294967296 1",
        ] {
            ascii(&field(fine)).unwrap_or_else(|e| panic!("{fine}: {e}"));
        }
        for crash in [
            "9223372036854775808 1",
            "-9223372036854775809 1",
            "1 18446744073709551616",
        ] {
            let e = ascii(&field(crash)).unwrap_err();
            let word = crash.split(' ').find(|w| w.len() > 1).unwrap_or_default();
            assert!(e.contains(&format!("\"{word}\"")), "{crash}: {e}");
        }
    }

    #[test]
    fn metadata_blocks_are_read_as_vtk_reads_them() {
        let file = |binary: bool, information: &str| {
            let (kind, point, value) = if binary {
                (
                    "BINARY",
                    "POINTS 1 float\n\0\0\0\0\0\0\0\0\0\0\0\0\n",
                    "\0\0\0\u{1}",
                )
            } else {
                ("ASCII", "POINTS 1 float\n0 0 0\n", "1")
            };
            format!(
                "# vtk DataFile Version 4.2\nt\n{kind}\nDATASET UNSTRUCTURED_GRID\n{point}\
                 METADATA\n{information}\n\nPOINT_DATA 1\nFIELD f 1\nd 1 1 int\n{value}\n"
            )
        };
        let walk = |binary: bool, information: &str| {
            check(file(binary, information).as_bytes(), "d").map(|at| at.is_some())
        };
        let key = "NAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA 2 0.5 1.5";
        let int = "NAME ABORTED LOCATION vtkAlgorithm\nDATA";
        // Read as vtkio reads them: the block ends at its first empty line.
        for information in [
            format!("INFORMATION 1\n{key}"),
            format!("INFORMATION 2\n{key}\nNAME U LOCATION vtkDataArray\nDATA m"),
            // Values on the lines after `DATA`, and of a word's first bytes.
            "INFORMATION 1\nNAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA\n2\n0.5\n1.5x".into(),
            format!("INFORMATION 1\n{int} 1.5x"),
            format!("INFORMATION 1\n{int}X\n7"),
            // A word that is not `DATA` ends the key, and the block reads on.
            "INFORMATION 1\nNAME ABORTED LOCATION vtkAlgorithm\nWORD 7".into(),
            // A line of more than 255 bytes, of which `ReadLine` keeps 255
            // (VTK 9.7.2 read 9 of 9 such probe files; refused before).
            format!("INFORMATION 1\nNAME X LOCATION Y\nDATA {}", "1".repeat(300)),
            // A vector's `DATA 0` ends VTK's block at the rest of its line.
            "INFORMATION 1\nNAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA 0".into(),
        ] {
            assert_eq!(walk(false, &information), Ok(false), "{information:?}");
            assert_eq!(walk(true, &information), Ok(false), "{information:?}");
        }
        // Ended elsewhere by VTK: a second key read from the lines after the
        // empty one, a key's data after an empty line. (The file is then
        // handed to vtkio without its blocks, in either encoding.)
        for information in [
            format!("INFORMATION 2\n{key}"),
            "INFORMATION 1\nNAME L2_NORM_RANGE LOCATION vtkDataArray\n".into(),
            format!("INFORMATION 1\n{int}\n\n7"),
        ] {
            assert_eq!(walk(false, &information), Ok(true), "{information:?}");
            assert_eq!(walk(true, &information), Ok(true), "{information:?}");
        }
        for (information, needle) in [
            (format!("INFORMATION 2\n{int} x\n{int} 1"), "never returns"),
            (
                format!("INFORMATION 1\n{}", key.replace("DATA 2", "DATA 3")),
                "reads no more of the file",
            ),
            (
                "INFORMATION 1\nNAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA 0\nx".into(),
                "where a section keyword belongs",
            ),
            (
                format!("INFORMATION 1\n{}", key.replace("DATA 2", "DATA 99")),
                "larger than",
            ),
            (
                format!("INFORMATION 1\n{}", key.replace("DATA 2", "DATA -1")),
                "negative",
            ),
        ] {
            let e = walk(false, &information).unwrap_err();
            assert!(e.contains(needle), "{information:?}: {e}");
        }
        let e = check(
            b"# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n\
            POINTS 1 float\n0 0 0\nMETADATA\nINFORMATION 2\n",
            "d",
        )
        .unwrap_err();
        assert!(e.contains("more keys than its block holds"), "{e}");
    }

    #[test]
    fn cells_follow_the_header_version() {
        let v5 = "POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\n\
                  CELLS 2 4\nOFFSETS vtktypeint64\n0 4\nCONNECTIVITY vtktypeint64\n0 1 2 3\n";
        ascii(v5).unwrap();
        let as_v2 =
            format!("# vtk DataFile Version 2.0\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n{v5}");
        let e = check(as_v2.as_bytes(), "d").unwrap_err();
        assert!(e.contains("version 5 or later"), "{e}");
        let legacy = "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n\
                      POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\n";
        check(legacy.as_bytes(), "d").unwrap();
        let short = legacy.replace("CELLS 1 5", "CELLS 1 6");
        assert!(check(short.as_bytes(), "d")
            .unwrap_err()
            .contains("declares 6"));
    }

    #[test]
    fn binary_values_start_on_the_next_line() {
        let head = b"# vtk DataFile Version 5.1\nt\nBINARY\nDATASET UNSTRUCTURED_GRID\n";
        let file = |lut: &[u8]| {
            let mut f = head.to_vec();
            f.extend_from_slice(b"POINTS 1 double\n");
            f.extend_from_slice(&[0u8; 24]);
            f.extend_from_slice(b"\nPOINT_DATA 1\nSCALARS d double 1\n");
            f.extend_from_slice(lut);
            f.extend_from_slice(&1.5f64.to_be_bytes());
            f
        };
        check_d(&file(b"LOOKUP_TABLE default\n")).unwrap();
        check_d(&file(b"LOOKUP_TABLE default \r\n")).unwrap();
        let e = check_d(&file(b"LOOKUP_TABLE dIELD   efault\n")).unwrap_err();
        assert!(e.contains("words after"), "{e}");
        let mut cut = file(b"LOOKUP_TABLE default\n");
        cut.pop();
        assert!(check_d(&cut).unwrap_err().contains("ends inside"));
    }

    #[test]
    fn binary_strings_are_measured_as_vtk_reads_them() {
        use super::binary_strings_len as len;
        // VTK's writer: under 64 bytes one byte 0b11xxxxxx, then 2, 4 and 8
        // bytes; any of the four is read whatever the length.
        assert_eq!(len(b"\xc2ab\xc0\xc1c", 3), Some(6));
        assert_eq!(len(b"\x80\x03abc", 1), Some(5));
        assert_eq!(len(b"\x40\x00\x00\x03abc", 1), Some(7));
        assert_eq!(len(b"\x00\x00\x00\x00\x00\x00\x00\x03abc", 1), Some(11));
        let mut long = vec![0x80 | 1, 44];
        long.extend_from_slice(&[b'x'; 300]);
        assert_eq!(len(&long, 1), Some(302));
        assert_eq!(len(b"", 0), Some(0));
        // The file ends first: in the length, in the string, or a length of
        // 2^62 (VTK would allocate it).
        for short in [&b""[..], b"\x80", b"\x40\x00\x00", b"\xc5ab", b"\x3f\xff"] {
            assert_eq!(len(short, 1), None, "{short:?}");
        }
        assert_eq!(len(b"\xc0", 2), None);
        assert_eq!(
            len(&[0x3f, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, 0xff, b'a'], 1),
            None
        );
    }

    #[test]
    fn integer_points_and_cells_are_handed_to_vtkio_in_the_types_it_reads() {
        let spliced = |file: &[u8]| {
            let (verdict, edits) = super::walk(file, "d");
            verdict.unwrap();
            super::spliced(file, &edits)
        };
        // ASCII: the type word alone; vtkio reads the integers as doubles.
        let file = format!("{HEAD}POINTS 2 short\n-1 0 2\n3 4 32767\nCELLS 0 0\n");
        assert_eq!(
            spliced(file.as_bytes()),
            file.replace("short", "double").into_bytes()
        );
        let file = format!(
            "{HEAD}POINTS 0 float\nCELLS 2 4\nOFFSETS int\n0 4\nCONNECTIVITY unsigned_char\n\
             0 1 2 3\n"
        );
        let want = file
            .replace("OFFSETS int", "OFFSETS vtktypeint64")
            .replace("CONNECTIVITY unsigned_char", "CONNECTIVITY vtktypeint64");
        assert_eq!(spliced(file.as_bytes()), want.into_bytes());
        // Binary: each value as VTK reads it (big-endian, signed or not),
        // in 8 bytes; the METADATA block after it kept.
        let binary = HEAD.replace("ASCII", "BINARY").replace("5.1", "4.2");
        let mut file = binary.clone().into_bytes();
        file.extend_from_slice(b"POINTS 1 char\n\xff\x7f\x80\nMETADATA\nINFORMATION 0\n\n");
        let mut want = binary.clone().into_bytes();
        want.extend_from_slice(b"POINTS 1 double\n");
        for v in [-1.0f64, 127.0, -128.0] {
            want.extend_from_slice(&v.to_be_bytes());
        }
        want.extend_from_slice(b"\nMETADATA\nINFORMATION 0\n\n");
        assert_eq!(spliced(&file), want);
        let mut file = binary.clone().into_bytes();
        file.extend_from_slice(b"POINTS 1 unsigned_short\n\xff\xff\x00\x01\x80\x00\n");
        let mut want = binary.clone().into_bytes();
        want.extend_from_slice(b"POINTS 1 double\n");
        for v in [65535.0f64, 1.0, 32768.0] {
            want.extend_from_slice(&v.to_be_bytes());
        }
        want.push(b'\n');
        assert_eq!(spliced(&file), want);
        // 64-bit integers beyond 2^53 rounded to the nearest double.
        let mut file = binary.clone().into_bytes();
        file.extend_from_slice(b"POINTS 1 vtktypeuint64\n");
        for v in [u64::MAX, (1 << 53) + 1, 0] {
            file.extend_from_slice(&v.to_be_bytes());
        }
        let out = spliced(&file);
        let values = &out[out.len() - 24..];
        let got: Vec<f64> = (values.chunks_exact(8))
            .map(|c| f64::from_be_bytes(c.try_into().unwrap()))
            .collect();
        assert_eq!(got, [u64::MAX as f64, (1u64 << 53) as f64, 0.0]);
        // Cells of a signed type keep their bits; vtkio reads them as
        // unsigned, and -1 is then no point's index.
        let v5 = HEAD.replace("ASCII", "BINARY");
        let mut file = v5.clone().into_bytes();
        file.extend_from_slice(b"POINTS 0 float\nCELLS 2 1\nOFFSETS int\n");
        file.extend_from_slice(b"\0\0\0\0\0\0\0\x01\nCONNECTIVITY short\n\xff\xff\n");
        let mut want = v5.into_bytes();
        want.extend_from_slice(b"POINTS 0 float\nCELLS 2 1\nOFFSETS vtktypeint64\n");
        want.extend_from_slice(&[0; 8]);
        want.extend_from_slice(&[0, 0, 0, 0, 0, 0, 0, 1]);
        want.extend_from_slice(b"\nCONNECTIVITY vtktypeint64\n");
        want.extend_from_slice(&[0xff; 8]);
        want.push(b'\n');
        assert_eq!(spliced(&file), want);
        // Refused: bit points, cells given as floats, more points than
        // psi-render's limit (before anything is converted).
        let e = ascii("POINTS 1 bit\n0 1 1\n").unwrap_err();
        assert!(e.contains("POINTS array of type bit"), "{e}");
        let e = ascii("POINTS 0 float\nCELLS 2 4\nOFFSETS double\n0 4\n").unwrap_err();
        assert!(e.contains("OFFSETS array has type double"), "{e}");
        let mut file = binary.into_bytes();
        file.extend_from_slice(
            format!("POINTS {} unsigned_char\n", super::MAX_POINTS + 1).as_bytes(),
        );
        file.resize(file.len() + 3 * (super::MAX_POINTS + 1), 0);
        let e = check_d(&file).unwrap_err();
        assert!(e.contains("exceed psi-render's limit"), "{e}");
    }

    #[test]
    fn a_fields_string_arrays_are_cut_for_vtkio() {
        let cut = |body: &str| {
            let file = format!("{HEAD}POINTS 0 float\nPOINT_DATA 0\n{body}");
            let edits = super::walk(file.as_bytes(), "").1;
            let out = super::spliced(file.as_bytes(), &edits);
            String::from_utf8(out).unwrap()
        };
        let kept = format!("{HEAD}POINTS 0 float\nPOINT_DATA 0\n");
        // Alone, the whole FIELD; among others, the array and one of the
        // count; its METADATA block with it.
        assert_eq!(
            cut("FIELD f 1\ns 1 2 string\na b\n\nMETADATA\nINFORMATION 0\n\n"),
            kept
        );
        assert_eq!(
            cut("FIELD f 3\nd 1 1 float\n0.5\ns 1 1 utf8_string\nx\ne 1 1 int\n3\n"),
            format!("{kept}FIELD f 2\nd 1 1 float\n0.5\ne 1 1 int\n3\n")
        );
        assert_eq!(
            cut("FIELD f 2\ns 1 1 String\nx\nd 1 1 float\n0.5\n"),
            format!("{kept}FIELD f 1\nd 1 1 float\n0.5\n")
        );
        // A string array of the scalar's name is refused.
        let e = ascii("POINTS 0 float\nPOINT_DATA 0\nFIELD f 1\nd 1 1 string\nx\n").unwrap_err();
        assert!(e.contains("string array is named \"d\""), "{e}");
        // A binary one that the file ends inside.
        let mut file = HEAD.replace("ASCII", "BINARY").into_bytes();
        file.extend_from_slice(
            b"POINTS 0 float\nPOINT_DATA 0\nFIELD f 1\ns 1 2 string\n\xc1a\xc3b",
        );
        let e = check_d(&file).unwrap_err();
        assert!(e.contains("ends inside an array's values"), "{e}");
        file.extend_from_slice(b"cd\n");
        check_d(&file).unwrap();
        // Binary pedigree ids may be strings too (VTK 9.7.2 read such a
        // file, with and without a METADATA block, as psi-render does).
        let mut file = HEAD.replace("ASCII", "BINARY").into_bytes();
        file.extend_from_slice(b"POINTS 1 float\n");
        file.extend_from_slice(&[0; 12]);
        file.extend_from_slice(b"\nPOINT_DATA 1\nPEDIGREE_IDS p string\n\xc3c d\n");
        let (verdict, edits) = super::walk(&file, "d");
        verdict.unwrap();
        let kept = super::spliced(&file, &edits);
        assert!(
            kept.ends_with(b"POINT_DATA 1\n\n"),
            "{:?}",
            String::from_utf8_lossy(&kept)
        );
    }

    #[test]
    fn long_words_and_arbitrary_bytes_are_refused_not_panicked_on() {
        let long = "x".repeat(300);
        let e = ascii(&format!(
            "POINTS 1 float\n0 0 0\nPOINT_DATA 1\nSCALARS {long} float\n"
        ))
        .unwrap_err();
        assert!(e.contains("300 bytes"), "{e}");
        for cut in 0..HEAD.len() {
            let _ = check(&HEAD.as_bytes()[..cut], "d");
        }
        let _ = check(&[0xff; 64], "d");
    }
}

#[cfg(test)]
mod seeds {
    /// Every legacy file VTK 9.7.2 wrote for the fuzz seeds (field data,
    /// METADATA blocks, every array type, both cell layouts, ASCII and
    /// binary) passes, but for the arrays psi-render does not read.
    #[test]
    fn files_vtk_wrote_pass() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/vtk");
        let mut passed = 0;
        for entry in std::fs::read_dir(dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if !name.starts_with("seed-") {
                continue;
            }
            match super::check(&std::fs::read(&path).unwrap(), "density") {
                Ok(_) => passed += 1,
                Err(e) => assert!(e.contains("\"variant\""), "{name}: {e}"),
            }
        }
        assert!(passed > 20, "{passed}");
    }
}
