//! Tetrahedral meshes: reading VTK files with vtkio, validation, writing.
//!
//! Accepted: VTK XML `.vtu` (ASCII, inline binary, appended base64 or raw,
//! uncompressed, zlib or LZ4) and legacy `.vtk` (ASCII, binary) unstructured
//! grids whose cells are all tetrahedra (VTK type 10), with a one-component
//! point-data array for the scalar. Every other cell type is refused with a
//! message naming the cell; tetrahedralize first.

mod appended_stop;
mod cpp_istream;
mod legacy_keys;
mod legacy_layout;
mod legacy_types;
mod vtkio_errors;
mod vtu_arrays;
mod xml_syntax;

use crate::camera::{cross, dot, pow2_floor, sub, V3};
use crate::Error;
use std::path::{Path, PathBuf};
use vtkio::model::{
    Attribute, ByteOrder, CellType, Cells, DataArray, DataSet, ElementType, IOBuffer, Piece,
    UnstructuredGridPiece, Version, VertexNumbers, Vtk,
};

/// Most points accepted.
pub const MAX_POINTS: usize = 1 << 25;
/// Most cells accepted.
pub const MAX_CELLS: usize = 1 << 25;
/// Largest mesh file read (bytes).
pub const MAX_FILE_BYTES: u64 = 8 << 30;

/// A validated tetrahedral mesh with one scalar per point.
#[derive(Debug, Clone)]
pub struct TetMesh {
    /// Point coordinates.
    pub points: Vec<V3>,
    /// Four point indices per tetrahedron.
    pub tets: Vec<[u32; 4]>,
    /// The scalar at each point.
    pub scalars: Vec<f64>,
    /// The scalar's name.
    pub scalar_name: String,
}

/// A tetrahedron's six edges.
#[inline(always)]
fn edges(p: [V3; 4]) -> [V3; 6] {
    [
        sub(p[1], p[0]),
        sub(p[2], p[0]),
        sub(p[3], p[0]),
        sub(p[2], p[1]),
        sub(p[3], p[1]),
        sub(p[3], p[2]),
    ]
}

/// A tetrahedron's triple product of its first three edges (six times its
/// signed volume) and its longest edge's length.
#[inline(always)]
fn measure(e: [V3; 6]) -> (f64, f64) {
    let det = dot(e[0], cross(e[1], e[2]));
    let longest = e.iter().map(|e| dot(*e, *e)).fold(0.0f64, f64::max).sqrt();
    (det, longest)
}

/// [`measure`] again in units of the power of two below the largest edge
/// component (exactly), and that unit; `None` if an edge overflows.
#[cold]
#[inline(never)]
fn remeasure(p: [V3; 4]) -> Option<(f64, f64, f64)> {
    let e = edges(p);
    let m = e.iter().flatten().fold(0.0f64, |m, x| m.max(x.abs()));
    if !m.is_finite() {
        return None;
    }
    let unit = if m > 0.0 { pow2_floor(m) } else { 1.0 };
    let (det, longest) = measure(e.map(|e| e.map(|x| x / unit)));
    Some((det, longest, unit))
}

impl TetMesh {
    /// Validate points, cells and scalars: sizes, finite numbers, indices in
    /// range, four distinct vertices, non-degenerate volume.
    pub fn new(
        points: Vec<V3>,
        tets: Vec<[u32; 4]>,
        scalars: Vec<f64>,
        scalar_name: &str,
    ) -> Result<TetMesh, Error> {
        let bad = |message: String| Error::Mesh {
            path: PathBuf::from("<mesh>"),
            message,
        };
        if points.len() > MAX_POINTS || tets.len() > MAX_CELLS {
            return Err(bad(format!(
                "{} points and {} cells exceed the limits of {MAX_POINTS} and {MAX_CELLS}",
                points.len(),
                tets.len()
            )));
        }
        if tets.is_empty() {
            return Err(bad("the mesh has no cells".into()));
        }
        if scalars.len() != points.len() {
            return Err(bad(format!(
                "scalar \"{scalar_name}\" has {} values for {} points",
                scalars.len(),
                points.len()
            )));
        }
        if let Some(i) = points.iter().position(|p| p.iter().any(|c| !c.is_finite())) {
            return Err(bad(format!(
                "point {i} has a non-finite coordinate {:?}",
                points[i]
            )));
        }
        if let Some(i) = scalars.iter().position(|s| !s.is_finite()) {
            return Err(bad(format!(
                "scalar \"{scalar_name}\" is {} at point {i}; every value must be finite",
                scalars[i]
            )));
        }
        let n = points.len() as u64;
        for (c, t) in tets.iter().enumerate() {
            if let Some(&v) = t.iter().find(|&&v| u64::from(v) >= n) {
                return Err(bad(format!(
                    "cell {c} refers to point {v}, but there are only {n} points"
                )));
            }
            if (0..4).any(|a| (a + 1..4).any(|b| t[a] == t[b])) {
                return Err(bad(format!(
                    "cell {c} is a degenerate tetrahedron: it repeats a point ({t:?})"
                )));
            }
            let p = t.map(|v| points[v as usize]);
            let (det, longest) = measure(edges(p));
            // The test is of shape, not size: a cell whose volume under- or
            // overflows f64 (1e-200 or 1e200 across: taken for flat until
            // session 29, and passed as NaN where it was ∞ - ∞) is measured
            // again in units of the power of two below its largest edge
            // component (dividing by which is exact) before it is refused.
            // (In the refusal's branch, handed the points again, so that the
            // common case keeps its code: testing every cell first cost 7 %
            // more instructions on a binary load, this 1.4 %. A flat cell
            // under about 1e-103 across, whose bound underflows to 0 where
            // its volume's rounding noise does not, passes as it did.)
            if det.abs() <= 1e-10 * longest * longest * longest || det.is_nan() {
                let Some((det, longest, unit)) = remeasure(t.map(|v| points[v as usize])) else {
                    return Err(bad(format!(
                        "cell {c} spans more than a double can hold: its points {t:?} lie \
                         more than {:e} apart along an axis",
                        f64::MAX
                    )));
                };
                if det.abs() <= 1e-10 * longest * longest * longest {
                    return Err(bad(format!(
                        "cell {c} is a degenerate tetrahedron: its four points {t:?} are \
                         (nearly) coplanar, volume {:.3e}",
                        det.abs() / 6.0 * unit * unit * unit
                    )));
                }
            }
        }
        Ok(TetMesh {
            points,
            tets,
            scalars,
            scalar_name: scalar_name.to_string(),
        })
    }

    /// Axis-aligned bounds (min, max) of the points the cells use. A point
    /// no cell uses is not drawn, and does not count: one 1.8e19 away made
    /// the mesh's size, and every tolerance relative to it, as large (the
    /// plane before the eye behind which faces are not binned culled every
    /// face: an empty image; finding 117, session 31).
    pub fn bounds(&self) -> (V3, V3) {
        // Marking the used points first reads each point once, not once a
        // cell it is in (six times, in a mesh of cubes cut in six).
        let mut used = vec![false; self.points.len()];
        for &v in self.tets.iter().flatten() {
            used[v as usize] = true;
        }
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for (p, _) in self.points.iter().zip(&used).filter(|(_, &u)| u) {
            for k in 0..3 {
                // (Comparisons: the points are finite, and `f64::min`
                // spends instructions on NaN.)
                lo[k] = if p[k] < lo[k] { p[k] } else { lo[k] };
                hi[k] = if p[k] > hi[k] { p[k] } else { hi[k] };
            }
        }
        (lo, hi)
    }

