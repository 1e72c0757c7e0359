//! The arrays of a `.vtu` that vtkio 0.7 reads (point and cell data,
//! `Points`, `Cells`), cut to the values VTK reads of them where they hold
//! more. VTK 9.7.2 reads the values an array's piece wants and ignores any
//! after them (`vtkXMLDataParser`: `ReadAsciiData` parses that many numbers,
//! `ReadUncompressedData` reads the smaller of the header's byte count and
//! what is wanted, `ReadCompressedData` decompresses only the blocks that
//! hold them); `connectivity` it reads to the last cell's offset. vtkio
//! reads everything there is and refuses the array when that is more:
//! "DataArraySizeMismatch" for `Points` and `Cells`, a point- or cell-data
//! array dropped. Session 12, finding 52 (`vtk_differential.py --refused`
//! on the mutators' files, then tried in every encoding VTK writes: a
//! `.vtu` whose piece declares one point or one cell fewer than its arrays
//! hold, which VTK reads in all 32 encodings, was refused in all 32).
//!
//! The cut is made on the text vtkio is handed, never on the file: an
//! ASCII array is handed as the words of the numbers VTK reads of it
//! (`stream`: VTK reads numbers from one stream, not words, and refuses
//! the file where it cannot read as many as wanted); a binary one
//! is re-encoded with exactly its wanted bytes (compressed, as one block:
//! zlib by flate2, LZ4 as a block of literals, which the LZ4 block format
//! allows); an appended one gets its new data after the appended data's
//! end and its `offset` pointed there. An array that holds fewer values
//! than wanted is left as it is (VTK refuses it, and so does psi-render).
//! Only arrays whose text or offset is one plain run of the file's own
//! bytes, and whose attributes have one reading, are cut.

use super::stream;
use super::{
    appended_stream_end, b64_len, header_number, inflate, lz4_block_size, type_size, values,
    BlockHeader, Compressor, HeaderLayout, Holder, XmlArrays, BASE64, CELL_ARRAYS,
};
use base64::Engine as _;
use std::collections::HashMap;
use std::ops::Range;

/// An array vtkio reads, as [`XmlArrays::scan`] found it.
pub(super) struct ReadArray {
    pub(super) piece: usize,
    pub(super) holder: Holder,
    pub(super) name: String,
    pub(super) ty: String,
    pub(super) components: u64,
    pub(super) data: ReadData,
}

/// Where a [`ReadArray`]'s data are.
pub(super) enum ReadData {
    /// `format="ascii"` or `"binary"`: its text, where that is one text
    /// event of the file's own bytes (no references), directly in the
    /// element and the only text there (from its first byte that is not
    /// white space, to its end, or binary to its last such byte); `None`
    /// otherwise.
    Ascii(Option<Range<usize>>),
    Binary(Option<Range<usize>>),
    /// `format="appended"`: its offset, and where the `offset` attribute's
    /// value is written (`None` where it has references).
    Appended(usize, Option<Range<usize>>),
    /// Attributes with more than one reading, or another format.
    Unknown,
}

/// The first word of an ASCII array vtkio reads, in the file `xml` it is
/// handed, that does not parse as a value of the array's type, as vtkio
/// parses it (the type's `FromStr`, word by word), said with the array's
/// name; `None` where no array's text is one plain run of the file (vtkio
/// then says only "not all integers"). Session 18: vtkio's own message
/// names no array ("invalid digit found in string"). Since session 20
/// such an array is handed to vtkio as the numbers VTK reads
/// ([`stream::as_vtk_reads`]) wherever its piece says how many values VTK
/// reads of it, so this says what is wrong only where it does not, or
/// says none (`NumberOfPoints="0"`).
pub(crate) fn unparsed_ascii_word(xml: &[u8]) -> Option<String> {
    let doc = XmlArrays::scan(xml)?;
    doc.read_arrays.iter().find_map(|a| {
        let word = unparsed_word(a, xml)?;
        Some(format!("the array \"{}\" holds {word}", a.name))
    })
}

/// Why vtkio dropped the point (`point`) or cell data array `name` of
/// piece `piece` of the file `xml` it was handed: the first word of its
/// ASCII text that does not parse as a value of its type, as
/// [`unparsed_ascii_word`] says it; `None` where none is found that way.
/// vtkio drops such an array and reads the rest of the file (session 19:
/// "-3" in a `UInt32` array was said only as "its data are corrupt").
pub(super) fn dropped_ascii_word(
    xml: &[u8],
    piece: usize,
    point: bool,
    name: &str,
) -> Option<String> {
    let holder = if point {
        Holder::PointData
    } else {
        Holder::CellData
    };
    XmlArrays::scan(xml)?
        .read_arrays
        .iter()
        .filter(|a| a.piece == piece && a.holder == holder && a.name == name)
        .find_map(|a| unparsed_word(a, xml))
}

/// The first word of array `a`'s ASCII text in `xml` (where it is one
/// plain run of the file) that does not parse as a value of its type, as
/// "\"word\", which does not read as Type (why)".
fn unparsed_word(a: &ReadArray, xml: &[u8]) -> Option<String> {
    fn error<T: std::str::FromStr>(word: &str) -> Option<String>
    where
        T::Err: std::fmt::Display,
    {
        word.parse::<T>().err().map(|e| e.to_string())
    }
    let ReadData::Ascii(Some(range)) = &a.data else {
        return None;
    };
    let text = std::str::from_utf8(xml.get(range.clone())?).ok()?;
    text.split_ascii_whitespace().find_map(|word| {
        let why = match a.ty.as_str() {
            "Int8" => error::<i8>(word),
            "UInt8" => error::<u8>(word),
            "Int16" => error::<i16>(word),
            "UInt16" => error::<u16>(word),
            "Int32" => error::<i32>(word),
            "UInt32" => error::<u32>(word),
            "Int64" => error::<i64>(word),
            "UInt64" => error::<u64>(word),
            "Float32" => error::<f32>(word),
            "Float64" => error::<f64>(word),
            _ => None,
        }?;
        const SHOWN: usize = 40;
        let mut shown: String = word.chars().take(SHOWN).collect();
        if word.chars().nth(SHOWN).is_some() {
            shown.push('…');
        }
        Some(format!(
            "\"{shown}\", which does not read as {} ({why})",
            a.ty
        ))
    })
}

