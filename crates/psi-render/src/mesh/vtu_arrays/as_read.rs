//! The arrays of a `.vtu` as VTK reads them, before anything else looks at
//! the file: each in the format VTK reads it in, and the arrays VTK skips
//! blanked out. Every later check, the cut and vtkio then see the arrays
//! VTK reads, and only those.

use super::{Holder, CELL_ARRAYS, VTK_TYPES};
use quick_xml::events::Event;
use std::collections::HashSet;
use std::ops::Range;

/// One change to the file.
enum Edit {
    /// Replace the range with these bytes.
    Text(&'static [u8]),
    /// Fill the range with spaces (every other byte keeps its offset, and
    /// the deserializer takes the spaces for white space between elements).
    Blank,
}

/// `xml` as VTK reads its arrays; `None` where nothing is to change.
///
/// **Formats.** Every `DataArray` or `Array` is given the format VTK reads
/// it in. VTK reads an array from the appended data when it has an offset,
/// whatever its format says, and otherwise inline, base64 where the format
/// is `binary` and ASCII numbers for any other format
/// (`vtkXMLDataReader::ReadArrayValues` asks for the offset first; the
/// format only chooses between the two inline encodings). Tried with VTK
/// 9.7.2 (session 13, finding 57, from a fuzzed file whose `binary` array
/// had no text and an offset): appended files whose scalar was given
/// `format="binary"`, `"ascii"`, `"junk"`, `""` or no format, and an ASCII
/// file whose scalar was given `"junk"`, `""` or no format, all read as the
/// file VTK wrote; psi-render refused all eight, six saying VTK does. So an
/// array with an offset is made `format="appended"`, and one without whose
/// format is not `ascii`, `binary` or `appended` (or missing)
/// `format="ascii"`; an `appended` one without an offset is left to its
/// refusal, which says what VTK does ([`super::XmlArrays::scan`]). An
/// offset counts where VTK's stream reads a number of it
/// ([`super::stream_count`]: `8`, ` 8 `, `8x`, `+8`), and only
/// elements with at most one `format` and one `offset` are changed.
///
/// **Arrays VTK skips** are blanked, start tag to end tag:
/// - in the first piece's `PointData` or `CellData`, an array whose `Name`
///   an earlier array there has, and whose `type` VTK knows. VTK makes its
///   arrays of the first piece's, reads the first of a name and skips the
///   rest ("Another point data array named … already exists. Ignoring."),
///   whatever their data, format, number of components or (numeric,
///   `String` or `Bit`) type; an unknown or missing `type` it refuses even
///   there. vtkio 0.7 reads them all and drops those it cannot decode, so
///   psi-render refused files VTK reads for a later copy's data, or for a
///   scalar named twice. Tried with VTK 9.7.2 (session 14, from two fuzzed
///   files): 24 variants (corrupt, short, long, bad base64 or offset,
///   `String`, `Bit`, 3 or 0 or `abc` components, bad format, `<Array>`,
///   nested elements, in point and cell data, a scalar named twice, before
///   or after the other arrays) all read as the first copy; a later copy
///   of unknown or missing type, and a first copy that is corrupt, VTK
///   refuses, and so does psi-render. A later piece's arrays VTK reads by
///   position, into the first piece's arrays in order, a copy alike (its
///   values went into the array after it); such a piece declares other
///   arrays than the first, and is refused for that
///   ([`super::XmlArrays::scan`]).
/// - in a `Cells` element, any array other than the first `connectivity`,
///   `offsets` and `types`. VTK reads those three (and, for polyhedra,
///   the face arrays) and ignores the rest, whatever their type (VTK 9.7.2,
///   session 14: a second `connectivity` corrupt, or of type `Foo`, `String`
///   or none, a second `offsets` too short, an unnamed array of type `Foo`
///   all read). vtkio 0.7 refuses any fourth array ("Cells data arrays must
///   contain three DataArrays named connectivity, offsets and types",
///   finding 48, session 11: every polyhedral mesh VTK writes got that
///   message). Blanked, a polyhedral mesh reads and is refused by its cell
///   types, as any mesh that is not all tetrahedra is, and a mesh of
///   tetrahedra reads as VTK reads it. An element there that is not an
///   array VTK ignores too, with all it holds; vtkio refuses it ("unknown
///   field `PointData`, expected `DataArray`"). Session 17: a fuzzed file
///   held a copy of the piece's `PointData`, `CellData` and `Points` in
///   its `Cells`, which VTK 9.7.2 read as the mesh without them.
///
/// **Text between elements** is blanked too: text or a CDATA section
/// directly inside the root, `UnstructuredGrid`, `Piece`, `PointData`,
/// `CellData`, `FieldData`, `Points` or `Cells`. VTK ignores it; vtkio
/// refuses it in most of them ("unknown field `$text`", "duplicate field
/// `$value`"). Session 18,
/// finding 70: a fuzzed `%` between two `Cells` arrays, which VTK 9.7.2
/// read; then 350 variants (`%`, `x y`, `&amp;`, CDATA, `1 2 3` at the
/// start or end of each of those elements, five seeds in ASCII, base64,
/// raw and zlib encodings), which VTK read every one of, as psi-render now
/// reads them. Text after the `AppendedData` element counts too.
///
/// Names are compared as read (references resolved). The start tags are
/// read up to the `AppendedData` element (its data may be raw bytes), and
/// the text after it.
pub(crate) fn as_vtk_reads(xml: &[u8]) -> Option<Vec<u8>> {
    let mut reader = quick_xml::Reader::from_reader(xml);
    let mut blanking = Blanking::default();
    // Every open element: which it is, and the names of the arrays it holds.
    let mut frames: Vec<(Holder, HashSet<Vec<u8>>)> = Vec::new();
    let mut pieces = 0usize;
    while let Some((e, empty, Range { start, end })) =
        next_tag(&mut reader, &mut frames, &mut blanking, blank_text)
    {
        let local = e.local_name();
        let holder = match local.as_ref() {
            b"PointData" => Holder::PointData,
            b"CellData" => Holder::CellData,
            b"Points" => Holder::Points,
            b"Cells" => Holder::Cells,
            b"FieldData" => Holder::FieldData,
            b"VTKFile" | b"UnstructuredGrid" | b"Piece" => Holder::Grid,
            b"AppendedData" => {
                if !empty {
                    after_appended_data(xml, end, frames.last(), &mut blanking);
                }
                break;
            }
            _ => Holder::Other,
        };
        if local.as_ref() == b"Piece" && !empty {
            pieces += 1;
        }
        let array = matches!(local.as_ref(), b"DataArray" | b"Array");
        let in_cells = matches!(frames.last(), Some((Holder::Cells, _)));
        if !blanking.inside() && in_cells && !array {
            // Any other element in `Cells`, and what it holds.
            blanking.element(start..end, empty, frames.len());
        } else if !blanking.inside() && array {
            if !skipped(&e, frames.last_mut(), pieces <= 1) {
                blanking.edits.extend(format_as_read(xml, &e));
            } else {
                blanking.element(start..end, empty, frames.len());
            }
        }
        if !empty {
            frames.push((holder, HashSet::new()));
        }
    }
    apply(xml, blanking.edits)
}

/// Where `reader` is in the file.
fn position(reader: &quick_xml::Reader<&[u8]>) -> usize {
    usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX)
}