    /// Smallest and largest scalar.
    pub fn scalar_range(&self) -> (f64, f64) {
        self.scalars
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &s| {
                (a.min(s), b.max(s))
            })
    }
}

/// Read a `.vtu` or `.vtk` file and take point array `scalar` as the scalar.
///
/// Malformed files give an [`Error`], never a panic: the parsing is vtkio's,
/// which panics on some truncated or inconsistent files, and runs under
/// [`std::panic::catch_unwind`]. A program that embeds this reader and builds
/// with `panic = "abort"` loses that containment (such a file would abort
/// it); the `psi-render` binary builds with unwinding. The panic hook still
/// runs, so the default one prints vtkio's message to stderr; a program that
/// wants quiet sets its own (`std::panic::set_hook`), as `psi-render` does.
pub fn read(path: &Path, scalar: &str) -> Result<TetMesh, Error> {
    let mesh_err = |message: String| Error::Mesh {
        path: path.to_path_buf(),
        message,
    };
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .unwrap_or_default();
    if ext != "vtu" && ext != "vtk" {
        return Err(mesh_err(
            "unknown file type; expected a VTK XML unstructured grid (.vtu) or a legacy VTK file (.vtk)"
                .into(),
        ));
    }
    let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
    if meta.len() > MAX_FILE_BYTES {
        return Err(mesh_err(format!(
            "file is {} bytes, more than the {MAX_FILE_BYTES} accepted",
            meta.len()
        )));
    }
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    parse_at(path, bytes, ext == "vtk", scalar)
}

/// Parse a mesh held in memory: a `.vtu` (`legacy` false) or legacy `.vtk`
/// (`legacy` true) file's bytes, with point array `scalar` as the scalar.
/// Errors name the file `<memory>`. [`read`] is this after reading the file.
pub fn from_bytes(bytes: &[u8], legacy: bool, scalar: &str) -> Result<TetMesh, Error> {
    parse_at(Path::new("<memory>"), bytes.to_vec(), legacy, scalar)
}

fn parse_at(path: &Path, bytes: Vec<u8>, legacy: bool, scalar: &str) -> Result<TetMesh, Error> {
    let mesh_err = |message: String| Error::Mesh {
        path: path.to_path_buf(),
        message: crate::error::one_line(message),
    };
    let parse_err = |message: String| Error::Parse {
        path: path.to_path_buf(),
        message: crate::error::one_line(message),
    };
    let parsed = std::panic::catch_unwind(|| -> Result<(Vtk, ReadNotes), String> {
        if !legacy {
            // quick-xml skips a UTF-8 byte-order mark and counts its
            // positions from after it, and every pass here that edits the
            // file by position would then edit 3 bytes off: a BOM file whose
            // array held more values than VTK reads was refused, not cut
            // (finding 77, session 19). The mark says only UTF-8, which
            // `check_utf8` takes as no mark; it is dropped first.
            const BOM: &[u8] = b"\xEF\xBB\xBF";
            let bytes = bytes.strip_prefix(BOM).unwrap_or(&bytes);
            if bytes.starts_with(BOM) {
                // Which quick-xml would now skip as the first.
                let what = "text outside the root element (a second byte-order mark)";
                return Err(xml_syntax::not_well_formed(what, 3));
            }
            let converted = raw_appended_to_base64(bytes)?;
            let data = converted.as_deref().unwrap_or(bytes);
            // Every array in the format VTK reads it in (one with an offset
            // from the appended data, whatever its format says), and the
            // arrays VTK skips blanked out.
            check_utf8(data)?;
            let formats = vtu_arrays::as_vtk_reads(data);
            // VTK's parser reads the arrays VTK then skips: they must be
            // well-formed XML, which the scan of the blanked file cannot see.
            if formats.is_some() {
                if let Some(error) = xml_syntax::Document::first_error(data) {
                    return Err(error);
                }
            }
            let data = formats.as_deref().unwrap_or(data);
            let doc = vtu_arrays::XmlArrays::scan(data);
            let repaired = match &doc {
                Some(doc) => {
                    doc.check_arrays(scalar)?;
                    doc.check_compressed(data)?
                }
                None => None,
            };
            let data = repaired.as_deref().unwrap_or(data);
            // What vtkio reads: arrays holding more values than VTK reads
            // of them cut to those, ASCII ones as the numbers VTK reads;
            // the checks after it look at `data`.
            let cut = match &doc {
                Some(doc) => doc.cut_excess(data)?,
                None => None,
            };
            let handed = cut.as_deref().unwrap_or(data);
            let unlisted = doc
                .as_ref()
                .filter(|doc| doc.array_between_data_arrays())
                .and_then(|_| vtu_arrays::without_array_elements(handed));
            let handed = unlisted.as_deref().unwrap_or(handed);
            let vtk = Vtk::parse_xml(handed).map_err(|e| {
                vtkio_errors::is_ascii_word(&e)
                    .then(|| vtu_arrays::unparsed_ascii_word(handed))
                    .flatten()
                    .unwrap_or_else(|| vtkio_errors::describe(&e))
            })?;
            if let Some(doc) = &doc {
                doc.check_dropped(&vtk, handed)?;
                doc.check_appended(data, &vtk)?;
            }
            let notes = ReadNotes {
                unsigned_short: false,
                legacy: false,
            };
            Ok((vtk, notes))
        } else {
            // The walk of the file as VTK reads it (`walk`): its verdict,
            // once vtkio has read the file, and whether vtkio would end a
            // METADATA block elsewhere than VTK; and the copy vtkio is
            // handed, without what VTK reads and vtkio does not, its array
            // types renamed to vtkio's (`alias_types`).
            let (walked, foreign) = legacy_layout::walk(&bytes, scalar);
            let cut = (!foreign.is_empty()).then(|| legacy_layout::spliced(&bytes, &foreign));
            let data = cut.as_deref().unwrap_or(&bytes);
            let aliased = legacy_types::alias_types(data);
            let data = aliased.as_ref().map_or(data, |a| a.bytes.as_slice());
            let without_blocks = || {
                let blocks = legacy_layout::metadata_blocks(data);
                (!blocks.is_empty()).then(|| legacy_layout::without(data, &blocks))
            };
            // Where vtkio's parser stops, or would end a block elsewhere,
            // the file without its METADATA blocks, which psi-render does
            // not use and VTK reads past lines of that vtkio does not know
            // (`metadata_blocks`).
            let divergent = walked.as_ref().ok().and_then(Option::as_deref);
            let kept = divergent.and_then(|_| without_blocks());
            let vtk = if divergent.is_some() {
                parse_legacy(kept.as_deref().unwrap_or(data))
            } else {
                parse_legacy(data).or_else(|e| match without_blocks() {
                    Some(kept) => parse_legacy(kept.as_slice()).map_err(|_| e),
                    None => Err(e),
                })
            };
            let vtk = vtk.map_err(|e| {
                legacy_types::unsupported_type(data)
                    // Where VTK's own reading fails, that (with its line)
                    // says more than vtkio's parser error.
                    .or_else(|| walked.clone().err())
                    // VTK's blocks took lines vtkio would read as sections,
                    // or left it lines vtkio would read as the block's.
                    .or_else(|| {
                        let read = kept.as_deref().unwrap_or(data);
                        let how = "VTK reads an array's keys across lines and past empty \
                                   ones, where vtkio ends the block at its first empty line";
                        divergent.map(|at| match memchr::memmem::find(read, b"\nCELLS ") {
                            None => format!(
                                "the mesh has no cells as VTK reads the file: its METADATA \
                                 block at {at} reads on over the CELLS section ({how})"
                            ),
                            Some(_) => format!(
                                "VTK ends the METADATA block at {at} elsewhere than vtkio \
                                 ({how}), and the file as VTK reads it past its blocks is not \
                                 one vtkio 0.7 parses ({e}); VTK's own reader may read the \
                                 file, and a copy VTK or ParaView writes reads in both"
                            ),
                        })
                    })
                    // VTK reads a grid without cells; vtkio does not. (Only
                    // the message depends on this search.)
                    .or_else(|| {
                        memchr::memmem::find(data, b"\nCELLS ")
                            .is_none()
                            .then(|| "the mesh has no cells (the file has no CELLS section)".into())
                    })
                    // The layout is one VTK reads, and vtkio's parser (nom)
                    // stopped somewhere in it, with only the name of the
                    // token it wanted ("Parse error: CrLf"): say whose
                    // reading failed (session 12: 5 fuzzed files VTK read).
                    .unwrap_or_else(|| {
                        format!(
                            "its parser (vtkio 0.7) stops at a token it does not expect \
                             ({e}); VTK's own reader may read the file, and a copy VTK or \
                             ParaView writes reads in both"
                        )
                    })
            })?;
            // vtkio read it; VTK must read it the same way.
            walked?;
            let notes = ReadNotes {
                unsigned_short: aliased.is_some_and(|a| {
                    a.unsigned_short
                        .iter()
                        .any(|n| legacy_name_is(n.as_bytes(), scalar))
                }),
                legacy: true,
            };
            Ok((vtk, notes))
        }
    });
    let (vtk, notes) = match parsed {
        Ok(Ok(parsed)) => parsed,
        Ok(Err(message)) => return Err(parse_err(message)),
        Err(_) => {
            return Err(parse_err(
                "the file is malformed or truncated (the VTK reader gave up)".into(),
            ))
        }
    };
    drop(bytes);
    let extracted = std::panic::catch_unwind(move || extract(vtk, scalar, notes));
    match extracted {
        Ok(Ok((points, tets, scalars))) => {
            TetMesh::new(points, tets, scalars, scalar).map_err(|e| match e {
                Error::Mesh { message, .. } => mesh_err(message),
                other => other,
            })
        }
        Ok(Err(message)) => Err(mesh_err(message)),
        Err(_) => Err(parse_err(
            "the file is malformed or truncated (its data do not match its header)".into(),
        )),
    }
}