/// An uncompressed binary stream (a header's byte count, then the bytes),
/// in base64 that may hold white space and, appended, run on past it.
struct Stream {
    /// The header's byte count.
    claimed: u64,
    /// The bytes after the header that the stream holds.
    present: u64,
    /// Base64 text after the stream's padding.
    junk: bool,
}

impl XmlArrays {
    /// Note a `DataArray` start tag `e` (attributes `attrs`) in `holder`
    /// if vtkio reads the array; whether it does.
    pub(super) fn read_array(
        &mut self,
        xml: &[u8],
        e: &quick_xml::events::BytesStart,
        attrs: &[(String, String)],
        holder: Holder,
    ) -> bool {
        let one = |k: &str| match values(attrs, k).as_slice() {
            [] => Some(None),
            // As VTK reads it; none if written twice.
            _ => super::vtk_value(attrs, k).map(|v| Some(v.to_string())),
        };
        let (Some(name), Some(ty), Some(format), Some(components), Some(offset)) = (
            one("Name"),
            one("type"),
            one("format"),
            one("NumberOfComponents"),
            one("offset"),
        ) else {
            return false;
        };
        let (name, ty) = (name.unwrap_or_default(), ty.unwrap_or_default());
        let read = match holder {
            Holder::PointData | Holder::CellData => type_size(&ty).is_some(),
            Holder::Points => true,
            Holder::Cells => CELL_ARRAYS.contains(&name.as_str()),
            _ => false,
        };
        if !read {
            return false;
        }
        let components = super::array_components(components.as_deref());
        let data = match (format.as_deref(), offset, components) {
            (_, _, None) => ReadData::Unknown,
            (Some("ascii"), None, _) => ReadData::Ascii(None),
            (Some("binary"), None, _) => ReadData::Binary(None),
            (Some("appended"), Some(o), _) => {
                match super::stream_count(&o, super::ID_MAX).and_then(|o| usize::try_from(o).ok()) {
                    Some(o) => ReadData::Appended(o, value_range(xml, e, b"offset")),
                    None => ReadData::Unknown,
                }
            }
            _ => ReadData::Unknown,
        };
        self.read_arrays.push(ReadArray {
            piece: self.pieces.saturating_sub(1),
            holder,
            name,
            ty,
            components: components.unwrap_or(1),
            data,
        });
        true
    }

    /// Note a `DataArray`'s `RangeMin` and `RangeMax` that vtkio cannot
    /// read as numbers (it parses them, as Rust parses an `f64`, and refuses
    /// the file: "invalid float literal"). VTK does not read them (its
    /// writer writes them for others to show), and read a fuzzed
    /// `RangeMax="1.2097062/10379548"`; vtkio is handed `0` in their place.
    pub(super) fn read_ranges(
        &mut self,
        xml: &[u8],
        e: &quick_xml::events::BytesStart,
        attrs: &[(String, String)],
    ) {
        for key in ["RangeMin", "RangeMax"] {
            if let [v] = values(attrs, key).as_slice() {
                if !v.is_empty() && v.parse::<f64>().is_err() {
                    self.unread_values
                        .extend(value_range(xml, e, key.as_bytes()).map(|r| (r, b"0".to_vec())));
                }
            }
        }
    }

    /// Note the root's `version` if vtkio cannot read it: vtkio wants two
    /// integers (`u32`) before and after the first `.` and refuses the file
    /// otherwise ("need a major and minor version numbers", "failed to
    /// parse version"). VTK 9.7.2 reads the file whatever the version says
    /// (tried, session 13: `2147483648`, `1`, `x`, an empty value, `-1.0`,
    /// `1.x`, `.5`, `1,0`, `4294967296.0` — and, with a warning, `99.0`)
    /// and its reading of a mesh of tetrahedra does not depend on it (the
    /// same mesh from `0.0`, `0.1`, `2.3`, `3.0`, `99.0`, `x` in three
    /// encodings); vtkio only keeps it. vtkio is handed `1.0` in its place,
    /// and where the root has no `version` (vtkio: "missing field
    /// `@version`"; VTK reads the file) the root is given one.
    pub(super) fn read_version(
        &mut self,
        xml: &[u8],
        e: &quick_xml::events::BytesStart,
        attrs: &[(String, String)],
    ) {
        let versions = values(attrs, "version");
        if versions.is_empty() {
            self.add_attribute(xml, e, b" version=\"1.0\"");
            return;
        }
        let [v] = versions.as_slice() else {
            return;
        };
        let mut parts = v.split('.').map(str::parse::<u32>);
        if !matches!((parts.next(), parts.next()), (Some(Ok(_)), Some(Ok(_)))) {
            self.unread_values
                .extend(value_range(xml, e, b"version").map(|r| (r, b"1.0".to_vec())));
        }
    }

    /// Note the root's `byte_order` if it is missing or empty: vtkio wants
    /// one ("missing field `@byte_order`", "unknown variant ``") and VTK
    /// 9.7.2 reads such a file in the byte order of its machine (tried,
    /// session 22: a binary file without it and one with `byte_order=""`
    /// read as little-endian on x86-64; `" "`, `"LittleEndian "` and `"Foo"`
    /// it refuses, as vtkio does). vtkio is handed `LittleEndian`, the
    /// order of every machine psi-render is built for and the one the
    /// headers are read in here ([`XmlArrays::encoding`]): such a file
    /// reads as VTK reads it on x86-64 and AArch64.
    pub(super) fn read_byte_order(
        &mut self,
        xml: &[u8],
        e: &quick_xml::events::BytesStart,
        attrs: &[(String, String)],
    ) {
        match values(attrs, "byte_order").as_slice() {
            [] => self.add_attribute(xml, e, b" byte_order=\"LittleEndian\""),
            [""] => self
                .unread_values
                .extend(value_range(xml, e, b"byte_order").map(|r| (r, b"LittleEndian".to_vec()))),
            _ => {}
        }
    }