/// The next start tag of a walk (`true`: an empty element's), and where
/// in the file it ran; `None` at the end of the file or at an error. An
/// end tag pops the innermost of `frames` (pushed by the walk for each
/// element it opens) and ends what `blanking` reads past; text and CDATA
/// go to `on_text` (the text, whether it is a CDATA section, where it
/// ran, the innermost frame).
fn next_tag<'a, F>(
    reader: &mut quick_xml::Reader<&'a [u8]>,
    frames: &mut Vec<F>,
    blanking: &mut Blanking,
    mut on_text: impl FnMut(&[u8], bool, Range<usize>, Option<&F>, &mut Blanking),
) -> Option<(quick_xml::events::BytesStart<'a>, bool, Range<usize>)> {
    loop {
        let (range, event) = next_event(reader);
        match event {
            Ok(Event::Start(e)) => return Some((e, false, range)),
            Ok(Event::Empty(e)) => return Some((e, true, range)),
            Ok(Event::End(_)) => {
                frames.pop();
                blanking.end(range.end, frames.len());
            }
            Ok(Event::Text(t)) => on_text(&t, false, range, frames.last(), blanking),
            Ok(Event::CData(t)) => on_text(&t, true, range, frames.last(), blanking),
            Ok(Event::Eof) | Err(_) => return None,
            Ok(_) => {}
        }
    }
}

/// The next event of `reader`, and where in the file it ran.
fn next_event<'a>(
    reader: &mut quick_xml::Reader<&'a [u8]>,
) -> (Range<usize>, quick_xml::Result<Event<'a>>) {
    let start = position(reader);
    let event = reader.read_event();
    (start..position(reader), event)
}