/// vtkio's parse of a legacy file, its version line written as vtkio reads
/// one where VTK reads it and vtkio would not
/// ([`legacy_layout::vtkio_version_line`]).
fn parse_legacy(data: &[u8]) -> Result<Vtk, vtkio::Error> {
    let versioned = legacy_layout::vtkio_version_line(data);
    Vtk::parse_legacy_be(versioned.as_deref().unwrap_or(data))
}

type Parts = (Vec<V3>, Vec<[u32; 4]>, Vec<f64>);

/// What the reading noted about the scalar that vtkio's model does not say.
#[derive(Clone, Copy)]
struct ReadNotes {
    /// Its legacy type `unsigned_short` was read as `short` (vtkio 0.7 has
    /// no `unsigned_short`): its values are put back.
    unsigned_short: bool,
    /// A legacy file: its array names are `%`-encoded.
    legacy: bool,
}

/// A legacy file's array name as VTK reads it (`vtkDataReader::
/// DecodeString`): VTK's writer encodes white space and other bytes as
/// `%XX` (`my%20density`), and its reader decodes them, so the name a
/// user sees in ParaView is `my density`. vtkio 0.7 keeps the encoded
/// name.
///
/// The decoding is VTK 9.7.2's, byte for byte (finding 97, session 25):
/// a `%` with two bytes after it becomes the byte `sscanf("0x" + those
/// two, "%x")` reads, which is 0 where the first is no hexadecimal digit
/// and the first digit's value where only the second is none (`%4g` is
/// 4); a `%` in the last two bytes is dropped (`density%4` is `density4`);
/// and the name ends at the first byte 0 (`density%zz` and `density%`
/// are `density`, `dens%00ity` is `dens`). psi-render had kept a `%`
/// without two hexadecimal digits, so of `SCALARS density` and a later
/// `FIELD` array `density%zz` it read the first, where VTK's second
/// replaced it (12 of 12 such files read other values than VTK).
///
/// `None` for a name of 1 or 2 bytes that holds a `%`: VTK's length test
/// (`cc <= len - 3`, in `size_t`) wraps, and it decodes the bytes after
/// the name's end, whatever its buffer held before.
pub(crate) fn decode_legacy_name(b: &[u8]) -> Option<std::borrow::Cow<'_, [u8]>> {
    if !b.contains(&b'%') {
        return Some(b.into());
    }
    if b.len() < 3 {
        return None;
    }
    let hex = |c: u8| char::from(c).to_digit(16).map(|d| d as u8);
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        match b[i] {
            b'%' if i + 2 < b.len() => {
                out.push(match (hex(b[i + 1]), hex(b[i + 2])) {
                    (Some(h), Some(l)) => h << 4 | l,
                    (Some(h), None) => h,
                    (None, _) => 0,
                });
                i += 3;
            }
            b'%' => i += 1,
            c => {
                out.push(c);
                i += 1;
            }
        }
    }
    if let Some(end) = out.iter().position(|&c| c == 0) {
        out.truncate(end);
    }
    Some(out.into())
}

/// Whether legacy array `name` is `scalar` as VTK reads names (see
/// [`decode_legacy_name`]).
pub(crate) fn legacy_name_is(name: &[u8], scalar: &str) -> bool {
    decode_legacy_name(name).is_some_and(|n| *n == *scalar.as_bytes())
}