    /// Note the root's `header_type` if vtkio cannot read it as VTK does:
    /// written with references (`&#85;Int32`, which VTK's expat reads as
    /// `UInt32` and vtkio does not), or empty, which VTK reads as no
    /// attribute (`vtkXMLDataElement::SetAttribute` keeps no empty value),
    /// so as 32-bit headers, and vtkio refuses ("unknown variant ``").
    /// VTK 9.7.2 read all 26 such files of the probes (session 24: 18 with
    /// references, 8 empty; psi-render had said VTK refuses them), and
    /// psi-render now reads them as it does. vtkio is handed `UInt32` or
    /// `UInt64`.
    pub(super) fn read_header_type(
        &mut self,
        xml: &[u8],
        e: &quick_xml::events::BytesStart,
        attrs: &[(String, String)],
    ) {
        let read = match super::vtk_value(attrs, "header_type") {
            Some("") => "UInt32",
            Some(v @ ("UInt32" | "UInt64")) => v,
            _ => return,
        };
        if values(attrs, "header_type") != [read] {
            self.unread_values
                .extend(value_range(xml, e, b"header_type").map(|r| (r, read.as_bytes().to_vec())));
        }
    }

    /// Note the attributes of a `Cells` start tag: vtkio refuses any
    /// ("unknown field `@x`, expected `DataArray`"), and VTK reads none of
    /// them (session 24: `x="1"`, `Name="x"` and `x="a>b"` added to `Cells`
    /// in 38 files of 11 seeds, all of which VTK 9.7.2 read as it read the
    /// seed; on every other element vtkio ignores them too). vtkio is handed
    /// the tag without them.
    pub(super) fn read_cells(&mut self, xml: &[u8], e: &quick_xml::events::BytesStart) {
        for a in e.attributes().with_checks(false).flatten() {
            let std::borrow::Cow::Borrowed(value) = a.value else {
                continue;
            };
            let (Some(key), Some(value)) = (
                borrowed_range(xml, a.key.as_ref()),
                borrowed_range(xml, value),
            ) else {
                continue;
            };
            // To the closing quote.
            if matches!(xml.get(value.end), Some(b'"' | b'\'')) {
                self.unread_values
                    .push((key.start..value.end + 1, Vec::new()));
            }
        }
    }

    /// Note where the root's `type` would go if it has none: vtkio wants
    /// one ("missing field `@type`") and VTK 9.7.2 reads the file by its
    /// data set's element (session 22: 7 files of an attribute-deletion
    /// probe, every encoding, read by VTK). The data set's element name is
    /// given it ([`XmlArrays::read_data_set`]).
    pub(super) fn read_type(
        &mut self,
        xml: &[u8],
        e: &quick_xml::events::BytesStart,
        attrs: &[(String, String)],
    ) {
        if values(attrs, "type").is_empty() {
            self.untyped_root = after_name(xml, e);
        }
    }

    /// Give an untyped root ([`XmlArrays::read_type`]) the name of its
    /// first element, the data set's, `local`.
    pub(super) fn read_data_set(&mut self, local: &[u8]) {
        if let Some(at) = self.untyped_root.take() {
            let ty = [&b" type=\""[..], local, b"\""].concat();
            self.unread_values.push((at..at, ty));
        }
    }

    /// Note an `AppendedData` start tag without an `encoding`: vtkio wants
    /// one ("missing field `@encoding`") and VTK 9.7.2 reads the data as
    /// base64 (session 22, the same probe). vtkio is given `base64`. So it
    /// is for any value but `raw` (which is converted before,
    /// `mesh::raw_appended_to_base64`): VTK reads the data as base64 then
    /// (`vtkXMLDataParser::StartElement`; session 22's attribute probe had
    /// 20 files, `"base64 "`, `"BASE64"`, `""`, `"1e1"`, …, all of which VTK
    /// read, and psi-render refused with vtkio's "unknown variant").
    pub(super) fn read_appended_encoding(
        &mut self,
        xml: &[u8],
        e: &quick_xml::events::BytesStart,
        attrs: &[(String, String)],
    ) {
        match super::vtk_value(attrs, "encoding") {
            _ if values(attrs, "encoding").is_empty() => {
                self.add_attribute(xml, e, b" encoding=\"base64\"");
            }
            Some(v) if v != "raw" && values(attrs, "encoding") != ["base64"] => self
                .unread_values
                .extend(value_range(xml, e, b"encoding").map(|r| (r, b"base64".to_vec()))),
            _ => {}
        }
    }

    /// Hand vtkio start tag `e` with `attribute` (` key="value"`) after
    /// its name.
    fn add_attribute(&mut self, xml: &[u8], e: &quick_xml::events::BytesStart, attribute: &[u8]) {
        if let Some(at) = after_name(xml, e) {
            self.unread_values.push((at..at, attribute.to_vec()));
        }
    }

    /// Note the counts of a start tag that vtkio cannot read as VTK reads
    /// them. VTK reads `NumberOfPoints="       8"` (as a fixed-width
    /// writer, Fortran's `I8`, writes it) as 8, its stream skipping the
    /// white space, and vtkio refuses the file ("invalid digit found in
    /// string"; session 22, 88 files of 6 seeds with a space, tab or line
    /// break before or after `NumberOfPoints`, `NumberOfCells`,
    /// `NumberOfComponents` or `offset`, all of which VTK 9.7.2 read); the
    /// stream reads `8x`, `+8` and `8.5` as 8 too (session 23). vtkio is
    /// handed the number VTK reads ([`super::stream_count`]), also where
    /// it is written with references (`&#56;`, which vtkio reads as
    /// written; session 24: 60 files of a probe, all read by VTK). A
    /// `NumberOfComponents` VTK reads as 1 (`x`, empty, 0:
    /// [`super::array_components`]) is handed as 1. (A count the stream
    /// cannot read, or a negative one, stays refused.)
    pub(super) fn read_counts(
        &mut self,
        xml: &[u8],
        e: &quick_xml::events::BytesStart,
        attrs: &[(String, String)],
    ) {
        for key in [
            "NumberOfPoints",
            "NumberOfCells",
            "NumberOfComponents",
            "NumberOfTuples",
            "offset",
        ] {
            let Some(v) = super::vtk_value(attrs, key) else {
                continue;
            };
            let read = match key {
                "NumberOfComponents" => super::array_components(Some(v)),
                _ => super::stream_count(v, super::ID_MAX),
            };
            let Some(number) = read.map(|n| n.to_string()) else {
                continue;
            };
            if values(attrs, key) != [number.as_str()] {
                self.unread_values.extend(
                    value_range(xml, e, key.as_bytes()).map(|r| (r, number.as_bytes().to_vec())),
                );
            }
        }
    }