/// Elements blanked start tag to end tag, as a walk of the file reads
/// them, and the other edits.
#[derive(Default)]
struct Blanking {
    edits: Vec<(Range<usize>, Edit)>,
    /// The element being read past: where its start tag began, and how
    /// many elements were open outside it.
    open: Option<(usize, usize)>,
}

impl Blanking {
    /// Blank the element whose start tag is at `tag` (all of it where it is
    /// `empty`), with `depth` elements open outside it.
    fn element(&mut self, tag: Range<usize>, empty: bool, depth: usize) {
        if empty {
            self.edits.push((tag, Edit::Blank));
        } else {
            self.open = Some((tag.start, depth));
        }
    }

    /// An end tag ending at `end`, `depth` elements open after it.
    fn end(&mut self, end: usize, depth: usize) {
        if let Some((from, _)) = self.open.filter(|&(_, d)| d == depth) {
            self.edits.push((from..end, Edit::Blank));
            self.open = None;
        }
    }

    /// Inside an element being blanked.
    fn inside(&self) -> bool {
        self.open.is_some()
    }
}

/// `xml` with `edits` (in order, not overlapping, as the walks make them)
/// made; `None` for none. An edit out of order is not made (checked, not
/// assumed: finding 74).
fn apply(xml: &[u8], edits: Vec<(Range<usize>, Edit)>) -> Option<Vec<u8>> {
    if edits.is_empty() {
        return None;
    }
    let mut out = Vec::with_capacity(xml.len() + 20 * edits.len());
    let mut at = 0;
    for (range, edit) in edits {
        let (Some(kept), true) = (xml.get(at..range.start), range.end <= xml.len()) else {
            continue;
        };
        out.extend_from_slice(kept);
        match edit {
            Edit::Text(text) => out.extend_from_slice(text),
            Edit::Blank => out.resize(out.len() + range.len(), b' '),
        }
        at = range.end;
    }
    out.extend_from_slice(&xml[at..]);
    Some(out)
}

/// `xml` without the `Array` elements of its point and cell data, blanked
/// start tag to end tag; `None` where it has none. vtkio 0.7 does not read
/// them (psi-render reads them itself: [`super::XmlArrays`]'s unread
/// arrays), but its deserializer wants the `DataArray` elements of point
/// or cell data together, and refuses an `Array` between two ("duplicate
/// field `DataArray`"). VTK writes a string array (`vtkStringArray`) of
/// point data as an `Array`, in the point data's order. Session 18,
/// finding 72: two fuzzed files moved an `Array` between data arrays,
/// which VTK 9.7.2 read; so does a `String` array written there.
pub(crate) fn without_array_elements(xml: &[u8]) -> Option<Vec<u8>> {
    let mut reader = quick_xml::Reader::from_reader(xml);
    let mut blanking = Blanking::default();
    // Every open element: point or cell data, or another (empty).
    let mut frames: Vec<&'static [u8]> = Vec::new();
    while let Some((e, empty, Range { start, end })) =
        next_tag(&mut reader, &mut frames, &mut blanking, |_, _, _, _, _| {})
    {
        let local = e.local_name();
        let kind: &'static [u8] = match local.as_ref() {
            b"PointData" => b"PointData",
            b"CellData" => b"CellData",
            b"AppendedData" => break,
            _ => b"",
        };
        let in_data = matches!(frames.last(), Some(&(b"PointData" | b"CellData")));
        if !blanking.inside() && in_data && local.as_ref() == b"Array" {
            blanking.element(start..end, empty, frames.len());
        }
        if !empty {
            frames.push(kind);
        }
    }
    apply(xml, blanking.edits)
}

/// Blank text (or a CDATA section) `text`, at `range` in the file, where
/// VTK ignores it: directly in an element that holds elements, not data
/// (the root, `UnstructuredGrid`, `Piece`, point, cell and field data,
/// `Points`, `Cells`), and not already inside a skipped array.
fn blank_text(
    text: &[u8],
    cdata: bool,
    range: Range<usize>,
    parent: Option<&(Holder, HashSet<Vec<u8>>)>,
    blanking: &mut Blanking,
) {
    let holds_elements = parent.is_some_and(|(holder, _)| *holder != Holder::Other);
    // An empty CDATA section too: vtkio refuses it in `Cells` ("unknown
    // field `$text`"), and VTK 9.7.2 read 3 of 3 such files (session 24).
    if holds_elements && !blanking.inside() && (cdata || !text.trim_ascii().is_empty()) {
        blanking.edits.push((range, Edit::Blank));
    }
}