/// The mesh of `vtk`, with point array `scalar`.
fn extract(vtk: Vtk, scalar: &str, notes: ReadNotes) -> Result<Parts, String> {
    let pieces = match vtk.data {
        DataSet::UnstructuredGrid { pieces, .. } => pieces,
        other => {
            return Err(format!(
                "holds {}; psi-render reads unstructured grids (vtkUnstructuredGrid)",
                data_set_name(&other)
            ))
        }
    };
    let mut points: Vec<V3> = Vec::new();
    let mut tets: Vec<[u32; 4]> = Vec::new();
    let mut scalars: Vec<f64> = Vec::new();
    let mut cell_base = 0usize;
    for piece in pieces {
        let piece: UnstructuredGridPiece = match piece {
            Piece::Inline(p) => *p,
            Piece::Source(src, _) => {
                return Err(format!(
                    "refers to piece file {src}; parallel (.pvtu) files are not supported, \
                     open the piece itself"
                ))
            }
            Piece::Loaded(_) => return Err("nested data sets are not supported".into()),
        };
        let np = piece.points.len() / 3;
        if !piece.points.len().is_multiple_of(3) {
            return Err(format!(
                "the points array has {} numbers, not a multiple of 3",
                piece.points.len()
            ));
        }
        let nc = piece.cells.types.len();
        if points.len() + np > MAX_POINTS || tets.len() + nc > MAX_CELLS {
            return Err(format!(
                "{} points and {} cells exceed the limits of {MAX_POINTS} and {MAX_CELLS}",
                points.len() + np,
                tets.len() + nc
            ));
        }
        let base = u32::try_from(points.len()).map_err(|_| "too many points".to_string())?;
        let coords: Vec<f64> = piece
            .points
            .cast_into::<f64>()
            .ok_or("the points array is not numeric")?;
        points.extend(coords.chunks_exact(3).map(|c| [c[0], c[1], c[2]]));
        tets.reserve(nc);
        for_each_cell(&piece.cells, |i, ty, verts| {
            if ty != CellType::Tetra {
                return Err(format!(
                    "cell {} is a {ty:?} (VTK cell type {}); psi-render renders tetrahedra \
                     (type 10) only and refuses other cells: tetrahedralize the mesh first \
                     (ParaView: Filters > Tetrahedralize; VTK: vtkDataSetTriangleFilter)",
                    cell_base + i,
                    ty as u8
                ));
            }
            if verts.len() != 4 {
                return Err(format!(
                    "cell {} is a tetrahedron with {} points instead of 4",
                    cell_base + i,
                    verts.len()
                ));
            }
            let mut t = [0u32; 4];
            for k in 0..4 {
                let v = u32::try_from(verts[k])
                    .ok()
                    .and_then(|v| v.checked_add(base))
                    .filter(|&v| (v as usize) < base as usize + np)
                    .ok_or_else(|| {
                        format!(
                            "cell {} refers to point {}, but there are only {np} points",
                            cell_base + i,
                            verts[k]
                        )
                    })?;
                t[k] = v;
            }
            tets.push(t);
            Ok(())
        })?;
        cell_base += nc;
        let values = find_scalar(&piece.data, scalar, np, notes)?;
        scalars.extend(values);
    }
    Ok((points, tets, scalars))
}

fn data_set_name(d: &DataSet) -> &'static str {
    match d {
        DataSet::ImageData { .. } => "image data (vtkImageData)",
        DataSet::StructuredGrid { .. } => "a structured grid (vtkStructuredGrid)",
        DataSet::RectilinearGrid { .. } => "a rectilinear grid (vtkRectilinearGrid)",
        DataSet::PolyData { .. } => "polygonal data (vtkPolyData)",
        DataSet::UnstructuredGrid { .. } => "an unstructured grid",
        DataSet::Field { .. } => "field data only",
    }
}

/// Call `f(index, type, vertices)` for every cell, checking the connectivity.
fn for_each_cell(
    cells: &Cells,
    mut f: impl FnMut(usize, CellType, &[u64]) -> Result<(), String>,
) -> Result<(), String> {
    let nc = cells.types.len();
    let mut verts: Vec<u64> = Vec::with_capacity(32);
    match &cells.cell_verts {
        VertexNumbers::Legacy {
            num_cells,
            vertices,
        } => {
            if *num_cells as usize != nc {
                return Err(format!("{num_cells} cells in CELLS but {nc} in CELL_TYPES"));
            }
            let mut pos = 0usize;
            for (i, &ty) in cells.types.iter().enumerate() {
                let n = *vertices.get(pos).ok_or("the cell list is truncated")? as usize;
                let list = vertices
                    .get(pos + 1..pos + 1 + n)
                    .ok_or("the cell list is truncated")?;
                verts.clear();
                verts.extend(list.iter().map(|&v| u64::from(v)));
                f(i, ty, &verts)?;
                pos += 1 + n;
            }
        }
        VertexNumbers::XML {
            connectivity,
            offsets,
        } => {
            let offs: &[u64] = if offsets.len() == nc + 1 && offsets.first() == Some(&0) {
                &offsets[1..]
            } else {
                offsets
            };
            if offs.len() != nc {
                return Err(format!(
                    "{} cell offsets for {nc} cell types",
                    offsets.len()
                ));
            }
            let mut start = 0usize;
            for (i, &ty) in cells.types.iter().enumerate() {
                let end = usize::try_from(offs[i]).map_err(|_| "bad cell offset")?;
                let list = connectivity
                    .get(start..end)
                    .ok_or_else(|| format!("cell {i} has an invalid offset {end}"))?;
                f(i, ty, list)?;
                start = end;
            }
        }
    }
    Ok(())
}