    /// Note an event directly inside array `i`, which ran from `start` to
    /// `end` in the file: its text, if that is one plain run.
    pub(super) fn read_text(
        &mut self,
        i: usize,
        e: &quick_xml::events::Event,
        start: usize,
        end: usize,
    ) {
        use quick_xml::events::Event;
        let Some(a) = self.read_arrays.get_mut(i) else {
            return;
        };
        let ascii = matches!(a.data, ReadData::Ascii(_));
        let (ReadData::Ascii(range) | ReadData::Binary(range)) = &mut a.data else {
            return;
        };
        let spoil = |a: &mut ReadArray| a.data = ReadData::Unknown;
        match e {
            Event::Text(t) => {
                let raw: &[u8] = t;
                let lead = raw.len() - raw.trim_ascii_start().len();
                let trimmed = raw.trim_ascii();
                if trimmed.is_empty() {
                    return;
                }
                if range.is_some()
                    || memchr::memchr(b'&', raw).is_some()
                    || end - start != raw.len()
                {
                    spoil(a);
                } else if ascii {
                    // To its end: VTK refuses `inf` as the last of the
                    // text, not before white space (`stream`).
                    *range = Some(start + lead..end);
                } else {
                    *range = Some(start + lead..start + lead + trimmed.len());
                }
            }
            // Child elements (VTK writes `InformationKey`s after the data).
            Event::Start(_) | Event::End(_) | Event::Empty(_) => {}
            // CDATA, comments, references: text other than one plain run.
            _ => spoil(a),
        }
    }

    /// The bytes VTK reads of array `a`, from its piece's declarations
    /// (`connectivity`: 4 a cell, as in every mesh psi-render takes).
    pub(super) fn wanted_bytes(&self, a: &ReadArray) -> Option<u64> {
        let [points, cells] = *self.piece_sizes.get(a.piece)?;
        let values = match (a.holder, a.name.as_str()) {
            (Holder::PointData | Holder::Points, _) => points?.checked_mul(a.components)?,
            (Holder::CellData, _) => cells?.checked_mul(a.components)?,
            (Holder::Cells, "types" | "offsets") => cells?,
            (Holder::Cells, "connectivity") => cells?.checked_mul(4)?,
            _ => return None,
        };
        values.checked_mul(type_size(&a.ty)? as u64)
    }

    /// `xml` as vtkio should read it: every array that holds more values
    /// than VTK reads of it cut to those (see the module's comment), and
    /// attribute values it cannot read that VTK does not use replaced
    /// ([`XmlArrays::read_ranges`], [`XmlArrays::read_version`],
    /// [`XmlArrays::read_byte_order`], [`XmlArrays::read_counts`]); `None`
    /// where there is nothing of either.
    pub(crate) fn cut_excess(&self, xml: &[u8]) -> Result<Option<Vec<u8>>, String> {
        let cutter = self.cutter(xml).unwrap_or_else(|| self.ascii_cutter(xml));
        let mut edits = cutter.cuts()?;
        // A cut array's new `offset` replaces the whole value, white space
        // and all ([`XmlArrays::read_counts`]).
        let unread =
            (self.unread_values.iter()).filter(|(r, _)| !edits.iter().any(|(c, _)| c == r));
        edits.extend(unread.cloned().collect::<Vec<_>>());
        if edits.is_empty() {
            return Ok(None);
        }
        edits.sort_by_key(|(r, _)| r.start);
        let mut out = Vec::with_capacity(xml.len());
        let mut at = 0;
        for (range, text) in edits {
            if range.start < at || range.end > xml.len() {
                return Ok(None); // overlapping edits: none made
            }
            out.extend_from_slice(&xml[at..range.start]);
            out.extend_from_slice(&text);
            at = range.end;
        }
        out.extend_from_slice(&xml[at..]);
        Ok(Some(out))
    }

    /// The cutter of `xml`'s ASCII arrays alone, which need no reading of
    /// the binary encoding: for a root whose encoding is not read here (an
    /// LZMA compressor, which VTK does not use on ASCII arrays; finding 73,
    /// session 18: a fuzzed ASCII file naming `vtkLZMADataCompressor` whose
    /// density held one value more than its 8 points, which VTK 9.7.2
    /// read), or has more than one reading.
    fn ascii_cutter<'a>(&'a self, xml: &'a [u8]) -> Cutter<'a> {
        Cutter {
            ascii_only: true,
            ..self.cutter_with(xml, None)
        }
    }

    /// The cutter of `xml`'s arrays, where their encoding has one reading.
    fn cutter<'a>(&'a self, xml: &'a [u8]) -> Option<Cutter<'a>> {
        let codec = match (self.layouts.as_slice(), self.compressors.as_slice()) {
            ([], []) => None,
            ([layout], [codec]) if *codec != Compressor::Lzma => Some((*layout, *codec)),
            _ => return None,
        };
        Some(self.cutter_with(xml, codec))
    }