/// Blank the text between the end of the `AppendedData` element (the last
/// `</AppendedData>`: its data may be raw bytes) and the end of its
/// parent, as [`blank_text`] does before it.
fn after_appended_data(
    xml: &[u8],
    tag_end: usize,
    parent: Option<&(Holder, HashSet<Vec<u8>>)>,
    blanking: &mut Blanking,
) {
    const END: &[u8] = b"</AppendedData>";
    // After the start tag, which ends at `tag_end`: a `</AppendedData>`
    // before it (text of an earlier element) would put these edits before
    // the walk's (session 18, finding 74: the fuzzer's panic in `apply`).
    let Some(from) = xml
        .get(tag_end..)
        .and_then(|rest| memchr::memmem::rfind(rest, END))
        .map(|at| tag_end + at + END.len())
    else {
        return;
    };
    let mut reader = quick_xml::Reader::from_reader(&xml[from..]);
    loop {
        let (range, event) = next_event(&mut reader);
        let (start, end) = (
            from.saturating_add(range.start),
            from.saturating_add(range.end),
        );
        match event {
            Ok(Event::Text(t)) => blank_text(&t, false, start..end, parent, blanking),
            Ok(Event::CData(t)) => blank_text(&t, true, start..end, parent, blanking),
            Ok(Event::Comment(_) | Event::PI(_)) => {}
            _ => return,
        }
    }
}

/// Whether VTK skips the array `e` opens in the element `parent`, whose
/// arrays' names are noted as they come; `first_piece`: in the file's
/// first `Piece` (or before any).
fn skipped(
    e: &quick_xml::events::BytesStart,
    parent: Option<&mut (Holder, HashSet<Vec<u8>>)>,
    first_piece: bool,
) -> bool {
    let Some((holder, names)) = parent else {
        return false;
    };
    let attr = |key: &[u8]| {
        let a = e
            .attributes()
            .with_checks(false)
            .flatten()
            .find(|a| a.key.local_name().as_ref() == key)?;
        Some(match a.unescape_value() {
            Ok(v) => v.as_bytes().to_vec(),
            Err(_) => a.value.into_owned(),
        })
    };
    let name = attr(b"Name");
    match holder {
        Holder::Cells => match name {
            Some(n) if CELL_ARRAYS.iter().any(|c| c.as_bytes() == n) => !names.insert(n),
            _ => true,
        },
        Holder::PointData | Holder::CellData if first_piece => {
            let Some(n) = name else { return false };
            if names.insert(n) {
                return false;
            }
            attr(b"type").is_some_and(|t| VTK_TYPES.iter().any(|k| k.as_bytes() == t))
        }
        _ => false,
    }
}

/// The edit that gives the array `e` opens the format VTK reads it in
/// ([`as_vtk_reads`]), if it needs one.
fn format_as_read(xml: &[u8], e: &quick_xml::events::BytesStart) -> Option<(Range<usize>, Edit)> {
    // Values as read (references resolved), and the format's as written.
    let (mut offsets, mut formats) = (Vec::new(), Vec::new());
    for a in e.attributes().with_checks(false).flatten() {
        let Ok(value) = a.unescape_value() else {
            continue;
        };
        match a.key.local_name().as_ref() {
            b"offset" => offsets.push(value.into_owned()),
            b"format" => formats.push((a.value, value.into_owned())),
            _ => {}
        }
    }
    let offset = match offsets.as_slice() {
        [] => false,
        [v] => super::stream_count(v, super::ID_MAX).is_some(),
        _ => return None,
    };
    let format: &'static [u8] = match (offset, formats.as_slice()) {
        (true, [(_, f)]) if f == "appended" => return None,
        (false, [(_, f)]) if matches!(f.as_str(), "ascii" | "binary" | "appended") => return None,
        (true, _) => b"appended",
        (false, _) => b"ascii",
    };
    match formats.as_slice() {
        [] => {
            let name = e.name();
            let end = super::cut::borrowed_range(xml, name.as_ref())?.end;
            let attr: &'static [u8] = if offset {
                b" format=\"appended\""
            } else {
                b" format=\"ascii\""
            };
            Some((end..end, Edit::Text(attr)))
        }
        [(std::borrow::Cow::Borrowed(f), _)] => {
            Some((super::cut::borrowed_range(xml, f)?, Edit::Text(format)))
        }
        _ => None,
    }
}