fn find_scalar(
    data: &vtkio::model::Attributes,
    name: &str,
    np: usize,
    notes: ReadNotes,
) -> Result<Vec<f64>, String> {
    // An `unsigned_short` array read as `short`: the bits are the u16's.
    let values = |buffer: &IOBuffer| -> Result<Vec<f64>, String> {
        let values = scalar_values(buffer, name, np)?;
        Ok(match buffer {
            IOBuffer::I16(_) if notes.unsigned_short => values
                .into_iter()
                .map(|v| if v < 0.0 { v + 65536.0 } else { v })
                .collect(),
            _ => values,
        })
    };
    // The name as VTK shows it, and whether it is the scalar's.
    let shown = |n: &str| -> String {
        match decode_legacy_name(n.as_bytes()) {
            Some(d) if notes.legacy => String::from_utf8_lossy(&d).into_owned(),
            _ => n.to_string(),
        }
    };
    let is = |n: &str| {
        if notes.legacy {
            legacy_name_is(n.as_bytes(), name)
        } else {
            n == name
        }
    };
    if notes.legacy {
        let unreadable = data
            .point
            .iter()
            .flat_map(|attr| match attr {
                Attribute::DataArray(d) => vec![&d.name],
                Attribute::Field { data_array, .. } => data_array.iter().map(|f| &f.name).collect(),
            })
            .find(|n| decode_legacy_name(n.as_bytes()).is_none());
        if let Some(n) = unreadable {
            return Err(format!(
                "point array name \"{n}\" is of 1 or 2 bytes and holds a %: VTK's decoding \
                 of it reads past the name's end, so the name VTK gives the array is not the \
                 file's to say"
            ));
        }
    }
    // Finding 93 (session 24): VTK's legacy reader adds each array to the
    // point data by name (`vtkFieldData::AddArray` replaces an array of the
    // same name), so of two `SCALARS`, `FIELD` or other arrays of the
    // scalar's name it keeps the last it reads; and it reads only the
    // first `SCALARS` section unless told to read all. psi-render took the
    // first, and read other values than VTK (3 of 3 files). The XML reader
    // keeps the first ("Another point data array named density already
    // exists. Ignoring."), as psi-render does.
    if notes.legacy {
        let named = data
            .point
            .iter()
            .map(|attr| match attr {
                Attribute::DataArray(d) => {
                    usize::from(d.elem != ElementType::LookupTable && is(&d.name))
                }
                Attribute::Field { data_array, .. } => {
                    data_array.iter().filter(|f| is(&f.name)).count()
                }
            })
            .sum::<usize>();
        if named > 1 {
            return Err(format!(
                "the file has {named} point-data arrays named \"{name}\": VTK's legacy reader \
                 keeps the last it reads, and reads only the first SCALARS section unless told \
                 to read all, so which one VTK reads is not the file's to say"
            ));
        }
    }
    let mut available = Vec::new();
    for attr in &data.point {
        match attr {
            // A legacy `LOOKUP_TABLE` section is a color table, not a point
            // array (`vtkDataReader::ReadLutData`); vtkio 0.7 lists it as
            // one, and its RGBA bytes were read as the scalar (a mutant's
            // `COLOR_SCALARS density 1` made `LOOKUP_TABLE density 1`,
            // fuzz/vtk_mutants.py, session 9).
            Attribute::DataArray(DataArray {
                elem: ElementType::LookupTable,
                ..
            }) => {}
            Attribute::DataArray(DataArray {
                name: n,
                data,
                elem,
            }) => {
                if is(n) {
                    let values = values(data)?;
                    return Ok(match (elem, data) {
                        (ElementType::ColorScalars(_), IOBuffer::F32(_)) => values
                            .into_iter()
                            .map(color_byte)
                            .collect::<Result<_, _>>()?,
                        _ => values,
                    });
                }
                available.push(shown(n));
            }
            Attribute::Field { data_array, .. } => {
                for fa in data_array {
                    if is(&fa.name) {
                        return values(&fa.data);
                    }
                    available.push(shown(&fa.name));
                }
            }
        }
    }
    let in_cells = data.cell.iter().any(|a| match a {
        Attribute::DataArray(d) => d.elem != ElementType::LookupTable && is(&d.name),
        Attribute::Field { data_array, .. } => data_array.iter().any(|f| is(&f.name)),
    });
    if in_cells {
        return Err(format!(
            "\"{name}\" is cell data; psi-render needs a point-data scalar"
        ));
    }
    Err(if available.is_empty() {
        format!("no point-data array named \"{name}\" (the file has no point data)")
    } else {
        format!(
            "no point-data array named \"{name}\"; the file has: {}",
            available.join(", ")
        )
    })
}

/// A legacy ASCII file's `COLOR_SCALARS` value (a float in [0, 1]) as the
/// byte VTK reads it as, and as a binary file stores it: `c·255 + 0.5`,
/// truncated (`vtkDataReader`; 0.380392 is 97, 0.5 is 128). vtkio 0.7
/// keeps the float, so the same mesh had scalars 255 times smaller in
/// ASCII than in binary (found by comparing with VTK 9.7.2). A value whose
/// byte would lie outside 0..=255 is refused: VTK's writer never writes
/// one, and VTK's cast of it to a byte is undefined in C++ (on x86 it
/// wraps: 1.128 reads as 32).
fn color_byte(c: f64) -> Result<f64, String> {
    if c.is_nan() {
        return Ok(c); // refused as non-finite when the mesh is checked
    }
    let byte = (c * 255.0 + 0.5).trunc();
    if (0.0..=255.0).contains(&byte) {
        Ok(byte + 0.0) // -0.0 (from c in (-1/510, 0)) is the byte 0
    } else {
        Err(format!(
            "COLOR_SCALARS value {} is outside [0, 1] (it has no byte value)",
            c as f32 // read as f32
        ))
    }
}

fn scalar_values(data: &IOBuffer, name: &str, np: usize) -> Result<Vec<f64>, String> {
    if data.len() != np {
        if np > 0 && data.len().is_multiple_of(np) {
            return Err(format!(
                "point array \"{name}\" has {} components; psi-render needs a one-component scalar",
                data.len() / np
            ));
        }
        return Err(format!(
            "point array \"{name}\" has {} values for {np} points",
            data.len()
        ));
    }
    data.cast_into::<f64>()
        .ok_or_else(|| format!("point array \"{name}\" is not numeric"))
}

/// Whether an `<AppendedData …` start tag (`tag`, from its `<` to before
/// its `>`) has `encoding="raw"` as an XML reader reads it: quoted either
/// way, white space around `=`, a reference for a character
/// (`&#114;aw`). Only `raw` is: VTK reads the data as base64 for any other
/// value (`vtkXMLDataParser::StartElement`), and an attribute of value "raw"
/// other than `encoding` is not it.
fn encoding_is_raw(tag: &[u8]) -> bool {
    let Some(content) = tag.strip_prefix(b"<") else {
        return false;
    };
    let content = content.strip_suffix(b"/").unwrap_or(content);
    let name_len = content
        .iter()
        .position(|b| b.is_ascii_whitespace())
        .unwrap_or(content.len());
    let e = quick_xml::events::BytesStart::from_content(String::from_utf8_lossy(content), name_len);
    e.attributes()
        .with_checks(false)
        .flatten()
        .any(|a| a.key.as_ref() == b"encoding" && a.unescape_value().is_ok_and(|v| v == "raw"))
}

/// What the raw appended data's conversion reads of the XML before it,
/// `head`, read as an XML reader (VTK's expat) reads it: attribute values
/// quoted either way, with white space around `=` and references for
/// characters. (Finding 92, session 24: a text search for ` offset="`,
/// `header_type="UInt64"` and `BigEndian` missed `offset = "36"`,
/// `offset='36'` and `offset="&#51;6"`, which VTK reads, and took an
/// attribute `x="BigEndian"` for the byte order; such files were refused,
/// several saying VTK refuses them.)
struct RawHead {
    /// The root's `header_type`: 8 bytes for `UInt64`, else 4 (VTK reads
    /// an empty value as none, and so as `UInt32`; another is refused
    /// after the conversion).
    header_bytes: usize,
    /// The root's `byte_order` is `BigEndian`.
    big_endian: bool,
    /// The root names a compressor (VTK reads an empty value as none).
    compressed: bool,
    /// The value of each array's `offset` as written in `head`, and the
    /// offset VTK reads there.
    sites: Vec<(std::ops::Range<usize>, usize)>,
}