    fn cutter_with<'a>(
        &'a self,
        xml: &'a [u8],
        codec: Option<(HeaderLayout, Compressor)>,
    ) -> Cutter<'a> {
        let mut offsets = HashMap::new();
        for (i, a) in self.read_arrays.iter().enumerate() {
            if a.holder == Holder::Cells && a.name == "offsets" {
                offsets.entry(a.piece).or_insert(i);
            }
        }
        Cutter {
            doc: self,
            xml,
            codec,
            ascii_only: false,
            hb: if self.header64 { 8 } else { 4 },
            blob: self.blob_range(xml),
            offsets,
        }
    }

    /// The bytes VTK reads of each compressed array vtkio reads that holds
    /// more and is cut to those for vtkio ([`XmlArrays::cut_excess`]), by
    /// where its data are; none where another array there is not cut, or is
    /// one vtkio skips. Computed once for all arrays (one search a
    /// compressed array took 16.7 s on a 9.7 MB file of 65,536 of them;
    /// session 13, `vtu-zlib-point-arrays`).
    pub(super) fn bytes_read(&self, xml: &[u8]) -> HashMap<DataAt, u64> {
        let Some(cutter) = self.cutter(xml) else {
            return HashMap::new();
        };
        let mut read: HashMap<DataAt, Option<u64>> = HashMap::new();
        for a in &self.read_arrays {
            let (at, cut) = match &a.data {
                ReadData::Binary(Some(range)) => (DataAt::Inline(range.start), true),
                ReadData::Appended(o, digits) => (DataAt::Appended(*o), digits.is_some()),
                _ => continue,
            };
            let bytes = cut.then(|| {
                let size = type_size(&a.ty)?;
                let wanted = cutter.wanted(a)?;
                cutter.cut(a, wanted, size)?;
                wanted.checked_mul(size as u64)
            });
            let bytes = bytes.flatten();
            let entry = read.entry(at).or_insert(bytes);
            *entry = entry.zip(bytes).map(|(x, y)| x.max(y));
        }
        for offset in self.unread.iter().filter_map(|u| u.offset) {
            read.insert(DataAt::Appended(offset), None);
        }
        read.into_iter()
            .filter_map(|(at, bytes)| Some((at, bytes?)))
            .collect()
    }

    /// The appended data's base64 text, past its `_`, to its last
    /// character before white space and the end tag.
    fn blob_range(&self, xml: &[u8]) -> Option<Range<usize>> {
        let text = self.appended_blob(xml)?;
        let start = xml.len() - text.len();
        let end = start + memchr::memchr(b'<', text)?;
        let len = xml[start..end].trim_ascii_end().len();
        Some(start..start + len)
    }
}

/// New text for a range of the file.
/// Bytes of the file replaced by others.
pub(super) type Edit = (Range<usize>, Vec<u8>);

/// A cut: new text for a range of the file, or an appended array's new
/// stream with where its offset is written.
enum Cut {
    Text(Range<usize>, Vec<u8>),
    Stream(Option<Range<usize>>, Vec<u8>),
}

struct Cutter<'a> {
    doc: &'a XmlArrays,
    xml: &'a [u8],
    codec: Option<(HeaderLayout, Compressor)>,
    /// Binary data are not read ([`XmlArrays::ascii_cutter`]).
    ascii_only: bool,
    hb: usize,
    blob: Option<Range<usize>>,
    /// Each piece's first `Cells` `offsets` array, by index in
    /// `read_arrays` (looked up once a piece: a search of them all for
    /// every piece took 124 s on a 37 MB file of 65,536 pieces; session 13,
    /// `fuzz/scale.py`'s `vtu-pieces-long-connectivity`).
    offsets: HashMap<usize, usize>,
}

/// Where a compressed array's data are: inline text from a byte of the
/// file, or appended data from an offset.
#[derive(Clone, Copy, PartialEq, Eq, Hash)]
pub(super) enum DataAt {
    Inline(usize),
    Appended(usize),
}