fn raw_head(head: &[u8]) -> Result<RawHead, String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_reader(head);
    let mut read = RawHead {
        header_bytes: 4,
        big_endian: false,
        compressed: false,
        sites: Vec::new(),
    };
    let mut root = true;
    loop {
        let e = match reader.read_event() {
            Ok(Event::Start(e) | Event::Empty(e)) => e,
            // The XML checks after the conversion refuse a malformed head.
            Ok(Event::Eof) | Err(_) => break,
            Ok(_) => continue,
        };
        let array = matches!(e.name().as_ref(), b"DataArray" | b"Array");
        for a in e.attributes().with_checks(false).flatten() {
            let Ok(value) = a.unescape_value() else {
                continue;
            };
            match a.key.as_ref() {
                b"header_type" if root => read.header_bytes = if value == "UInt64" { 8 } else { 4 },
                b"byte_order" if root => read.big_endian = value == "BigEndian",
                b"compressor" if root => read.compressed = !value.is_empty(),
                b"offset" if array => {
                    // As VTK reads it: `8x` is 8 (`vtu_arrays::stream_count`).
                    let offset = vtu_arrays::stream_count(&value, vtu_arrays::ID_MAX)
                        .and_then(|v| usize::try_from(v).ok())
                        .ok_or_else(|| format!("bad offset \"{value}\""))?;
                    let std::borrow::Cow::Borrowed(raw) = a.value else {
                        return Err(format!("bad offset \"{value}\""));
                    };
                    let at = vtu_arrays::borrowed_range(head, raw)
                        .ok_or_else(|| format!("bad offset \"{value}\""))?;
                    read.sites.push((at, offset));
                }
                _ => {}
            }
        }
        root = false;
    }
    Ok(read)
}

/// VTK's XML `AppendedData encoding="raw"` (VTK's and ParaView's default
/// when writing `.vtu`) is not valid XML text, and vtkio reads appended data
/// only when it is base64-encoded. Re-encode the raw blocks as base64 (as
/// VTK itself writes them with `EncodeAppendedData`), fixing the offsets.
/// Returns `None` when there is no raw appended data.
pub(crate) fn raw_appended_to_base64(bytes: &[u8]) -> Result<Option<Vec<u8>>, String> {
    use base64::Engine as _;
    let Some(tag_start) = find(bytes, b"<AppendedData") else {
        return Ok(None);
    };
    let tag_len = find(&bytes[tag_start..], b">").ok_or("unterminated <AppendedData> tag")?;
    if !encoding_is_raw(&bytes[tag_start..tag_start + tag_len]) {
        return Ok(None);
    }
    // The tag is written anew below, so the check of the XML after this
    // would not see it as written (finding 83, session 20: expat refused
    // `<AppendedData encoding="raw"5>`, which psi-render read).
    let raw_tag = &bytes[tag_start + 1..tag_start + tag_len];
    let raw_tag = raw_tag.strip_suffix(b"/").unwrap_or(raw_tag);
    xml_syntax::start_tag(raw_tag).map_err(|e| xml_syntax::not_well_formed(e, tag_start))?;
    let head = std::str::from_utf8(&bytes[..tag_start])
        .map_err(|_| "the XML before <AppendedData> is not UTF-8 text")?;
    let mut pos = tag_start + tag_len + 1;
    while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
        pos += 1;
    }
    if bytes.get(pos) != Some(&b'_') {
        return Err("appended data does not start with '_'".into());
    }
    let blob_start = pos + 1;
    let blob_end = rfind(bytes, b"</AppendedData>")
        .filter(|&e| e >= blob_start)
        .ok_or("the file is truncated: </AppendedData> is missing")?;
    let blob = &bytes[blob_start..blob_end];

    let RawHead {
        header_bytes,
        big_endian,
        compressed,
        sites,
    } = raw_head(head.as_bytes())?;
    let read_num = |at: usize| -> Result<usize, String> {
        let b = blob
            .get(
                at..at
                    .checked_add(header_bytes)
                    .ok_or("bad offset in appended data")?,
            )
            .ok_or("the appended data is truncated")?;
        let mut v: u64 = 0;
        for k in 0..header_bytes {
            let byte = if big_endian {
                b[k]
            } else {
                b[header_bytes - 1 - k]
            };
            v = (v << 8) | u64::from(byte);
        }
        usize::try_from(v).map_err(|_| "bad size in appended data".to_string())
    };
    let mut offsets: Vec<usize> = sites.iter().map(|s| s.1).collect();
    offsets.sort_unstable();
    offsets.dedup();
    let engine = base64::engine::general_purpose::STANDARD;
    let mut out_blob = String::new();
    let mut new_offset = std::collections::HashMap::new();
    for &off in &offsets {
        new_offset.insert(off, out_blob.len());
        if compressed {
            let nb = read_num(off)?;
            if nb > blob.len() / header_bytes.max(1) {
                return Err("bad block count in appended data".into());
            }
            let hlen = (3 + nb) * header_bytes;
            // Offsets and sizes come from the file: every sum is checked
            // (found by fuzzing: `off + header_bytes + n` overflowed).
            let too_big = || "bad size in appended data".to_string();
            let header_end = off.checked_add(hlen).ok_or_else(too_big)?;
            let header = blob
                .get(off..header_end)
                .ok_or("the appended data is truncated")?;
            let mut total = 0usize;
            for b in 0..nb {
                total = total
                    .checked_add(read_num(off + (3 + b) * header_bytes)?)
                    .ok_or("bad size in appended data")?;
            }
            let data_end = header_end.checked_add(total).ok_or_else(too_big)?;
            let data = blob
                .get(header_end..data_end)
                .ok_or("the appended data is truncated")?;
            out_blob.push_str(&engine.encode(header));
            out_blob.push_str(&engine.encode(data));
        } else {
            let n = read_num(off)?;
            let end = off
                .checked_add(header_bytes)
                .and_then(|e| e.checked_add(n))
                .ok_or("bad size in appended data")?;
            let block = blob.get(off..end).ok_or("the appended data is truncated")?;
            out_blob.push_str(&engine.encode(block));
        }
    }
    let mut out = Vec::with_capacity(head.len() + out_blob.len() + 64);
    let mut last = 0;
    for (at, v) in &sites {
        out.extend_from_slice(&head.as_bytes()[last..at.start]);
        out.extend_from_slice(
            new_offset
                .get(v)
                .copied()
                .unwrap_or(0)
                .to_string()
                .as_bytes(),
        );
        last = at.end;
    }
    out.extend_from_slice(&head.as_bytes()[last..]);
    out.extend_from_slice(b"<AppendedData encoding=\"base64\">\n_");
    out.extend_from_slice(out_blob.as_bytes());
    out.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    Ok(Some(out))
}

/// Refuse a file whose text VTK's XML parser (expat) does not read in the
/// encoding it declares: without a declaration, or declaring UTF-8, it
/// must be UTF-8; declaring US-ASCII, every byte below 0x80; ISO-8859-1
/// takes any byte. expat knows no other name, and VTK reads nothing of a
/// file that declares one ("UTF8", "latin1", "ascii", "windows-1252":
/// each tried with VTK 9.7.2, session 9; psi-render had read them), nor
/// of an 8-bit file declared UTF-16, which psi-render does not read either.
fn check_utf8(xml: &[u8]) -> Result<(), String> {
    let text = xml.strip_prefix(b"\xEF\xBB\xBF").unwrap_or(xml);
    let declaration = text
        .strip_prefix(b"<?xml")
        .and_then(|rest| find(rest, b"?>").map(|end| &rest[..end]));
    let encoding = declaration.and_then(|d| {
        let d = String::from_utf8_lossy(d).into_owned();
        let at = d.find("encoding")?;
        let rest = d[at + "encoding".len()..].trim_start_matches([' ', '\t', '\r', '\n']);
        let rest = rest
            .strip_prefix('=')?
            .trim_start_matches([' ', '\t', '\r', '\n']);
        let quote = rest.chars().next().filter(|q| matches!(q, '"' | '\''))?;
        let value = &rest[1..];
        Some(value[..value.find(quote)?].to_ascii_lowercase())
    });
    match encoding.as_deref() {
        None | Some("utf-8") => match std::str::from_utf8(xml) {
            Ok(_) => Ok(()),
            Err(e) => Err(format!(
                "the file is not UTF-8 text (byte {} is not), as VTK's XML files are",
                e.valid_up_to()
            )),
        },
        Some("us-ascii") => match xml.iter().position(|&b| b >= 0x80) {
            None => Ok(()),
            Some(at) => Err(format!(
                "byte {at} (0x{:02x}) is not US-ASCII, which the file declares; VTK's XML \
                 parser (expat) refuses it",
                xml[at]
            )),
        },
        Some("iso-8859-1") => Ok(()),
        Some(utf16) if utf16.starts_with("utf-16") => Err(format!(
            "the file declares the encoding \"{utf16}\", which psi-render does not read \
             (save it as UTF-8)"
        )),
        Some(other) => Err(format!(
            "the file declares the encoding \"{other}\", which VTK's XML parser (expat) \
             does not know (it knows UTF-8, US-ASCII, ISO-8859-1 and UTF-16); VTK reads \
             nothing of such a file"
        )),
    }
}

fn find(hay: &[u8], needle: &[u8]) -> Option<usize> {
    memchr::memmem::find(hay, needle)
}

fn rfind(hay: &[u8], needle: &[u8]) -> Option<usize> {
    memchr::memmem::rfind(hay, needle)
}

/// How [`write`](fn@write) encodes a mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Encoding {
    /// XML `.vtu`, inline base64 binary.
    Binary,
    /// XML `.vtu`, inline base64 binary, zlib-compressed.
    Zlib,
    /// Legacy `.vtk`, ASCII.
    LegacyAscii,
    /// Legacy `.vtk`, binary (big-endian).
    LegacyBinary,
}

/// Write a mesh with vtkio (atomically).
pub fn write(mesh: &TetMesh, path: &Path, encoding: Encoding) -> Result<(), Error> {
    let legacy = matches!(encoding, Encoding::LegacyAscii | Encoding::LegacyBinary);
    let nc = mesh.tets.len();
    let cells = if legacy {
        let mut vertices = Vec::with_capacity(nc * 5);
        for t in &mesh.tets {
            vertices.push(4);
            vertices.extend_from_slice(t);
        }
        VertexNumbers::Legacy {
            num_cells: nc as u32,
            vertices,
        }
    } else {
        VertexNumbers::XML {
            connectivity: mesh.tets.iter().flatten().map(|&v| u64::from(v)).collect(),
            offsets: (1..=nc as u64).map(|i| 4 * i).collect(),
        }
    };
    let piece = UnstructuredGridPiece {
        points: IOBuffer::F64(mesh.points.iter().flatten().copied().collect()),
        cells: Cells {
            cell_verts: cells,
            types: vec![CellType::Tetra; nc],
        },
        data: vtkio::model::Attributes {
            point: vec![Attribute::DataArray(DataArray {
                name: mesh.scalar_name.clone(),
                elem: ElementType::Scalars {
                    num_comp: 1,
                    lookup_table: None,
                },
                data: IOBuffer::F64(mesh.scalars.clone()),
            })],
            cell: vec![],
        },
    };
    let vtk = Vtk {
        version: if legacy {
            Version::new_legacy(4, 2)
        } else {
            Version::new_xml(1, 0)
        },
        byte_order: if legacy {
            ByteOrder::BigEndian
        } else {
            ByteOrder::LittleEndian
        },
        title: String::from("psi-render generated mesh"),
        file_path: None,
        data: DataSet::inline(piece),
    };
    let bytes: Vec<u8> = match encoding {
        Encoding::LegacyAscii => {
            let mut s = String::new();
            vtk.write_legacy_ascii(&mut s)
                .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
            s.into_bytes()
        }
        Encoding::LegacyBinary => {
            let mut b = Vec::new();
            vtk.write_legacy(&mut b)
                .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
            b
        }
        Encoding::Binary | Encoding::Zlib => {
            let (comp, level) = if encoding == Encoding::Zlib {
                (vtkio::xml::Compressor::ZLib, 6)
            } else {
                (vtkio::xml::Compressor::None, 0)
            };
            let file = vtk
                .try_into_xml_format(comp, level)
                .map_err(|e| Error::io(path, std::io::Error::other(e.to_string())))?;
            let text = file.to_string();
            text.into_bytes()
        }
    };
    psi_lookup::format::write_atomically(path, |w| std::io::Write::write_all(w, &bytes))
        .map_err(|e| Error::io(path, e))
}

#[cfg(test)]
mod tests {
    /// The names VTK 9.7.2 gave arrays of these names in a legacy file
    /// (session 25, `GetName()` of each).
    #[test]
    fn legacy_names_decode_as_vtk_decodes_them() {
        for (name, vtk) in [
            ("density", &b"density"[..]),
            ("my%20density", b"my density"),
            ("density%zz", b"density"),
            ("density%", b"density"),
            ("density%4", b"density4"),
            ("density%g1", b"density"),
            ("density%1g", b"density\x01"),
            ("dens%zzity", b"dens"),
            ("dens%7", b"dens7"),
            ("density%00", b"density"),
            ("%64ensity", b"density"),
            ("density%2", b"density2"),
            ("de%6Esity", b"density"),
            ("density%%", b"density"),
            ("density%%41", b"density"),
            ("density%0A", b"density\n"),
        ] {
            assert_eq!(
                super::decode_legacy_name(name.as_bytes()).as_deref(),
                Some(vtk),
                "{name}"
            );
        }
        for name in ["%", "a%", "%4", "%%"] {
            assert_eq!(super::decode_legacy_name(name.as_bytes()), None, "{name}");
        }
    }

    /// Found by fuzzing (target `vtu`): a raw appended block whose size is
    /// near 2⁶⁴ made `off + header_bytes + n` overflow (a panic in debug
    /// builds, a wrapped range in release ones).
    #[test]
    fn raw_appended_sizes_that_overflow_are_refused() {
        let bytes = include_bytes!("../../../fuzz/regressions/vtu/overflow-appended-size-ff64afa1");
        let err = super::raw_appended_to_base64(bytes).unwrap_err();
        assert!(err.contains("bad size"), "{err}");
        assert!(super::from_bytes(bytes, false, "density").is_err());
    }

    /// Found by fuzzing (target `vtu`): a zlib block header claiming
    /// 2⁶⁴ − 1 bytes, which vtkio would allocate up front.
    #[test]
    fn compressed_headers_claiming_too_much_are_refused() {
        let bytes = include_bytes!("../../../fuzz/regressions/vtu/oom-compressed-header-c13a7e2d");
        let err = compressed_arrays_error(bytes);
        assert!(err.contains("claims"), "{err}");
    }