impl Cutter<'_> {
    /// The edits that cut every array holding more values than VTK reads
    /// of it: new text for a range of the file, or an appended array's
    /// offset and, after the appended data, its new stream; and an ASCII
    /// array's text as the numbers VTK reads of it. A refusal where VTK
    /// cannot read an ASCII array's values.
    fn cuts(&self) -> Result<Vec<Edit>, String> {
        let mut edits = Vec::new();
        let mut appended: Vec<u8> = Vec::new();
        for a in &self.doc.read_arrays {
            if let ReadData::Ascii(Some(range)) = &a.data {
                let text = &self.xml[range.clone()];
                // Connectivity of 4 a cell and nothing more, as every mesh
                // psi-render takes has, is read once, not first counted
                // ([`Cutter::wanted`]), which read the text twice.
                let cells = self.doc.piece_sizes.get(a.piece).and_then(|s| s[1]);
                let tets = cells.and_then(|c| c.checked_mul(4));
                if let (Holder::Cells, "connectivity", Some(tets)) =
                    (a.holder, a.name.as_str(), tets)
                {
                    let values = stream::Values::AsRead;
                    if matches!(stream::as_vtk_reads(text, &a.ty, tets, values), Ok(None)) {
                        continue;
                    }
                }
                let Some(wanted) = self.wanted(a) else {
                    continue;
                };
                if wanted > 0 {
                    let values = match (a.holder, a.name.as_str()) {
                        (Holder::Cells, "types") => stream::Values::CellTypes,
                        _ => stream::Values::AsRead,
                    };
                    let handed = stream::as_vtk_reads(text, &a.ty, wanted, values)
                        .map_err(|why| refusal(a, wanted, why))?;
                    edits.extend(handed.map(|text| (range.clone(), text)));
                }
                continue;
            }
            self.check_leading_non_ascii(a)?;
            let Some(wanted) = self.wanted(a) else {
                continue;
            };
            let Some(size) = type_size(&a.ty) else {
                continue;
            };
            self.check_inline_space(a, wanted, size)?;
            let types = (a.holder, a.name.as_str()) == (Holder::Cells, "types");
            let cut = match types {
                true => self.cut_types(a, wanted, size),
                false => None,
            };
            let Some(cut) = cut.or_else(|| self.cut(a, wanted, size)) else {
                continue;
            };
            match cut {
                Cut::Text(range, text) => edits.push((range, text)),
                Cut::Stream(digits, stream) => {
                    let (Some(blob), Some(digits)) = (&self.blob, digits) else {
                        continue;
                    };
                    let offset = blob.len() + appended.len();
                    edits.push((digits, offset.to_string().into_bytes()));
                    appended.extend_from_slice(&stream);
                }
            }
        }
        if let (Some(blob), false) = (&self.blob, appended.is_empty()) {
            edits.push((blob.end..blob.end, appended));
        }
        Ok(edits)
    }

    /// Refuse an uncompressed inline binary array `a` whose base64 text
    /// holds white space before the end of its header and `wanted` values
    /// of `size` bytes: VTK 9.7.2's decoder does not skip it (finding 82,
    /// session 20: a space, tab or line break there gave a header it could
    /// not read, or wrong values with no error, and a fuzzed `offsets`
    /// array so was refused as "not monotonically increasing"; after them
    /// it reads the file), where vtkio reads the text without its white
    /// space. (Compressed and appended base64 with white space vtkio
    /// refuses too.)
    fn check_inline_space(&self, a: &ReadArray, wanted: u64, size: usize) -> Result<(), String> {
        let (ReadData::Binary(Some(range)), None, false) = (&a.data, self.codec, self.ascii_only)
        else {
            return Ok(());
        };
        let text = &self.xml[range.clone()];
        let Some(space) = text.iter().position(u8::is_ascii_whitespace) else {
            return Ok(());
        };
        let read = wanted
            .checked_mul(size as u64)
            .and_then(|n| usize::try_from(n).ok())
            .map_or(usize::MAX, |n| b64_len(self.hb.saturating_add(n)));
        if space >= read {
            return Ok(());
        }
        Err(format!(
            "the binary {} has white space in its base64 text (after {space} characters), \
             which VTK's decoder does not skip: VTK reads the values from there wrong or not at all",
            array_said(a)
        ))
    }

    /// Refuse an inline binary array `a`, compressed or not, whose base64
    /// text begins, after ASCII white space, with a character that is not
    /// ASCII (finding 91, session 23): vtkio trims white space such as
    /// U+00A0, U+0085, U+2028 or U+3000 from the text, and VTK, which skips
    /// only ASCII white space to the data
    /// (`vtkXMLDataParser::SeekInlineDataPosition`), decodes its bytes as
    /// base64 and refuses the file (48 of 48 such files of 2 seeds, 6 kinds
    /// of white space, each of 4 arrays, that psi-render read). After the
    /// data VTK reads it is harmless (108 files read the same).
    fn check_leading_non_ascii(&self, a: &ReadArray) -> Result<(), String> {
        let ReadData::Binary(Some(range)) = &a.data else {
            return Ok(());
        };
        let text = &self.xml[range.clone()];
        let first = text
            .iter()
            .find(|b| !matches!(b, b' ' | b'\t' | b'\n' | b'\r'));
        if first.is_some_and(|b| !b.is_ascii()) {
            return Err(format!(
                "the binary {} begins with a character that is not ASCII before its base64 \
                 text: vtkio takes it for white space, VTK's decoder for data, and VTK \
                 refuses the file",
                array_said(a)
            ));
        }
        Ok(())
    }

    /// The number of values VTK reads of an array: its piece's points or
    /// cells times its components, and for `connectivity` the last cell's
    /// offset (read only when the array does not hold 4 a cell: every mesh
    /// psi-render takes is of tetrahedra, and where the last offset is not
    /// 4 a cell the file is refused whether the array is cut or not).
    fn wanted(&self, a: &ReadArray) -> Option<u64> {
        let [points, cells] = *self.doc.piece_sizes.get(a.piece)?;
        let n = match (a.holder, a.name.as_str()) {
            (Holder::PointData | Holder::Points, _) => points?,
            (Holder::CellData, _) => cells?,
            (Holder::Cells, "types" | "offsets") => return cells,
            (Holder::Cells, "connectivity") => {
                let cells = cells?;
                let size = type_size(&a.ty)? as u64;
                let tets = cells.checked_mul(4)?;
                if self.held(a, size)? == tets {
                    return Some(tets); // (exact, or text after its padding)
                }
                return self.last_offset(a.piece, cells);
            }
            _ => return None,
        };
        n.checked_mul(a.components)
    }

    /// The value of the piece's `offsets` array at `cells − 1`, as VTK
    /// reads it.
    fn last_offset(&self, piece: usize, cells: u64) -> Option<u64> {
        let a = self.doc.read_arrays.get(*self.offsets.get(&piece)?)?;
        let size = type_size(&a.ty)?;
        if let ReadData::Ascii(Some(range)) = &a.data {
            let text = &self.xml[range.clone()];
            let (i, last) = stream::numbers(text, &a.ty, cells).enumerate().last()?;
            // (A negative offset is no length.)
            return (i as u64 + 1 == cells).then(|| last.integer(&a.ty)?.try_into().ok())?;
        }
        let bytes = self.bytes(a, cells.checked_mul(size as u64)?)?;
        let value = bytes.get(bytes.len().checked_sub(size)?..)?;
        let v = header_number(value, self.doc.big_endian_root);
        // A negative offset (signed types) is no length.
        let signed = a.ty.starts_with("Int");
        (!signed || v >> (size * 8 - 1) == 0).then_some(v)
    }

    /// What an array holds: numbers (ASCII) or values (binary, whole ones).
    fn held(&self, a: &ReadArray, size: u64) -> Option<u64> {
        if let ReadData::Ascii(Some(range)) = &a.data {
            let text = &self.xml[range.clone()];
            return Some(stream::numbers(text, &a.ty, u64::MAX).count() as u64);
        }
        let (text, inline) = self.binary_text(a)?;
        Some(self.held_bytes(text, inline)? / size)
    }

    /// A binary array's base64 text (appended: from its offset to the
    /// appended data's end), and whether it is inline.
    fn binary_text(&self, a: &ReadArray) -> Option<(&[u8], bool)> {
        if self.ascii_only {
            return None;
        }
        match &a.data {
            ReadData::Binary(Some(range)) => Some((&self.xml[range.clone()], true)),
            ReadData::Appended(offset, _) => {
                let blob = self.blob.clone()?;
                let start = blob.start.checked_add(*offset)?;
                Some((self.xml.get(start..blob.end)?, false))
            }
            _ => None,
        }
    }

    /// The bytes binary data hold as VTK reads them (the smaller of the
    /// header's count and the bytes present; compressed, the blocks'
    /// sizes).
    fn held_bytes(&self, text: &[u8], inline: bool) -> Option<u64> {
        match self.codec {
            None => {
                let s = self.stream(text, inline)?;
                Some(s.claimed.min(s.present))
            }
            Some((layout, _)) => {
                let h = BlockHeader::read(text, layout)?;
                (0..h.nb).try_fold(0u64, |t, i| t.checked_add(h.block_size(i) as u64))
            }
        }
    }

    /// An uncompressed stream's header count and the bytes it holds.
    fn stream(&self, text: &[u8], inline: bool) -> Option<Stream> {
        let hb = self.hb;
        // The header's characters, white space skipped.
        let head: Vec<u8> = text
            .iter()
            .copied()
            .filter(|c| !c.is_ascii_whitespace())
            .take(b64_len(hb))
            .collect();
        let header = BASE64.decode(head).ok().filter(|h| h.len() >= hb)?;
        let claimed = header_number(&header[..hb], self.doc.big_endian_root);
        let (bytes, junk) = if inline {
            // The text, to its first padding: VTK reads no further than
            // it wants, so what follows the padding's group (a fuzzed
            // character, session 12) is no fault of the array's.
            let ws = |t: &[u8]| t.iter().filter(|c| c.is_ascii_whitespace()).count();
            match memchr::memchr(b'=', text) {
                Some(pad) => {
                    let k = pad - ws(&text[..pad]);
                    let group = (k / 4 + 1) * 4;
                    let junk = text.len() - ws(text) > group;
                    (k / 4 * 3 + [0, 0, 1, 2][k % 4], junk)
                }
                None => {
                    let chars = text.len() - ws(text);
                    if !chars.is_multiple_of(4) {
                        return None; // vtkio refuses it
                    }
                    (chars / 4 * 3, false)
                }
            }
        } else {
            // Appended: to its claimed end or its padding.
            let end = appended_stream_end(text, hb, claimed);
            let pads = text[..end].iter().filter(|&&c| c == b'=').count();
            ((end / 4 * 3).checked_sub(pads)?, false)
        };
        Some(Stream {
            claimed,
            present: (bytes as u64).checked_sub(hb as u64)?,
            junk,
        })
    }

    /// The first `n` bytes of binary data, decoded (and decompressed).
    fn bytes(&self, a: &ReadArray, n: u64) -> Option<Vec<u8>> {
        let n = usize::try_from(n).ok()?;
        let (text, inline) = self.binary_text(a)?;
        let hb = self.hb;
        let Some((layout, codec)) = self.codec else {
            let s = self.stream(text, inline)?;
            if s.claimed.min(s.present) < n as u64 {
                return None;
            }
            let chars: Vec<u8> = text
                .iter()
                .copied()
                .filter(|c| !c.is_ascii_whitespace())
                .take(b64_len(hb + n))
                .collect();
            let decoded = BASE64.decode(&chars[..chars.len() / 4 * 4]).ok()?;
            return decoded.get(hb..hb + n).map(<[u8]>::to_vec);
        };
        let header = BlockHeader::read(text, layout)?;
        let (blocks, starts) = header.blocks(text)?;
        // Grown by what the blocks give, not by `n`, which the piece gives
        // (fuzzing, session 12: a piece of 2⁶⁰ points asked for as much).
        let mut out = Vec::new();
        let mut z = flate2::Decompress::new(true);
        let mut scratch = vec![0u8; 1 << 15];
        for i in 0..header.nb {
            if out.len() >= n {
                break;
            }
            let block = &blocks[starts[i]..starts[i + 1]];
            let want = header.block_size(i);
            let got = match codec {
                Compressor::Lz4 => lz4_block_size(block, want, Some(&mut out)),
                _ => inflate(&mut z, block, want, &mut scratch, &mut |b| {
                    out.extend_from_slice(b)
                }),
            };
            if got.ok()? != want {
                return None;
            }
        }
        (out.len() >= n).then(|| {
            out.truncate(n);
            out
        })
    }

    /// The cut that makes array `a` hold exactly its `wanted` values, if it
    /// holds more.
    fn cut(&self, a: &ReadArray, wanted: u64, size: usize) -> Option<Cut> {
        if wanted == 0 {
            return None; // (an empty compressed array vtkio cannot read)
        }
        let n = wanted.checked_mul(size as u64)?;
        let (text, inline) = self.binary_text(a)?;
        let exact = match self.codec {
            // Inline, vtkio reads the bytes there are; appended, as many as
            // wanted, after a header that must give that many.
            None => {
                let s = self.stream(text, inline)?;
                s.claimed == n && (!inline || (s.present == n && !s.junk))
            }
            Some(_) => self.held_bytes(text, inline)? == n,
        };
        if exact {
            return None;
        }
        let bytes = self.bytes(a, n)?;
        self.with_bytes(a, &bytes)
    }

    /// Binary array `a` given exactly `bytes`: new text, or a new stream.
    fn with_bytes(&self, a: &ReadArray, bytes: &[u8]) -> Option<Cut> {
        let stream = self.encode(bytes)?;
        match &a.data {
            ReadData::Binary(Some(range)) => Some(Cut::Text(range.clone(), stream)),
            ReadData::Appended(_, digits) => Some(Cut::Stream(digits.clone(), stream)),
            _ => None,
        }
    }

    /// The cut that gives a binary `types` array of `size`-byte values its
    /// `wanted` values as VTK keeps them, each one's low byte (VTK 9.7.2
    /// converts cell types to `unsigned char`: `266` in a `UInt16` array
    /// and `-246` in an `Int16` one are tetrahedra, session 20), where one
    /// is outside 0..=255; vtkio refuses such a value. (An `Int8` value
    /// below 0 is left: its low byte is above 127, no tetrahedron.)
    fn cut_types(&self, a: &ReadArray, wanted: u64, size: usize) -> Option<Cut> {
        if wanted == 0 || size == 1 {
            return None;
        }
        let mut bytes = self.bytes(a, wanted.checked_mul(size as u64)?)?;
        let big = self.doc.big_endian_root;
        let mut kept = false;
        for value in bytes.chunks_exact_mut(size) {
            let v = header_number(value, big);
            if v > 255 {
                kept = true;
                value.fill(0);
                value[if big { size - 1 } else { 0 }] = v as u8;
            }
        }
        kept.then(|| self.with_bytes(a, &bytes))?
    }

    /// `bytes` as a binary array's base64 text, in the file's encoding:
    /// header and bytes as one stream, or compressed as one block with its
    /// block header `[1][n][n][nc]` (`np` = `nu`: vtkio reads `np` as the
    /// last block's size) encoded on its own.
    fn encode(&self, bytes: &[u8]) -> Option<Vec<u8>> {
        let number = |v: usize, width: usize| -> Option<Vec<u8>> {
            let v = u64::try_from(v).ok()?;
            if width == 4 && v > u64::from(u32::MAX) {
                return None;
            }
            let le = v.to_le_bytes();
            let mut b = le[..width].to_vec();
            if self.doc.big_endian_root {
                b.reverse();
            }
            Some(b)
        };
        let Some((layout, codec)) = self.codec else {
            let mut raw = number(bytes.len(), self.hb)?;
            raw.extend_from_slice(bytes);
            return Some(BASE64.encode(raw).into_bytes());
        };
        let block = match codec {
            Compressor::Lz4 => lz4_literals(bytes),
            _ => {
                use std::io::Write as _;
                let mut z =
                    flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
                z.write_all(bytes).ok()?;
                z.finish().ok()?
            }
        };
        let w = layout.width;
        let mut header = number(1, w)?;
        header.extend(number(bytes.len(), w)?);
        header.extend(number(bytes.len(), w)?);
        header.extend(number(block.len(), w)?);
        let mut text = BASE64.encode(header).into_bytes();
        text.extend_from_slice(BASE64.encode(block).as_bytes());
        Some(text)
    }
}