    /// Found by AFL++ (session 6, target `vtu`): `type="Float</CellData>64"`
    /// ended the Points array's tag for a byte search but not for vtkio's
    /// XML reader, so its forged block header went unchecked and vtkio
    /// asked for 2.8·10¹⁴ bytes.
    #[test]
    fn a_greater_than_sign_in_an_attribute_does_not_hide_an_array() {
        let bytes =
            include_bytes!("../../../fuzz/regressions/vtu/afl-oom-gt-in-attribute-92d16e94");
        // Its `enco="raw"` was read as raw appended data then; now such
        // data are not raw (VTK reads them as base64 and fails), and the
        // raw bytes are refused as not UTF-8. With `encoding="raw"` the
        // forged header must still be found.
        let at = bytes
            .windows(10)
            .position(|w| w == b"enco=\"raw\"")
            .unwrap();
        let bytes = [&bytes[..at], b"encoding", &bytes[at + 4..]].concat();
        let err = compressed_arrays_error(&bytes);
        assert!(err.contains("claims"), "{err}");
        let err = super::from_bytes(
            include_bytes!("../../../fuzz/regressions/vtu/afl-oom-gt-in-attribute-92d16e94"),
            false,
            "density",
        )
        .unwrap_err();
        assert!(err.to_string().contains("not UTF-8"), "{err}");
    }

    /// Why the compressed-array checks refuse a `.vtu` (after the raw
    /// appended data is re-encoded, as the reader does).
    fn compressed_arrays_error(bytes: &[u8]) -> String {
        let converted = super::raw_appended_to_base64(bytes).unwrap();
        let data = converted.as_deref().unwrap_or(bytes);
        super::vtu_arrays::check_compressed_arrays(data).unwrap_err()
    }

    /// Every way of writing a data array that vtkio reads as the plain one
    /// (first half: the disguised honest file gives the same mesh) is
    /// checked as the plain one (second half: the disguised file with a
    /// forged block header is refused before vtkio allocates for it).
    #[test]
    fn compressed_headers_are_read_as_vtkio_reads_them() {
        use base64::Engine as _;
        let honest = include_str!("../tests/data/vtk-binary-zlib.vtu");
        // density's header: 1 block of 32,768 bytes, the last (only) one
        // 320, compressed to 308.
        let header = "AQAAAACAAABAAQAANAEAAA==";
        let words = |w: [u32; 4]| -> Vec<u8> { w.iter().flat_map(|v| v.to_le_bytes()).collect() };
        assert_eq!(
            base64::engine::general_purpose::STANDARD.encode(words([1, 32768, 320, 308])),
            header
        );
        // The same array claiming 1 GiB.
        let forged =
            base64::engine::general_purpose::STANDARD.encode(words([1, 32768, 1 << 30, 308]));
        let tag = r#"<DataArray type="Float64" Name="density" format="binary""#;
        type Disguise = fn(&str, &str) -> String;
        let disguises: [(&str, Disguise); 8] = [
            ("plain", |f, _| f.to_string()),
            ("single quotes", |f, _| {
                f.replacen(r#"format="binary""#, "format='binary'", 1)
            }),
            ("a character reference", |f, _| {
                f.replacen(r#"format="binary""#, r#"format="&#98;inary""#, 1)
            }),
            ("a CDATA section", |f, h| {
                f.replacen(h, &format!("<![CDATA[{h}]]>"), 1)
            }),
            ("a comment inside the text", |f, h| {
                f.replacen(h, &format!("{}<!-- -->{}", &h[..7], &h[7..]), 1)
            }),
            ("a namespace prefix", |f, _| {
                f.replacen("<DataArray", "<v:DataArray", 1).replacen(
                    "</DataArray>",
                    "</v:DataArray>",
                    1,
                )
            }),
            ("'>' in an attribute", |f, _| {
                f.replacen(r#"Name="density""#, r#"Name="density" note="a>b""#, 1)
            }),
            // "AA==" as "AP==": the same byte, with the 4 bits a strict
            // decoder refuses and vtkio's ignores.
            ("non-zero trailing bits", |f, h| {
                let trailing = format!("{}P==", &h[..h.len() - 3]);
                f.replacen(h, &trailing, 1)
            }),
        ];
        let plain = super::from_bytes(honest.as_bytes(), false, "density").unwrap();
        assert!(honest.contains(tag) && honest.contains(header));
        for (what, disguise) in disguises {
            let read = super::from_bytes(disguise(honest, header).as_bytes(), false, "density");
            // VTK reads a CDATA section or a comment inside the data as the
            // bytes they are, a prefixed name as written, and an inline
            // array's data from the first '>', and refuses the file
            // (findings 87, 88 and 90); so does psi-render now.
            if matches!(
                what,
                "a CDATA section"
                    | "a comment inside the text"
                    | "a namespace prefix"
                    | "'>' in an attribute"
            ) {
                let err = read.expect_err(what).to_string();
                assert!(
                    err.contains("inside its data")
                        || err.contains("namespace prefix")
                        || err.contains("has '>' in an attribute value"),
                    "{what}: {err}"
                );
            } else {
                let mesh = read.unwrap_or_else(|e| panic!("{what}: {e}"));
                assert_eq!(mesh.scalars, plain.scalars, "{what}");
            }
            let lying = disguise(&honest.replacen(header, &forged, 1), &forged);
            let err = super::vtu_arrays::check_compressed_arrays(lying.as_bytes()).expect_err(what);
            assert!(
                err.contains("claims 1 blocks of 32768 bytes (last 1073741824)"),
                "{what}: {err}"
            );
        }
    }

    /// The field-data skip on VTK-written files, ASCII and binary: it
    /// removes exactly the FIELD block, and on every cut of them it neither
    /// panics nor turns a file cut before POINTS into a mesh.
    fn vtkio_copy(file: &[u8]) -> Vec<u8> {
        let edits = super::legacy_layout::walk(file, "density").1;
        super::legacy_layout::spliced(file, &edits)
    }

    #[test]
    fn field_data_is_skipped_exactly_and_cuts_still_fail() {
        for (file, binary) in [
            (
                &include_bytes!("../../../fuzz/corpus/vtk/seed-field-data-ascii.vtk")[..],
                false,
            ),
            (
                &include_bytes!("../../../fuzz/corpus/vtk/seed-field-data-binary.vtk")[..],
                true,
            ),
        ] {
            let stripped = vtkio_copy(file);
            let field = super::find(file, b"FIELD").unwrap();
            let points = super::find(file, b"POINTS").unwrap();
            assert_eq!(&stripped[..field], &file[..field]);
            assert_eq!(&stripped[field..], &file[points..], "binary: {binary}");
            for n in 0..file.len() {
                let cut = &file[..n];
                let _ = vtkio_copy(cut);
                if n < points {
                    assert!(
                        super::from_bytes(cut, true, "density").is_err(),
                        "cut at {n}"
                    );
                }
            }
        }
    }
}