/// A file refused for an ASCII array `a` of which VTK reads `wanted`
/// values and cannot.
fn refusal(a: &ReadArray, wanted: u64, why: stream::Refusal) -> String {
    let array = array_said(a);
    let what = match why {
        stream::Refusal::Fault(what) => what,
        stream::Refusal::TooFew(read) => {
            let count = match (a.holder, a.name.as_str()) {
                (Holder::PointData | Holder::Points, _) => "NumberOfPoints × NumberOfComponents",
                (Holder::CellData, _) => "NumberOfCells × NumberOfComponents",
                (_, "connectivity") => "the last cell's offset",
                _ => "NumberOfCells",
            };
            format!("holds {read} numbers as VTK reads them, where {count} = {wanted}")
        }
    };
    format!("the {array} {what} (VTK cannot read the file)")
}

/// Array `a` as a refusal names it: "point-data array "density"",
/// "Points array", "array "offsets"".
fn array_said(a: &ReadArray) -> String {
    match a.holder {
        Holder::PointData => format!("point-data array \"{}\"", a.name),
        Holder::CellData => format!("cell-data array \"{}\"", a.name),
        Holder::Points => "Points array".to_string(),
        _ => format!("array \"{}\"", a.name),
    }
}

/// An LZ4 block of one sequence, all literals (LZ4 Block Format: the last
/// sequence of a block has literals only; a literal length of 15 or more
/// continues in bytes of 255 and a last one below it).
fn lz4_literals(bytes: &[u8]) -> Vec<u8> {
    let n = bytes.len();
    let mut out = Vec::with_capacity(n + n / 255 + 2);
    if n < 15 {
        out.push((n as u8) << 4);
    } else {
        out.push(0xF0);
        let mut rest = n - 15;
        while rest >= 255 {
            out.push(255);
            rest -= 255;
        }
        out.push(rest as u8);
    }
    out.extend_from_slice(bytes);
    out
}

/// Where the value of start tag `e`'s one attribute `key` is in `xml`, as
/// written (with any references).
fn value_range(xml: &[u8], e: &quick_xml::events::BytesStart, key: &[u8]) -> Option<Range<usize>> {
    let mut found = None;
    for a in e.attributes().with_checks(false).flatten() {
        if a.key.local_name().as_ref() != key {
            continue;
        }
        let std::borrow::Cow::Borrowed(v) = a.value else {
            return None;
        };
        if found.is_some() {
            return None;
        }
        found = Some(borrowed_range(xml, v)?);
    }
    found
}

/// Where start tag `e`'s name ends in `xml`.
fn after_name(xml: &[u8], e: &quick_xml::events::BytesStart) -> Option<usize> {
    borrowed_range(xml, e.name().as_ref()).map(|r| r.end)
}

/// Where `part`, which borrows from `xml` (the reader reads a slice), is in
/// it; checked.
pub(crate) fn borrowed_range(xml: &[u8], part: &[u8]) -> Option<Range<usize>> {
    let start = (part.as_ptr() as usize).checked_sub(xml.as_ptr() as usize)?;
    let range = start..start.checked_add(part.len())?;
    (xml.get(range.clone())?.as_ptr() == part.as_ptr()).then_some(range)
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_block_of_literals_decodes_to_its_bytes() {
        for n in [1usize, 14, 15, 16, 269, 270, 271, 1000] {
            let bytes: Vec<u8> = (0..n).map(|i| (i * 7 % 251) as u8).collect();
            let block = super::lz4_literals(&bytes);
            let mut out = Vec::new();
            assert_eq!(
                super::lz4_block_size(&block, n, Some(&mut out)),
                Ok(n),
                "{n}"
            );
            assert_eq!(out, bytes, "{n}");
        }
    }
}
