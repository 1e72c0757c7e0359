//! What the mesh readers accept and refuse, on files VTK 9.7.2 wrote
//! (fuzz/make_seeds.py; committed as fuzz seeds, since source coverage
//! showed that no earlier seed reached these paths).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use psi_render::mesh::{self, TetMesh};
use std::path::{Path, PathBuf};

fn seed(target: &str, name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus")
        .join(target)
        .join(format!("seed-{name}"))
}

/// A regression case: fuzz/regressions/<target>/<name>.
fn regression(target: &str, name: &str) -> Vec<u8> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/regressions")
        .join(target)
        .join(name);
    std::fs::read(path).unwrap()
}

/// `bytes`, read as VTK XML with the point scalar `scalar`, are the mesh
/// `reference`: points, tetrahedra and scalars.
fn assert_reads_as(bytes: &[u8], scalar: &str, reference: &TetMesh, what: &str) {
    let m = mesh::from_bytes(bytes, false, scalar).unwrap_or_else(|e| panic!("{what}: {e}"));
    assert_eq!(m.points, reference.points, "{what}");
    assert_eq!(m.tets, reference.tets, "{what}");
    assert_eq!(m.scalars, reference.scalars, "{what}");
}

/// The `.vtu` regression file `name` is refused (scalar `density`) with a
/// message that says `says`.
fn assert_refused_saying(name: &str, says: &str) {
    let err = mesh::from_bytes(&regression("vtu", name), false, "density").unwrap_err();
    assert!(err.to_string().contains(says), "{name}: {err}");
}

fn load(target: &str, name: &str) -> Result<TetMesh, psi_render::Error> {
    let bytes = std::fs::read(seed(target, name)).unwrap();
    mesh::from_bytes(&bytes, target == "vtk", "density")
}

#[test]
fn vtk_files_that_are_not_point_data_tetrahedra_are_refused_with_what_they_hold() {
    let refused = |target: &str, name: &str, needle: &str| {
        let err = load(target, name).unwrap_err();
        assert!(err.to_string().contains(needle), "{name}: {err}");
    };
    for (kind, needle) in [
        ("image", "image data (vtkImageData)"),
        ("structured", "a structured grid"),
        ("rectilinear", "a rectilinear grid"),
        ("poly", "polygonal data"),
    ] {
        for enc in ["ascii", "binary"] {
            refused("vtk", &format!("{kind}-{enc}.vtk"), needle);
        }
        let ext = match kind {
            "image" => "vti",
            "structured" => "vts",
            "rectilinear" => "vtr",
            _ => "vtp",
        };
        let encodings: &[&str] = if kind == "poly" {
            &["ascii", "binary"]
        } else {
            &["ascii", "binary", "zlib"]
        };
        for enc in encodings {
            refused("vtu", &format!("{kind}-{enc}.{ext}"), needle);
        }
    }
    // Except that VTK's compressed poly data has empty arrays (no lines, no
    // strips), which vtkio cannot read: refused before vtkio aborts on them.
    refused("vtu", "poly-zlib.vtp", "an empty compressed data array");
    for enc in ["ascii", "binary"] {
        let name = format!("cell-scalar-{enc}.vtk");
        refused("vtk", &name, "\"density\" is cell data");
        refused(
            "vtk",
            &format!("other-name-{enc}.vtk"),
            "the file has: pressure",
        );
    }
    for enc in ["ascii", "binary", "zlib"] {
        let name = format!("cell-scalar-{enc}.vtu");
        refused("vtu", &name, "\"density\" is cell data");
        refused(
            "vtu",
            &format!("other-name-{enc}.vtu"),
            "the file has: pressure",
        );
        refused("vtu", &format!("field-{enc}.vtu"), "no point data");
    }
    refused(
        "vtu",
        "parallel.pvtu",
        "parallel (.pvtu) files are not supported",
    );
    // "density" only as the data set's field data, not point data.
    for enc in ["ascii", "binary"] {
        refused("vtk", &format!("field-{enc}.vtk"), "no point data");
    }
}

#[test]
fn every_layout_vtk_writes_loads_the_same_mesh() {
    let want_scalars: Vec<f64> = (1..=8).map(|i| f64::from(0.1f32 * i as f32)).collect();
    let reference = load("vtu", "two-arrays-ascii.vtu").unwrap();
    assert_eq!((reference.points.len(), reference.tets.len()), (8, 5));
    assert_eq!(reference.scalars, want_scalars);
    let mut names: Vec<(&str, String)> = ["ascii", "binary"]
        .iter()
        .chain(&["v42-ascii", "v42-binary"])
        .map(|l| ("vtk", format!("two-arrays-{l}.vtk")))
        .collect();
    // Field data of the data set itself (a time value, an array with
    // METADATA), which vtkio cannot parse where VTK writes it: skipped.
    for name in [
        "field-data-ascii",
        "field-data-binary",
        "field-data-strings-ascii",
    ] {
        names.push(("vtk", format!("{name}.vtk")));
    }
    for layout in [
        "binary",
        "zlib",
        "uint64-header-zlib",
        "int64-ids-binary",
        "bigendian-binary",
        "bigendian-zlib",
        "lz4",
        "appended-raw",
        "appended-base64-zlib",
        "appended-raw-uint64-zlib",
        // In 32-byte blocks, which most arrays fill exactly: VTK then
        // writes a last-block size of 0, meaning a full block, which vtkio
        // 0.7 alone read as one block short (session 7).
        "full-blocks-zlib",
        "full-blocks-lz4",
        "full-blocks-uint64-header-zlib",
        "full-blocks-bigendian-lz4",
        "full-blocks-appended-raw-zlib",
        "full-blocks-appended-base64-lz4",
    ] {
        names.push(("vtu", format!("two-arrays-{layout}.vtu")));
    }
    for (target, name) in &names {
        let m = load(target, name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.points, reference.points, "{name}");
        assert_eq!(m.tets, reference.tets, "{name}");
        assert_eq!(m.scalars, want_scalars, "{name}");
    }
    // LZMA is not compiled into vtkio here: a clear refusal.
    let err = load("vtu", "two-arrays-lzma.vtu").unwrap_err();
    assert!(
        err.to_string()
            .contains("its arrays are LZMA-compressed, which psi-render's VTK XML reader"),
        "{err}"
    );
}

#[test]
fn cells_arrays_other_than_the_three_are_ignored_as_vtk_ignores_them() {
    // VTK 9.7 writes a polyhedron with four more Cells arrays, VTK before
    // 9.4 with two ("faces", "faceoffsets"); vtkio 0.7 refused any of them
    // with "Cells data arrays must contain three DataArrays named
    // connectivity, offsets and types", false of such a file (finding 48,
    // session 11). Now the polyhedron is refused by its type, in every
    // encoding, as the legacy reader refuses it.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    for name in [
        "vtk-polyhedron-ascii.vtu",
        "vtk-polyhedron-binary-zlib.vtu",
        "vtk-polyhedron-appended-raw.vtu",
        "vtk-polyhedron.vtk",
    ] {
        let bytes = std::fs::read(dir.join(name)).unwrap();
        let err = mesh::from_bytes(&bytes, name.ends_with(".vtk"), "density").unwrap_err();
        assert!(
            err.to_string()
                .contains("cell 1 is a Polyhedron (VTK cell type 42)"),
            "{name}: {err}"
        );
    }
    // A mesh of tetrahedra with such arrays (or any other: VTK reads the
    // three by name and ignores the rest) reads as VTK reads it, whatever
    // the arrays' format, empty or not, and so does one with other elements
    // in its Cells (VTK 9.7.2 read the seven files of session 17 so).
    let reference = load("vtu", "two-arrays-ascii.vtu").unwrap();
    let extras = [
        r#"<DataArray type="Int64" Name="faces" format="ascii">1 3 0 1 2</DataArray>"#,
        r#"<DataArray type="Int64" Name="faceoffsets" format="ascii"/>"#,
        r#"<DataArray type="String" Name="note" format="ascii">104 105 0</DataArray>"#,
        r#"<DataArray type="Float32" format="binary">AAAAAA==</DataArray>"#,
        r#"<Array type="Int32" Name="tags" format="ascii">1</Array>"#,
        // Elements that are not arrays, with all they hold (session 17: a
        // fuzzed file's copy of the piece's PointData, which vtkio refused
        // with "unknown field `PointData`, expected `DataArray`").
        r#"<PointData><DataArray type="Float32" Name="density" format="ascii">1 2 3</DataArray></PointData>"#,
        r#"<Points><DataArray type="Float64" NumberOfComponents="3" format="ascii">0 0 0</DataArray></Points>"#,
        r#"<Foo a="1">text <b>x</b></Foo>"#,
        r#"<Foo/>"#,
    ];
    for (stem, target) in [
        ("two-arrays-ascii.vtu", "vtu"),
        ("two-arrays-zlib.vtu", "vtu"),
        ("two-arrays-appended-raw.vtu", "vtu"),
    ] {
        let text = std::fs::read(seed(target, stem)).unwrap();
        let at = text.windows(7).position(|w| w == b"<Cells>").unwrap() + 7;
        for extra in extras {
            for (i, place) in [at, text.windows(8).position(|w| w == b"</Cells>").unwrap()]
                .into_iter()
                .enumerate()
            {
                let file = [&text[..place], extra.as_bytes(), &text[place..]].concat();
                assert_reads_as(
                    &file,
                    "density",
                    &reference,
                    &format!("{stem}, {extra} at {i}"),
                );
            }
        }
    }
}

#[test]
fn arrays_holding_more_values_than_their_piece_declares_read_as_vtk_reads_them() {
    // VTK wrote each with a sixth point (or a third cell), and its piece
    // then declares five points (or two cells): VTK 9.7.2 reads the values
    // the piece wants of every array and ignores the rest; psi-render
    // refused all 18 (vtkio: "DataArraySizeMismatch", point data dropped;
    // finding 52, session 12). Every array is read, the scalar and the
    // other point array alike.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let read = |bytes: &[u8], scalar: &str| mesh::from_bytes(bytes, false, scalar);
    let plain = std::fs::read(dir.join("vtk-more-plain.vtu")).unwrap();
    let mut checked = 0;
    for scalar in ["density", "pressure"] {
        let reference = read(&plain, scalar).unwrap();
        assert_eq!((reference.points.len(), reference.tets.len()), (5, 2));
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            let Some(what) = ["points", "cells"]
                .into_iter()
                .find(|w| name.starts_with(&format!("vtk-more-{w}-")))
            else {
                continue;
            };
            let bytes = std::fs::read(&path).unwrap();
            assert_reads_as(&bytes, scalar, &reference, &format!("{name}, {scalar}"));
            // Declaring more than the arrays hold is refused, as VTK
            // refuses it ("The data array in the element may be too short").
            let (held, more) = match what {
                "points" => ("NumberOfPoints=\"5\"", "NumberOfPoints=\"7\""),
                _ => ("NumberOfCells=\"2\"", "NumberOfCells=\"4\""),
            };
            let at: Vec<usize> = (0..bytes.len())
                .filter(|&i| bytes[i..].starts_with(held.as_bytes()))
                .collect();
            assert_eq!(at.len(), 1, "{name}");
            let short = [
                &bytes[..at[0]],
                more.as_bytes(),
                &bytes[at[0] + held.len()..],
            ]
            .concat();
            assert!(read(&short, scalar).is_err(), "{name}: {more}");
            checked += 1;
        }
    }
    assert_eq!(checked, 36);
    // Inline binary text after an array's padding VTK does not read
    // either (a fuzzed character, session 12; vtkio: "Base64Decode").
    let binary = std::fs::read_to_string(dir.join("vtk-more-points-binary.vtu")).unwrap();
    let reference = read(&plain, "density").unwrap();
    let lines: Vec<&str> = binary.lines().collect();
    let padded: Vec<usize> = (0..lines.len())
        .filter(|&i| lines[i].ends_with('=') && !lines[i].contains('<'))
        .collect();
    assert_eq!(padded.len(), 5);
    for i in padded {
        let mut edited = lines.clone();
        let junk = format!("{}Q", lines[i]);
        edited[i] = &junk;
        let file = edited.join("\n");
        assert_reads_as(file.as_bytes(), "density", &reference, lines[i].trim());
    }
}

#[test]
fn ranges_vtkio_cannot_read_as_numbers_are_ignored_as_vtk_ignores_them() {
    // vtkio parses a data array's RangeMin and RangeMax and refused the
    // file ("invalid float literal") where VTK, which does not read them,
    // read it: a fuzzed RangeMax="1.2097062/10379548" (session 12).
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let plain = std::fs::read_to_string(dir.join("vtk-more-plain.vtu")).unwrap();
    let reference = mesh::from_bytes(plain.as_bytes(), false, "density").unwrap();
    for (attr, value) in [
        ("RangeMax=\"0.5\"", "RangeMax=\"1.2/3\""),
        ("RangeMin=\"0.5\"", "RangeMin=\"low\""),
        ("RangeMax=\"1.5\"", "RangeMax=\" 1.5\""),
    ] {
        assert_eq!(plain.matches(attr).count(), 1, "{attr}");
        let file = plain.replace(attr, value);
        assert_reads_as(file.as_bytes(), "density", &reference, value);
    }
}

#[test]
fn compressed_blocks_past_the_values_vtk_reads_are_not_checked_as_vtk_does_not_read_them() {
    // Six points declared as five, zlib-compressed in blocks of 8 bytes:
    // Points in 9 blocks, of which VTK 9.7.2 decompresses the 8 that hold
    // its 60 bytes. A corrupt 9th block: VTK reads the file, and so does
    // psi-render (it refused it, saying VTK does too); a corrupt 8th: both
    // refuse it (session 13).
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let plain = std::fs::read(dir.join("vtk-more-plain.vtu")).unwrap();
    let reference = mesh::from_bytes(&plain, false, "density").unwrap();
    for name in ["binary", "appended"] {
        let file = |suffix: &str| {
            let name = format!("vtk-blocks-more-points-{name}{suffix}.vtu");
            (std::fs::read(dir.join(&name)).unwrap(), name)
        };
        for suffix in ["", "-corrupt-unread"] {
            let (bytes, name) = file(suffix);
            assert_reads_as(&bytes, "density", &reference, &name);
        }
        let (bytes, name) = file("-corrupt-read");
        let e = mesh::from_bytes(&bytes, false, "density")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains(
                "the zlib-compressed data of array \"Points\" are corrupt (block 8 of 9: not a \
                 valid zlib stream, or its checksum fails); VTK refuses such files too"
            ),
            "{name}: {e}"
        );
    }
}

#[test]
fn arrays_with_an_offset_are_read_from_the_appended_data_whatever_their_format() {
    // VTK 9.7.2 reads an array with an offset from the appended data, its
    // format unread; psi-render refused each of these, three saying VTK
    // refuses the file (finding 57, session 13; a fuzzed `binary` array
    // with no text and an offset).
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    for name in ["vtk-appended-raw.vtu", "vtk-appended-base64.vtu"] {
        let plain = std::fs::read(dir.join(name)).unwrap();
        let reference = mesh::from_bytes(&plain, false, "density").unwrap();
        let text = String::from_utf8_lossy(&plain);
        let tag = text
            .find("<DataArray type=\"Float64\" Name=\"density\"")
            .unwrap();
        let at = tag + text[tag..].find(" format=\"appended\"").unwrap();
        let end = at + " format=\"appended\"".len();
        for format in [
            " format=\"binary\"",
            " format=\"ascii\"",
            " format=\"x\"",
            " format=\"\"",
            "",
        ] {
            let file = [&plain[..at], format.as_bytes(), &plain[end..]].concat();
            assert_reads_as(&file, "density", &reference, &format!("{name}, {format:?}"));
        }
    }
    // Without an offset, inline: base64 where the format is `binary`, ASCII
    // numbers for any other format.
    let plain = std::fs::read(dir.join("vtk-ascii.vtu")).unwrap();
    let reference = mesh::from_bytes(&plain, false, "density").unwrap();
    let text = String::from_utf8_lossy(&plain);
    let tag = text
        .find("<DataArray type=\"Float64\" Name=\"density\"")
        .unwrap();
    let at = tag + text[tag..].find(" format=\"ascii\"").unwrap();
    let end = at + " format=\"ascii\"".len();
    for format in [" format=\"x\"", " format=\"\"", " format=\"Binary\"", ""] {
        let file = [&plain[..at], format.as_bytes(), &plain[end..]].concat();
        assert_reads_as(
            &file,
            "density",
            &reference,
            &format!("vtk-ascii.vtu, {format:?}"),
        );
    }
    let fuzzed = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fuzz/corpus/vtu/676153265bb78667d7413a3a2d3a049d0d311910");
    // Its `pressure` (format="binary", no text, offset="72") holds what
    // VTK reads from the appended data there: the values of `density`.
    let fuzzed = std::fs::read(fuzzed).unwrap();
    let density = mesh::from_bytes(&fuzzed, false, "density").unwrap();
    let pressure = mesh::from_bytes(&fuzzed, false, "pressure").unwrap();
    assert_eq!(pressure.scalars, density.scalars);
    assert_eq!(density.scalars.len(), 8);
}

#[test]
fn version_attributes_vtkio_cannot_read_are_ignored_as_vtk_ignores_them() {
    // vtkio wants `major.minor` and refused a fuzzed version="2147483648"
    // ("need a major and minor version numbers"); VTK 9.7.2 reads the file
    // whatever the version says, and reads the same mesh (session 13).
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    for name in [
        "vtk-more-plain.vtu",
        "vtk-binary-zlib.vtu",
        "vtk-appended-raw.vtu",
    ] {
        let plain = std::fs::read(dir.join(name)).unwrap();
        let reference = mesh::from_bytes(&plain, false, "density").unwrap();
        let text = String::from_utf8_lossy(&plain);
        let root = text.find("<VTKFile").unwrap();
        let at = root + text[root..].find(" version=\"").unwrap() + " version=\"".len();
        let end = at + text[at..].find('"').unwrap();
        for version in [
            "2147483648",
            "1",
            "x",
            "",
            "-1.0",
            "1.x",
            ".5",
            "1,0",
            "4294967296.0",
            "99.0",
            "0.1",
        ] {
            let mut file = plain[..at].to_vec();
            file.extend_from_slice(version.as_bytes());
            file.extend_from_slice(&plain[end..]);
            let what = format!("{name}, version=\"{version}\"");
            assert_reads_as(&file, "density", &reference, &what);
        }
        // No version at all (vtkio: "missing field `@version`").
        let mut file = plain[..at - " version=\"".len()].to_vec();
        file.extend_from_slice(&plain[end + 1..]);
        assert_reads_as(
            &file,
            "density",
            &reference,
            &format!("{name} without a version"),
        );
    }
}

#[test]
fn a_scalar_written_as_an_array_element_is_refused_for_what_it_is() {
    // VTK reads a numeric <Array> as a data array; vtkio 0.7 skips it, and
    // psi-render said the file had no point data (session 12).
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let plain = std::fs::read_to_string(dir.join("vtk-more-plain.vtu")).unwrap();
    let start = plain
        .find("<DataArray type=\"Float32\" Name=\"density\"")
        .unwrap();
    let end = start + plain[start..].find("</DataArray>").unwrap();
    let file = format!(
        "{}<Array{}</Array>{}",
        &plain[..start],
        &plain[start + "<DataArray".len()..end],
        &plain[end + "</DataArray>".len()..]
    );
    let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
    assert!(
        err.to_string().contains(
            "the point array \"density\" is an <Array> element (of type Float32), which VTK \
             reads but psi-render's VTK XML reader (vtkio 0.7) does not"
        ),
        "{err}"
    );
    // The other arrays read as they are.
    mesh::from_bytes(file.as_bytes(), false, "pressure").unwrap();
    // Points written so, which VTK 9.7.2 reads (a fuzzed file, session 20;
    // vtkio: "missing field `DataArray`").
    assert_refused_saying(
        "vtkreads-points-as-array-element-8f32e344.vtu",
        "the points are an <Array> element, which VTK reads but psi-render's VTK XML reader \
         (vtkio 0.7) does not; write them as a <DataArray>",
    );
}

#[test]
fn a_field_that_claims_more_arrays_than_the_file_holds_is_refused() {
    // Session 27 (upstream draft vtk-28): a point-data FIELD of 2 arrays
    // whose file ends after the first, `density` (0.1 to 0.4). VTK 9.7.2
    // reads the missing array's header into the previous one's variables,
    // its values as nothing, and replaces `density` with it: 4 zeros, with
    // only a warning ("Error reading binary data!").
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    let bytes = std::fs::read(dir.join("vtk-field-count-past-end-binary.vtk")).unwrap();
    let err = mesh::from_bytes(&bytes, true, "density").unwrap_err();
    assert!(
        err.to_string()
            .contains("the file ends inside a FIELD array header"),
        "{err}"
    );
    // With the count it holds, the file reads.
    let field = b"FIELD FieldData 2";
    let at = bytes.windows(field.len()).position(|w| w == field).unwrap();
    let mut one = bytes.clone();
    one[at + field.len() - 1] = b'1';
    let m = mesh::from_bytes(&one, true, "density").unwrap();
    let want: Vec<f64> = [0.1f32, 0.2, 0.3, 0.4].map(f64::from).to_vec();
    assert_eq!(m.scalars, want);
}

#[test]
fn legacy_files_vtkio_cannot_parse_say_whose_parser_stopped() {
    // Two fuzzed files (vtk_mutants, session 11) VTK 9.7.2 reads, whose
    // layout psi-render's own walk accepts, and where vtkio's parser stops
    // with a bare token name: the message says it is that parser's.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    // The first stopped in its last METADATA block, which ends the file in
    // a `\r` ("CrLf"): without its METADATA blocks vtkio reads it (session
    // 14), and it is refused, as any mesh is, for a degenerate tetrahedron.
    let bytes = std::fs::read(dir.join("fuzzed-vtkio-parse-error-crlf.vtk")).unwrap();
    let err = mesh::from_bytes(&bytes, true, "density").unwrap_err();
    assert!(
        err.to_string()
            .contains("cell 10 is a degenerate tetrahedron"),
        "{err}"
    );
    // The second's METADATA block, in the data set's field data, VTK
    // reads on past an empty component name, over a POINTS and a CELLS
    // line. Refused until session 27, saying vtkio stopped; since the
    // field data are cut where VTK ends them (the walk's), it reads as
    // VTK 9.7.2 reads it.
    let bytes = std::fs::read(dir.join("fuzzed-vtkio-parse-error-digit.vtk")).unwrap();
    let m = mesh::from_bytes(&bytes, true, "density").unwrap();
    assert_eq!((m.points.len(), m.tets.len()), (8, 5));
    let want: Vec<f64> = (1..=8).map(|i| f64::from(0.1f32 * i as f32)).collect();
    assert_eq!(m.scalars, want);
}

#[test]
fn the_second_piece_s_cells_refer_to_its_own_points() {
    // Piece 2 is piece 1 moved by +1 in x with densities +1.
    let m = load("vtu", "two-pieces-ascii.vtu").unwrap();
    assert_eq!((m.points.len(), m.tets.len()), (16, 10));
    for k in 0..8 {
        let (p, q) = (m.points[k], m.points[k + 8]);
        assert_eq!([q[0] - 1.0, q[1], q[2]], p, "point {k}");
        assert!(
            (m.scalars[k + 8] - m.scalars[k] - 1.0).abs() < 1e-6,
            "scalar {k}"
        );
    }
    for c in 0..5 {
        let shifted = m.tets[c].map(|v| v + 8);
        assert_eq!(m.tets[c + 5], shifted, "cell {c}");
    }
}

fn two_arrays_ascii() -> String {
    String::from_utf8(std::fs::read(seed("vtu", "two-arrays-ascii.vtu")).unwrap()).unwrap()
}

#[test]
fn a_data_array_vtkio_could_not_decode_refuses_the_file_as_vtk_does() {
    // vtkio 0.7 drops a data array it cannot decode and reads on; VTK
    // refuses the file ("Cannot read point data array"). So the file is
    // refused whichever array is the scalar, and the message names the
    // array, not its absence.
    let text = two_arrays_ascii();
    let corrupt = text.replacen("0.1 0.2 0.3", "0.1 zero.2 0.3", 1);
    for scalar in ["density", "pressure", "temperature"] {
        let err = mesh::from_bytes(corrupt.as_bytes(), false, scalar).unwrap_err();
        assert!(
            err.to_string().contains(
                "the point-data array \"density\" holds \"zero.2\", not a number VTK reads \
                 (VTK cannot read the file)"
            ),
            "{scalar}: {err}"
        );
    }
    assert!(mesh::from_bytes(text.as_bytes(), false, "density").is_ok());
    // An array the file does not declare is reported as absent.
    let err = mesh::from_bytes(text.as_bytes(), false, "temperature").unwrap_err();
    assert!(
        err.to_string()
            .contains("no point-data array named \"temperature\"; the file has: "),
        "{err}"
    );
}

#[test]
fn xml_that_is_not_utf8_is_refused_unless_it_declares_its_encoding() {
    let text = two_arrays_ascii();
    let mut latin1 = text
        .replacen(
            "<UnstructuredGrid>",
            "<UnstructuredGrid><!-- r\u{e9}sum\u{e9} -->",
            1,
        )
        .into_bytes();
    // U+00E9 as Latin-1: one byte, 0xE9, which is not UTF-8 on its own.
    let at = latin1.windows(2).position(|w| w == [0xC3, 0xA9]).unwrap();
    latin1.splice(at..at + 2, [0xE9]);
    let err = mesh::from_bytes(&latin1, false, "density").unwrap_err();
    assert!(err.to_string().contains("not UTF-8 text"), "{err}");
    let declared = [
        b"<?xml version=\"1.0\" encoding=\"ISO-8859-1\"?>".as_slice(),
        &latin1["<?xml version=\"1.0\"?>".len()..],
    ]
    .concat();
    assert!(mesh::from_bytes(&declared, false, "density").is_ok());
    let says_utf8 = [
        b"<?xml version='1.0' encoding='UTF-8'?>".as_slice(),
        &latin1["<?xml version=\"1.0\"?>".len()..],
    ]
    .concat();
    let err = mesh::from_bytes(&says_utf8, false, "density").unwrap_err();
    assert!(err.to_string().contains("not UTF-8 text"), "{err}");
    // The names expat knows, as VTK 9.7.2 read them (session 9): US-ASCII
    // files must be ASCII (a fuzzed one had 0xFF bytes), and VTK reads
    // nothing of a file declaring a name expat does not know.
    let declare = |encoding: &str, body: &[u8]| {
        [
            format!("<?xml version=\"1.0\" encoding=\"{encoding}\"?>").as_bytes(),
            &body["<?xml version=\"1.0\"?>".len()..],
        ]
        .concat()
    };
    let ascii = text.as_bytes();
    assert!(mesh::from_bytes(&declare("US-ASCII", ascii), false, "density").is_ok());
    let err = mesh::from_bytes(&declare("us-ascii", &latin1), false, "density").unwrap_err();
    assert!(err.to_string().contains("(0xe9) is not US-ASCII"), "{err}");
    for unknown in ["UTF8", "latin1", "ascii", "windows-1252"] {
        let err = mesh::from_bytes(&declare(unknown, ascii), false, "density").unwrap_err();
        assert!(
            err.to_string()
                .contains("which VTK's XML parser (expat) does not know"),
            "{unknown}: {err}"
        );
    }
}

#[test]
fn text_between_elements_is_ignored_as_vtk_ignores_it() {
    // Finding 70 (session 18): VTK 9.7.2 read a fuzzed `%` between two
    // `Cells` arrays, and text anywhere between elements; vtkio refused it
    // in most places ("unknown field `$text`", "duplicate field `$value`").
    let find = |hay: &[u8], needle: &str| {
        hay.windows(needle.len())
            .position(|w| w == needle.as_bytes())
            .unwrap_or_else(|| panic!("no {needle}"))
    };
    let insert =
        |file: &[u8], at: usize, stray: &str| [&file[..at], stray.as_bytes(), &file[at..]].concat();
    // (The raw seed's appended data are not UTF-8.)
    for name in ["two-arrays-ascii.vtu", "two-arrays-appended-raw.vtu"] {
        let file = std::fs::read(seed("vtu", name)).unwrap();
        let want = mesh::from_bytes(&file, false, "density").unwrap();
        for (at, stray) in [
            ("<Cells>", "%"),
            ("<Piece ", "x y"),
            ("</PointData>", "<![CDATA[z]]>"),
            ("</Points>", "&amp; 1 2 3"),
            ("</UnstructuredGrid>", "junk"),
            ("</VTKFile>", "after"),
            // An empty CDATA section (session 24: vtkio refused it in
            // `Cells`, "unknown field `$text`"; VTK read 3 of 3).
            ("<Cells>", "<![CDATA[]]>"),
            ("<Points>", "<![CDATA[]]>"),
        ] {
            let mut i = find(&file, at);
            if !at.starts_with("</") {
                i += find(&file[i..], ">") + 1; // after the start tag
            }
            let got = mesh::from_bytes(&insert(&file, i, stray), false, "density");
            let got = got.unwrap_or_else(|e| panic!("{name}, {stray:?} at {at}: {e}"));
            assert_eq!(got.points, want.points, "{name}, {stray:?} at {at}");
            assert_eq!(got.tets, want.tets, "{name}, {stray:?} at {at}");
            assert_eq!(got.scalars, want.scalars, "{name}, {stray:?} at {at}");
        }
        // Text VTK's parser refuses is refused all the same.
        let i = find(&file, "<Cells>") + "<Cells>".len();
        let err = mesh::from_bytes(&insert(&file, i, "&bogus;"), false, "density").unwrap_err();
        assert!(
            err.to_string().contains("undefined entity"),
            "{name}: {err}"
        );
    }
}

#[test]
fn an_xml_declaration_version_is_read_as_expat_reads_it() {
    // Finding 69 (session 18): expat takes any version of ASCII letters,
    // digits, `.`, `-` and `_`, and VTK 9.7.2 read three fuzzed files
    // declaring version 2, which psi-render refused; XML 1.0 wants `1.`
    // and digits. The 44 declarations of that session's probe read alike.
    let text = two_arrays_ascii();
    let body = &text["<?xml version=\"1.0\"?>".len()..];
    let with = |version: &str| format!("<?xml version=\"{version}\"?>{body}");
    let want = mesh::from_bytes(text.as_bytes(), false, "density").unwrap();
    for version in ["2", "2.0", "", "x", "1.x", "1.0-a_B"] {
        let got = mesh::from_bytes(with(version).as_bytes(), false, "density");
        let got = got.unwrap_or_else(|e| panic!("{version:?}: {e}"));
        assert_eq!(got.points, want.points, "{version:?}");
        assert_eq!(got.tets, want.tets, "{version:?}");
    }
    for version in ["1.0+", " 1.0", "1.0 ", "\u{e9}", "1,0"] {
        let err = mesh::from_bytes(with(version).as_bytes(), false, "density").unwrap_err();
        assert!(
            err.to_string().contains("a malformed XML declaration"),
            "{version:?}: {err}"
        );
    }
}

#[test]
fn meshes_psi_render_writes_load_when_their_arrays_fill_whole_blocks() {
    // vtkio's writer marks a full last block differently from VTK's: an
    // extra empty block with a last-block size of 0. 6·8³ = 3,072
    // tetrahedra have a connectivity of 3 × 32 KiB exactly (in 64-bit ids).
    let mesh = psi_render::generate::generate("marschner-lobb", 8).unwrap();
    assert_eq!(mesh.tets.len() * 4 * 8 % 32768, 0);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("full.vtu");
    mesh::write(&mesh, &path, mesh::Encoding::Zlib).unwrap();
    let back = mesh::read(&path, "density").unwrap();
    assert_eq!(back.tets, mesh.tets);
    assert_eq!(back.scalars, mesh.scalars);
}

#[test]
fn every_single_bit_flip_in_a_zlib_block_is_refused() {
    // vtkio reads a zlib block only as far as it expects and never reaches
    // the checksum: before session 7, 8 of these 924 flips loaded with
    // other densities, and 3 loaded unchanged. VTK refuses all of them.
    use base64::Engine as _;
    let b64 = base64::engine::general_purpose::STANDARD;
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vtk-binary-zlib.vtu");
    let text = String::from_utf8(std::fs::read(path).unwrap()).unwrap();
    let good = mesh::from_bytes(text.as_bytes(), false, "density").unwrap();
    // density's header (1 block of 320 bytes, 308 compressed) and data.
    let header = "AQAAAACAAABAAQAANAEAAA==";
    let start = text.find(header).unwrap() + header.len();
    let len = text[start..]
        .find(|c: char| c.is_ascii_whitespace())
        .unwrap();
    let block = b64.decode(&text[start..start + len]).unwrap();
    assert_eq!(block.len(), 308);
    let mut flips = 0;
    for i in 0..block.len() {
        for bit in [0, 3, 6] {
            let mut bad = block.clone();
            bad[i] ^= 1 << bit;
            let file = format!(
                "{}{}{}",
                &text[..start],
                b64.encode(&bad),
                &text[start + len..]
            );
            match mesh::from_bytes(file.as_bytes(), false, "density") {
                Ok(m) => panic!(
                    "byte {i} bit {bit}: loaded, densities {}",
                    if m.scalars == good.scalars {
                        "unchanged"
                    } else {
                        "changed"
                    }
                ),
                Err(e) => assert!(
                    e.to_string().contains("not a readable VTK file"),
                    "byte {i} bit {bit}: {e}"
                ),
            }
            flips += 1;
        }
    }
    assert_eq!(flips, 924);
}

#[test]
fn unsigned_char_scalars_read_the_same_in_every_encoding() {
    // VTK's legacy writer stores unsigned-char active scalars as
    // COLOR_SCALARS, floats c/255 in ASCII files and bytes in binary ones;
    // VTK reads both as the bytes. vtkio 0.7 kept the ASCII floats.
    let want: Vec<f64> = (0..8).map(|i| f64::from(30 * i + 7)).collect();
    every_encoding_reads("color-scalars", &want);
}

/// The encodings every seed of fuzz/make_seeds.py's grid variants is
/// written in: (target, encoding).
const ENCODINGS: [(&str, &str); 5] = [
    ("vtk", "ascii"),
    ("vtk", "binary"),
    ("vtu", "ascii"),
    ("vtu", "binary"),
    ("vtu", "zlib"),
];

/// The seeds `<stem>-{ascii,binary}.vtk` and `<stem>-{ascii,binary,zlib}.vtu`
/// (fuzz/make_seeds.py) all read with the scalars `want`.
fn every_encoding_reads(stem: &str, want: &[f64]) {
    for (target, encoding) in ENCODINGS {
        let name = format!("{stem}-{encoding}.{target}");
        let m = load(target, &name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.scalars, want, "{name}");
    }
}

#[test]
fn legacy_array_types_vtkio_has_no_name_for_are_read() {
    // VTK writes these (IDs, CT volumes, labels); vtkio 0.7's legacy
    // parser failed on them with "Parse error: Tag", wherever they were.
    let want: Vec<f64> = (0..8).map(|i| f64::from(65535 - 5000 * i)).collect();
    every_encoding_reads("wide-types", &want);
    let text =
        String::from_utf8(std::fs::read(seed("vtk", "two-arrays-ascii.vtk")).unwrap()).unwrap();
    assert!(text.contains("pressure 1 8 float"));
    // A variant array vtkio cannot read: named in the message.
    let file = text.replacen("pressure 1 8 float", "pressure 1 8 variant", 1);
    let err = mesh::from_bytes(file.as_bytes(), true, "density").unwrap_err();
    let want = "its array \"pressure\" has type variant, which the legacy VTK reader";
    assert!(err.to_string().contains(want), "{err}");
    // Other parse errors keep vtkio's message.
    let file = text.replacen("pressure 1 8 float", "pressure 1 8 quaternion", 1);
    let err = mesh::from_bytes(file.as_bytes(), true, "density").unwrap_err();
    assert!(!err.to_string().contains("has type"), "{err}");
}

#[test]
fn legacy_points_of_every_integer_type_are_read_as_vtk_reads_them() {
    // VTK's legacy writer writes a vtkPoints of an integer type with its
    // type (`POINTS 5 short`; make_vtk_meshes.py integer_points). vtkio 0.7
    // reads points only as float or double: all 24 were refused until
    // session 28 (finding 104).
    let types = [
        ("char", true),
        ("signed_char", true),
        ("unsigned_char", false),
        ("short", true),
        ("unsigned_short", false),
        ("int", true),
        ("unsigned_int", false),
        ("long", true),
        ("unsigned_long", false),
        ("vtkIdType", true),
        ("vtktypeint64", true),
        ("vtktypeuint64", false),
    ];
    for (ty, signed) in types {
        for encoding in ["ascii-5.1", "binary-4.2"] {
            let name = format!("vtk-points-{ty}-{encoding}.vtk");
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/data")
                .join(&name);
            let bytes = std::fs::read(path).unwrap();
            let text = String::from_utf8_lossy(&bytes);
            assert!(text.contains(&format!("POINTS 5 {ty}\n")), "{name}");
            let m =
                mesh::from_bytes(&bytes, true, "density").unwrap_or_else(|e| panic!("{name}: {e}"));
            let low = if signed { -100.0 } else { 0.0 };
            let want = [
                [low, 0.0, 0.0],
                [120.0, 0.0, 0.0],
                [0.0, 120.0, 0.0],
                [0.0, 0.0, 120.0],
                [120.0, 120.0, 120.0],
            ];
            assert_eq!(m.points, want, "{name}");
            assert_eq!(m.tets, [[0, 1, 2, 3], [1, 2, 3, 4]], "{name}");
            assert_eq!(m.scalars, [0.0, 0.25, 0.5, 0.75, 1.0], "{name}");
        }
    }
}

#[test]
fn points_1e300_and_1e_300_across_are_read_and_refused_only_for_rendering() {
    // VTK writes and reads them (make_vtk_meshes.py far_points); until
    // session 29 their cells were taken for flat, their volumes under- or
    // overflowing f64. A renderer measuring in f32 cannot render them, and
    // says so by their size.
    for scale in ["1e-300", "1e300"] {
        let s: f64 = scale.parse().unwrap();
        for name in [
            format!("vtk-points-{scale}-binary-4.2.vtk"),
            format!("vtk-points-{scale}-binary.vtu"),
        ] {
            let path = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/data")
                .join(&name);
            let m = mesh::read(&path, "density").unwrap_or_else(|e| panic!("{name}: {e}"));
            let unit = [
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.0, 0.0, 1.0],
                [1.0; 3],
            ];
            let want: Vec<[f64; 3]> = unit.iter().map(|p| p.map(|x| x * s)).collect();
            assert_eq!(m.points, want, "{name}");
            assert_eq!(m.tets, [[0, 1, 2, 3], [1, 2, 3, 4]], "{name}");
            let e = psi_render::traverse::Scene::new(&m)
                .unwrap_err()
                .to_string();
            assert!(e.contains(&format!("{s:.3e} across")), "{name}: {e}");
        }
    }
}

#[test]
fn legacy_string_arrays_are_read_past_as_vtk_reads_them() {
    // Session 27: vtkio 0.7 reads no string array, so files with one were
    // refused, in the data set's field data where binary, in point and cell
    // data in either encoding; VTK 9.7.2 reads them. They are now walked as
    // VTK reads them and cut from what vtkio is handed.
    let want = load("vtk", "two-arrays-ascii.vtk").unwrap();
    for enc in ["ascii", "binary"] {
        let name = format!("field-data-strings-{enc}.vtk");
        let got = load("vtk", &name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            (got.points, got.tets, got.scalars),
            (want.points.clone(), want.tets.clone(), want.scalars.clone()),
            "{name}"
        );
    }
    let text =
        String::from_utf8(std::fs::read(seed("vtk", "two-arrays-ascii.vtk")).unwrap()).unwrap();
    let read = |file: &str| mesh::from_bytes(file.as_bytes(), true, "density");
    // Alone in a FIELD (an empty string among them), and before a numeric
    // array (a string that reads as a section's line).
    for strings in [
        "FIELD s 1\nnames 1 3 string\na%20b\n\nc\n",
        "FIELD s 2\nnames 1 1 string\nPOINT_DATA 8\nq 1 1 float\n0.5\n",
    ] {
        for section in ["CELL_DATA 5\n", "POINT_DATA 8\n"] {
            let file = text.replacen(section, &format!("{section}{strings}"), 1);
            let got = read(&file).unwrap_or_else(|e| panic!("{strings:?} in {section}: {e}"));
            assert_eq!(got.scalars, want.scalars, "{strings:?} in {section}");
        }
    }
    // One of the scalar's name is refused: VTK keeps the last array of a
    // name it reads.
    let file = text.replacen(
        "pressure 1 8 float",
        "density 1 1 string\nx\npressure 1 8 float",
        1,
    );
    let file = file.replacen("FIELD FieldData 2", "FIELD FieldData 3", 1);
    let err = read(&file).unwrap_err();
    assert!(
        err.to_string()
            .contains("a point-data string array is named \"density\""),
        "{err}"
    );
}

#[test]
fn a_scalar_of_a_type_vtk_does_not_know_is_refused_not_read_as_float64() {
    // vtkio 0.7 reads any type name it does not know as Float64.
    let text = two_arrays_ascii();
    let tag = r#"<DataArray type="Float32" Name="density""#;
    assert!(text.contains(tag));
    for (ty, want, refused_whole) in [
        (
            "Float20",
            "has type \"Float20\", which is not a VTK data type",
            true,
        ),
        (
            "String",
            "is a String array; psi-render needs a numeric scalar",
            false,
        ),
    ] {
        let mut file = text.replacen(tag, &tag.replace("Float32", ty), 1);
        if ty == "String" {
            // Eight strings ("a" to "h"), each ending in a 0, for eight
            // points: VTK crashes on "0.1 0.2 …" as a String array's
            // bytes (below).
            file = file.replacen(DENSITIES, "97 0 98 0 99 0 100 0 101 0 102 0 103 0 104 0", 1);
        }
        let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(want), "{ty}: {err}");
        // VTK refuses a file with an unknown type; a String array is one
        // VTK reads, only not as a scalar.
        let other = mesh::from_bytes(file.as_bytes(), false, "pressure");
        assert_eq!(other.is_err(), refused_whole, "{ty}");
    }
}

/// The density values of `two_arrays_ascii`.
const DENSITIES: &str = "0.1 0.2 0.3 0.4 0.5 0.6\n          0.7 0.8";

#[test]
fn arrays_vtk_reads_and_vtkio_skips_must_hold_their_values() {
    // vtkio 0.7 skips String and Bit data arrays and `Array` elements;
    // VTK 9.7.2 reads them, refuses the file when one does not hold the
    // values its piece declares, and crashes on a String array with too
    // few strings (fuzz/vtk_mutants.py, session 8; each case below read
    // with VTK, session 9).
    let text = two_arrays_ascii();
    assert!(text.contains(DENSITIES));
    let tag = r#"<DataArray type="Float32" Name="density""#;
    let strings = |values: &str, element: &str| {
        let retyped = text.replacen(
            tag,
            &tag.replace("Float32", "String")
                .replace("DataArray", element),
            1,
        );
        let at = retyped.find(DENSITIES).unwrap();
        let end = at + retyped[at..].find("</DataArray>").unwrap();
        format!(
            "{}{values}\n</{element}>{}",
            &retyped[..at],
            &retyped[end + "</DataArray>".len()..]
        )
    };
    for (values, element, want) in [
        // Numbers that are no string's bytes: VTK crashes.
        (
            DENSITIES,
            "DataArray",
            Err("holds \"0.1\", not a byte VTK reads"),
        ),
        // VTK reads the bytes as `short`s and keeps the low byte: 256
        // ends a ninth string, 32768 is no `short`; it crashes on both.
        (
            "97 0 98 0 99 0 100 0 101 0 102 0 103 0 104 0 256",
            "Array",
            Err("holds 9 strings, where NumberOfPoints × NumberOfComponents = 8"),
        ),
        (
            "97 0 98 0 99 0 100 0 101 0 102 0 103 0 32768 0",
            "Array",
            Err("holds \"32768\", not a byte VTK reads"),
        ),
        (
            "97 0 98 0 99 0 100 0 101 0 102 0 103 0 -1000 0",
            "Array",
            Ok(()),
        ),
        // Seven strings for eight points: VTK crashes too.
        (
            "97 0 98 0 99 0 100 0 101 0 102 0 103 0",
            "Array",
            Err("holds 7 strings, where NumberOfPoints × NumberOfComponents = 8"),
        ),
        (
            "97 0 98 0 99 0 100 0 101 0 102 0 103 0 104 0",
            "Array",
            Ok(()),
        ),
    ] {
        let file = strings(values, element);
        let got = mesh::from_bytes(file.as_bytes(), false, "pressure").map(|_| ());
        match (got, want) {
            (Ok(()), Ok(())) => {}
            (Err(e), Err(w)) => assert!(
                e.to_string().contains(w)
                    && e.to_string().contains("the point-data array \"density\""),
                "{values}: {e}"
            ),
            (got, want) => panic!("{values} in {element}: {got:?}, want {want:?}"),
        }
    }
}

/// One tetrahedron with these point-data arrays before "density" and this
/// field data.
fn one_tet(point_data: &str, field: &str) -> String {
    format!(
        r#"<?xml version="1.0"?>
<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">
 <UnstructuredGrid>{field}
  <Piece NumberOfPoints="4" NumberOfCells="1">
   <PointData>{point_data}
    <DataArray type="Float32" Name="density" format="ascii">0.1 0.2 0.3 0.4</DataArray>
   </PointData>
   <Points><DataArray type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1</DataArray></Points>
   <Cells>
    <DataArray type="Int32" Name="connectivity" format="ascii">0 1 2 3</DataArray>
    <DataArray type="Int32" Name="offsets" format="ascii">4</DataArray>
    <DataArray type="UInt8" Name="types" format="ascii">10</DataArray>
   </Cells>
  </Piece>
 </UnstructuredGrid>
</VTKFile>
"#
    )
}

#[test]
fn ascii_arrays_holding_more_values_are_cut_whatever_compressor_the_root_names() {
    // Finding 73 (session 18): an ASCII file whose root names the LZMA
    // compressor (which psi-render's reader cannot decode, and ASCII arrays
    // do not use) was refused for a density holding a value more than its
    // 8 points, where VTK 9.7.2 reads the first 8, as psi-render does for
    // any other compressor.
    let text = two_arrays_ascii();
    let want = mesh::from_bytes(text.as_bytes(), false, "density").unwrap();
    for compressor in [
        "vtkZLibDataCompressor",
        "vtkLZ4DataCompressor",
        "vtkLZMADataCompressor",
    ] {
        let file = text.replacen("vtkZLibDataCompressor", compressor, 1);
        let at = file.find("Name=\"density\"").unwrap();
        let end = at + file[at..].find("</DataArray>").unwrap();
        let file = format!("{} 0.9 {}", &file[..end], &file[end..]);
        let got = mesh::from_bytes(file.as_bytes(), false, "density")
            .unwrap_or_else(|e| panic!("{compressor}: {e}"));
        assert_eq!(got.scalars, want.scalars, "{compressor}");
    }
}

#[test]
fn an_array_element_between_data_arrays_is_read_as_vtk_reads_it() {
    // Finding 72 (session 18): vtkio refuses an `Array` element between two
    // `DataArray`s of point data ("duplicate field `DataArray`"), where VTK
    // writes a string array among the others; VTK 9.7.2 reads it. It is
    // still checked as VTK reads it.
    let text = two_arrays_ascii();
    let want = mesh::from_bytes(text.as_bytes(), false, "density").unwrap();
    let first_end = text.find("</DataArray>").unwrap() + "</DataArray>".len();
    let between = |array: &str| format!("{}{array}{}", &text[..first_end], &text[first_end..]);
    for array in [
        r#"<Array type="Float32" Name="extra" format="ascii">1 1 1 1 1 1 1 1</Array>"#,
        r#"<Array type="String" Name="s" format="ascii">97 0 98 0 99 0 100 0 101 0 102 0 103 0 104 0</Array>"#,
    ] {
        let got = mesh::from_bytes(between(array).as_bytes(), false, "density")
            .unwrap_or_else(|e| panic!("{array}: {e}"));
        assert_eq!(got.scalars, want.scalars, "{array}");
        assert_eq!(got.tets, want.tets, "{array}");
    }
    let short = r#"<Array type="String" Name="s" format="ascii">97 0 98 0</Array>"#;
    let err = mesh::from_bytes(between(short).as_bytes(), false, "density").unwrap_err();
    assert!(
        err.to_string()
            .contains("the point-data array \"s\" holds 2 strings"),
        "{err}"
    );
}

#[test]
fn empty_compressed_arrays_vtkio_skips_are_read_as_vtk_reads_them() {
    // Finding 71 (session 18): an empty compressed array (0 blocks of
    // 32 KiB, as VTK writes one) that vtkio does not read, a field-data
    // array of 0 tuples, was refused as one vtkio cannot read; VTK 9.7.2
    // reads it. One of cell data, where 5 cells want 5 values, VTK refuses,
    // and the message now says why in words that parse.
    let zlib = String::from_utf8(std::fs::read(seed("vtu", "tiny-zlib.vtu")).unwrap()).unwrap();
    let want = mesh::from_bytes(zlib.as_bytes(), false, "density").unwrap();
    let empty = "AAAAAACAAAAAAAAA"; // [0 blocks][32768][0], UInt32
    for element in ["DataArray", "Array"] {
        let field = format!(
            r#"<UnstructuredGrid><FieldData><{element} type="Float32" Name="t" NumberOfTuples="0" format="binary">{empty}</{element}></FieldData>"#
        );
        let file = zlib.replacen("<UnstructuredGrid>", &field, 1);
        let got = mesh::from_bytes(file.as_bytes(), false, "density")
            .unwrap_or_else(|e| panic!("{element}: {e}"));
        assert_eq!(got.scalars, want.scalars);
    }
    for (array, says) in [
        (
            format!(r#"<Array type="Float32" Name="q" format="binary">{empty}</Array>"#),
            "the cell-data array \"q\" holds 0 bytes of 4-byte values, where NumberOfCells × \
             NumberOfComponents = 5 (VTK cannot read the file)",
        ),
        (
            format!(r#"<DataArray type="String" Name="q" format="binary">{empty}</DataArray>"#),
            "the cell-data array \"q\" holds 0 strings, where NumberOfCells × \
             NumberOfComponents = 5 (VTK cannot read the file)",
        ),
    ] {
        let file = zlib.replacen("<CellData>", &format!("<CellData>{array}"), 1);
        let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(says), "{err}");
    }
}

#[test]
fn arrays_vtkio_skips_may_hold_more_than_vtk_reads_of_them() {
    // VTK 9.7.2 reads the values it wants of such an array and ignores what
    // follows; fewer it refuses (field data: it reads nothing of the file).
    // psi-render had refused the first kind too, saying VTK could not read
    // the file (session 11, `vtk_differential.py --refused` on the
    // structure-aware mutator's files; each case read with VTK).
    let field = |ty: &str, tuples: u32, format: &str, text: &str| {
        format!(
            r#"<FieldData><DataArray type="{ty}" Name="f" NumberOfTuples="{tuples}" format="{format}">{text}</DataArray></FieldData>"#
        )
    };
    let point = |element: &str, ty: &str, format: &str, text: &str| {
        format!(r#"<{element} type="{ty}" Name="a" format="{format}">{text}</{element}>"#)
    };
    let reads = [
        one_tet("", &field("Float32", 1, "ascii", "1 2")),
        one_tet("", &field("Float32", 1, "ascii", "1 junk")),
        // A header of 8 bytes for 4 wanted; of 2³⁰ for the 4 there are.
        one_tet(
            "",
            &field("Float32", 1, "binary", "CAAAAAAAAAAAAIA/AAAAQA=="),
        ),
        one_tet("", &field("Float32", 1, "binary", "AAAAQAAAAAAAAIA/")),
        one_tet(&point("DataArray", "Bit", "ascii", "1 0 1 1 0 1"), ""),
        one_tet(&point("DataArray", "Bit", "binary", "AwAAAAAAAAAFAAA="), ""),
        // Four strings, then a word that is no number: VTK stops there.
        one_tet(
            &point("Array", "String", "ascii", "97 0 98 0 99 0 100 0 Int16"),
            "",
        ),
    ];
    for file in &reads {
        let m = mesh::from_bytes(file.as_bytes(), false, "density")
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(m.scalars, [0.1f32, 0.2, 0.3, 0.4].map(f64::from));
    }
    for (file, want) in [
        (
            one_tet("", &field("Float32", 2, "ascii", "1")),
            "the field-data array \"f\" holds 1 numbers, where NumberOfTuples × \
             NumberOfComponents = 2 (VTK reads nothing of such a file)",
        ),
        (
            one_tet(
                "",
                &field("Float32", 2, "binary", "BAAAAAAAAAAAAIA/AAAAQA=="),
            ),
            "the field-data array \"f\" holds 4 bytes of 4-byte values",
        ),
        (
            one_tet("", &field("Float32", 2, "ascii", "1 junk 2")),
            "the field-data array \"f\" holds \"junk\", not a number",
        ),
        // Five strings for four points: VTK crashes, as on three.
        (
            one_tet(
                &point("Array", "String", "ascii", "97 0 98 0 99 0 100 0 101 0"),
                "",
            ),
            "the point-data array \"a\" holds 5 strings",
        ),
        (
            one_tet(&point("Array", "String", "ascii", "97 0 98 0 99 0"), ""),
            "the point-data array \"a\" holds 3 strings",
        ),
    ] {
        let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(want), "{file}: {err}");
    }
}

/// [`one_tet`] with one ASCII field-data array "f" of this type, tuples
/// and text.
/// The test tetrahedron with its `density`, `Points`, `connectivity`,
/// `offsets` or `types` array (the one `what` names) of type `ty` and
/// text `text`.
fn one_tet_with(what: &str, ty: &str, text: &str) -> String {
    let file = one_tet("", "");
    let (old, array) = match what {
        "density" => (
            r#"type="Float32" Name="density" format="ascii">0.1 0.2 0.3 0.4<"#,
            format!(r#"type="{ty}" Name="density" format="ascii">{text}<"#),
        ),
        "Points" => (
            r#"type="Float32" NumberOfComponents="3" format="ascii">0 0 0 1 0 0 0 1 0 0 0 1<"#,
            format!(r#"type="{ty}" NumberOfComponents="3" format="ascii">{text}<"#),
        ),
        "connectivity" => (
            r#"type="Int32" Name="connectivity" format="ascii">0 1 2 3<"#,
            format!(r#"type="{ty}" Name="connectivity" format="ascii">{text}<"#),
        ),
        "offsets" => (
            r#"type="Int32" Name="offsets" format="ascii">4<"#,
            format!(r#"type="{ty}" Name="offsets" format="ascii">{text}<"#),
        ),
        _ => (
            r#"type="UInt8" Name="types" format="ascii">10<"#,
            format!(r#"type="{ty}" Name="types" format="ascii">{text}<"#),
        ),
    };
    assert!(file.contains(old), "{what}");
    file.replacen(old, &array, 1)
}

#[test]
fn ascii_arrays_vtkio_reads_are_read_number_by_number_as_vtk_reads_them() {
    // Session 20: vtkio reads an ASCII array word by word, each word as a
    // value of the array's type; VTK 9.7.2 reads numbers from one stream
    // (as it reads the arrays vtkio skips, finding 75) and keeps them in
    // the type (an 8-bit value's low byte, an unsigned one modulo its
    // range, a cell type as an unsigned char). psi-render had refused every
    // file here that VTK reads, and read the last two VTK refuses. Every
    // case below was read with VTK 9.7.2, and random arrays of 1,500 files
    // in each of three probes read the same as VTK.
    let read = |what: &str, ty: &str, text: &str| {
        let file = one_tet_with(what, ty, text);
        mesh::from_bytes(file.as_bytes(), false, "density")
            .unwrap_or_else(|e| panic!("{what} {ty} {text:?}: {e}"))
    };
    for (ty, text, vtk) in [
        ("Int8", "200 1 2 3", [-56.0, 1.0, 2.0, 3.0]),
        ("Int8", "-200 1 2 32767", [56.0, 1.0, 2.0, -1.0]),
        ("UInt8", "-1 300 2 3", [255.0, 44.0, 2.0, 3.0]),
        ("UInt16", "-65535 -1 2 3", [1.0, 65535.0, 2.0, 3.0]),
        ("UInt32", "-1 1 2 3", [4294967295.0, 1.0, 2.0, 3.0]),
        ("Int32", "1-1 2 3", [1.0, -1.0, 2.0, 3.0]),
        ("Int32", "1 2 3 4NumberOfPoints=\"", [1.0, 2.0, 3.0, 4.0]),
        ("Int16", "+5 0007 -0 3", [5.0, 7.0, 0.0, 3.0]),
        ("Float32", "1.5-2 3 4", [1.5, -2.0, 3.0, 4.0]),
        ("Float32", "1 2 3 4.5x", [1.0, 2.0, 3.0, 4.5]),
        ("Float64", ".5 5. +.5 1E+2", [0.5, 5.0, 0.5, 100.0]),
    ] {
        assert_eq!(read("density", ty, text).scalars, vtk, "{ty} {text:?}");
    }
    let points = read("Points", "Float32", "0 0 0 1-0 0 0 1 0 0 0 1x").points;
    assert_eq!(
        points,
        read("Points", "Float32", "0 0 0 1 0 0 0 1 0 0 0 1").points
    );
    for (ty, text) in [("UInt32", "0 1 2 -4294967293"), ("Int64", "0 1 2 3-1")] {
        assert_eq!(
            read("connectivity", ty, text).tets,
            [[0, 1, 2, 3]],
            "{ty} {text}"
        );
    }
    for (ty, text) in [("Int64", "04x"), ("UInt32", "-4294967292")] {
        assert_eq!(
            read("offsets", ty, text).tets,
            [[0, 1, 2, 3]],
            "{ty} {text}"
        );
    }
    for (ty, text) in [("UInt16", "266"), ("Int64", "-246"), ("UInt8", "+10x")] {
        assert_eq!(read("types", ty, text).tets, [[0, 1, 2, 3]], "{ty} {text}");
    }
    // A fuzzed file whose point array "Keys" ends in `10NumberOfPoints="`
    // (9 such among 50,263 files of session 19's runs, all read now as
    // VTK reads them).
    let glued = regression("vtu", "vtkreads-ascii-value-glued-to-text-67397123.vtu");
    let m = mesh::from_bytes(&glued, false, "density").unwrap();
    assert_eq!(m.scalars[..2], [65535.0, 60535.0]);
    // What VTK refuses.
    let refused = |file: String| {
        mesh::from_bytes(file.as_bytes(), false, "density")
            .unwrap_err()
            .to_string()
    };
    let b = |text: &str| {
        one_tet(
            &format!(r#"<DataArray type="Float32" Name="b" format="ascii">{text}</DataArray>"#),
            "",
        )
    };
    for (file, says) in [
        (
            one_tet_with("density", "UInt8", "65535 1 2 3"),
            "the point-data array \"density\" holds \"65535\", which VTK cannot read as a UInt8 \
             value (-32768 to 32767) (VTK cannot read the file)",
        ),
        // vtkio reads 4 values here, ∞ ∞ 2 3; VTK 3.
        (
            b("1e39 inf 2 3"),
            "the point-data array \"b\" holds 3 numbers as VTK reads them, where NumberOfPoints \
             × NumberOfComponents = 4 (VTK cannot read the file)",
        ),
        (
            b("1e39 1 2 3"),
            "the point-data array \"b\" holds \"1e39\", which VTK cannot read as a Float32 value \
             (out of its range)",
        ),
        (
            one_tet_with("Points", "Float32", "0 0 0 1 0 0 0 1 0 0 0 inf"),
            "the Points array holds \"inf\", not a number VTK reads",
        ),
        (
            one_tet_with("connectivity", "UInt64", "0 1 2 3"),
            "the cells' connectivity is UInt64 and their offsets Int32, a pair of types VTK \
             refuses",
        ),
    ] {
        let e = refused(file);
        assert!(e.contains(says), "{e}");
    }
}

#[test]
fn binary_cell_types_are_kept_as_vtk_keeps_them_their_low_byte() {
    // Session 20: VTK 9.7.2 converts a `types` array of any integer type to
    // `unsigned char`, so `266` in a `UInt16` array and `-246` in an
    // `Int16` one are tetrahedra (10) to it, inline or compressed (each
    // file below read with VTK); vtkio refused them ("out of range").
    use base64::Engine as _;
    use std::io::Write as _;
    let b64 = |bytes: &[u8]| base64::engine::general_purpose::STANDARD.encode(bytes);
    for (file, header64, zlib) in [
        ("vtk-binary.vtu", true, false),
        ("vtk-binary-zlib.vtu", false, true),
    ] {
        let text = std::fs::read_to_string(
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("tests/data")
                .join(file),
        )
        .unwrap();
        let want = mesh::from_bytes(text.as_bytes(), false, "density").unwrap();
        let cells = want.tets.len();
        for (ty, value) in [("UInt16", 266u16), ("Int16", (-246i16) as u16)] {
            let raw: Vec<u8> = (0..cells).flat_map(|_| value.to_le_bytes()).collect();
            let number = |v: usize| match header64 {
                true => (v as u64).to_le_bytes().to_vec(),
                false => (v as u32).to_le_bytes().to_vec(),
            };
            let data = if zlib {
                let mut z =
                    flate2::write::ZlibEncoder::new(Vec::new(), flate2::Compression::default());
                z.write_all(&raw).unwrap();
                let block = z.finish().unwrap();
                let header = [
                    number(1),
                    number(raw.len()),
                    number(raw.len()),
                    number(block.len()),
                ]
                .concat();
                format!("{}{}", b64(&header), b64(&block))
            } else {
                b64(&[number(raw.len()), raw.clone()].concat())
            };
            let start = text
                .find(r#"<DataArray type="UInt8" Name="types""#)
                .unwrap();
            let end = start + text[start..].find("</DataArray>").unwrap();
            let edited = format!(
                "{}<DataArray type=\"{ty}\" Name=\"types\" format=\"binary\">{data}{}",
                &text[..start],
                &text[end..]
            );
            let m = mesh::from_bytes(edited.as_bytes(), false, "density")
                .unwrap_or_else(|e| panic!("{file} {ty}: {e}"));
            assert_eq!(m.tets, want.tets, "{file} {ty}");
        }
    }
}

#[test]
fn a_binary_string_array_whose_header_gives_more_bytes_than_it_holds_is_refused() {
    // Finding 81 (session 20): VTK 9.7.2 reads a binary `String` array's
    // bytes to its header's count, which for strings it cannot check
    // against the values it wants, and crashed (SIGSEGV) on 6 fuzzed
    // files psi-render read: a cell-data array of 23 bytes whose header
    // gave 36, 33,554,455 or 1,188,851,219 (probed on one of them: it read
    // 8 bytes more, and crashed on 100 more). The test tetrahedron below
    // with a header of 36 and 200 crashed it too; with 8 it read.
    use base64::Engine as _;
    let strings = b"a\0b\0c\0d\0";
    let with_header = |claimed: u64| {
        let mut raw = claimed.to_le_bytes().to_vec();
        raw.extend_from_slice(strings);
        let text = base64::engine::general_purpose::STANDARD.encode(raw);
        one_tet(
            &format!(r#"<DataArray type="String" Name="s" format="binary">{text}</DataArray>"#),
            "",
        )
    };
    mesh::from_bytes(with_header(8).as_bytes(), false, "density").unwrap();
    let err = mesh::from_bytes(with_header(36).as_bytes(), false, "density").unwrap_err();
    assert!(
        err.to_string().contains(
            "the point-data array \"s\" has a header giving 36 bytes, where 8 follow it: VTK \
             reads a string array to its header's count, past its data"
        ),
        "{err}"
    );
    assert_refused_saying(
        "vtkcrash-string-header-past-its-data-44012ade.vtu",
        "the cell-data array \"names\" has a header giving 1188851219 bytes",
    );
}

#[test]
fn white_space_inside_inline_base64_is_refused_as_vtk_cannot_read_it() {
    // Finding 82 (session 20): VTK 9.7.2's base64 decoder does not skip
    // white space inside an inline binary array's text (a space, tab or
    // line break after 4, 8, 12, 84, 85 or 100 of an `offsets` array's
    // characters: a header it could not read, or offsets it found not
    // increasing), and refused 2 fuzzed files psi-render read, whose vtkio
    // reads the text without it. With a space after 30 characters of this
    // file's density, VTK read values such as 2261664.5 where 0.0373 is
    // written, with no error.
    let text = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vtk-binary.vtu"),
    )
    .unwrap();
    let at = text.find(r#"Name="density""#).unwrap();
    let at = at + text[at..].find('>').unwrap() + 1;
    let at = at + (text[at..].len() - text[at..].trim_start().len()) + 30;
    for space in [" ", "\n", "\t"] {
        let spaced = format!("{}{space}{}", &text[..at], &text[at..]);
        let err = mesh::from_bytes(spaced.as_bytes(), false, "density").unwrap_err();
        assert!(
            err.to_string().contains(
                "the binary point-data array \"density\" has white space in its base64 text \
                 (after 30 characters), which VTK's decoder does not skip"
            ),
            "{space:?}: {err}"
        );
    }
    mesh::from_bytes(text.as_bytes(), false, "density").unwrap();
    assert_refused_saying(
        "vtkfail-space-in-inline-base64-879af7a9.vtu",
        "the binary array \"offsets\" has white space in its base64 text",
    );
}

fn ascii_field_array(ty: &str, tuples: u32, text: &str) -> String {
    one_tet(
        "",
        &format!(
            r#"<FieldData><DataArray type="{ty}" Name="f" NumberOfTuples="{tuples}" format="ascii">{text}</DataArray></FieldData>"#
        ),
    )
}

#[test]
fn integer_arrays_vtkio_skips_are_read_number_by_number_as_vtk_reads_them() {
    // Finding 75 (session 19): VTK 9.7.2 reads an integer array's ASCII
    // text as C++'s `>>` reads one stream, each number in a range of its
    // own (`Int8` as a `short`, `Bit` as an `int`), and of a `Bit` array
    // only 8·⌊(n − 1)/8⌋ + 1 numbers for its n values. psi-render had read
    // out-of-range values VTK refuses (4 fuzzed files, a `Bit` point array
    // holding 1099511627776) and refused `1-1` and a last `1e3`, which VTK
    // reads. Every case below was read with VTK 9.7.2.
    let field = ascii_field_array;
    let bit = |text: &str| {
        one_tet(
            &format!(r#"<DataArray type="Bit" Name="a" format="ascii">{text}</DataArray>"#),
            "",
        )
    };
    let ones = |n: usize| vec!["1"; n].join(" ");
    let reads = [
        field("Int8", 2, "32767 -32768"),
        field("UInt8", 2, "-1 300"),
        field("UInt16", 2, "65535 -65535"),
        field("UInt32", 1, "4294967295"),
        field("Int32", 2, "1-1"),
        field("Int32", 2, "1+1"),
        field("Int32", 2, "1 1e3"),
        field("Int64", 1, &format!("{}7", "0".repeat(45))),
        field("Bit", 2, "2147483647 x"),
        field("Bit", 10, &ones(9)),
        bit("1 x"),
        bit("-2147483648"),
    ];
    for file in &reads {
        let m = mesh::from_bytes(file.as_bytes(), false, "density")
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(m.scalars, [0.1f32, 0.2, 0.3, 0.4].map(f64::from));
    }
    let out_of = |word: &str, ty: &str, range: &str| {
        format!("holds \"{word}\", which VTK cannot read as a {ty} value ({range})")
    };
    for (file, want) in [
        (
            field("Int8", 1, "32768"),
            out_of("32768", "Int8", "-32768 to 32767"),
        ),
        (
            field("UInt16", 1, "65536"),
            out_of("65536", "UInt16", "-65535 to 65535"),
        ),
        (
            field("Int16", 1, "-32769"),
            out_of("-32769", "Int16", "-32768 to 32767"),
        ),
        (
            field("Bit", 1, "2147483648"),
            out_of("2147483648", "Bit", "-2147483648 to 2147483647"),
        ),
        (
            field("UInt64", 1, "18446744073709551616"),
            out_of(
                "18446744073709551616",
                "UInt64",
                "-18446744073709551615 to 18446744073709551615",
            ),
        ),
        (
            field("Int64", 1, "-9223372036854775809"),
            out_of(
                "-9223372036854775809",
                "Int64",
                "-9223372036854775808 to 9223372036854775807",
            ),
        ),
        (
            field("Int32", 2, "1.5 1"),
            "the field-data array \"f\" holds \"1.5\", of which VTK reads \"1\" and then \".5\", \
             not a number it reads"
                .to_string(),
        ),
        (
            field("Int32", 2, "0x1 1"),
            "the field-data array \"f\" holds \"0x1\", of which VTK reads \"0\" and then \"x1\", \
             not a number it reads"
                .to_string(),
        ),
        (
            field("Bit", 10, &ones(8)),
            "the field-data array \"f\" holds 8 numbers".to_string(),
        ),
        (
            bit("x"),
            "the point-data array \"a\" holds \"x\", not a number".to_string(),
        ),
    ] {
        let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(&want), "{file}: {err}");
    }
    assert_refused_saying(
        "vtkfail-bit-value-out-of-int-range-0c60ea08.vtu",
        &out_of("1099511627776", "Bit", "-2147483648 to 2147483647"),
    );
}

#[test]
fn float_arrays_vtkio_skips_are_read_number_by_number_as_vtk_reads_them() {
    // Finding 75 (session 19), for floating-point arrays: VTK 9.7.2 reads
    // their ASCII text as one `>>` stream too, and where a run is no number
    // or out of range it reads the next word and takes `inf` or `nan`
    // (not at the very end of the text). psi-render had refused all of
    // the first list. Every case was read with VTK 9.7.2.
    let field = ascii_field_array;
    for (ty, tuples, text) in [
        ("Float64", 2, "1.5-2"),
        ("Float64", 2, "1.5.5"),
        ("Float64", 2, "inf 1"),
        ("Float64", 2, "NaN 1"),
        ("Float64", 2, "1 inf "),
        ("Float64", 2, "1e inf 2"),
        ("Float64", 2, "- inf 2"),
        ("Float64", 2, "1e309 nan 1"),
        ("Float64", 2, "1 1.5x"),
        ("Float32", 2, "1e39 inf 1"),
    ] {
        let file = field(ty, tuples, text);
        let m = mesh::from_bytes(file.as_bytes(), false, "density")
            .unwrap_or_else(|e| panic!("{ty} {text:?}: {e}"));
        assert_eq!(m.scalars, [0.1f32, 0.2, 0.3, 0.4].map(f64::from));
    }
    for (ty, tuples, text, want) in [
        (
            "Float64",
            2,
            "1 inf",
            "holds \"inf\", not a number VTK reads",
        ),
        (
            "Float64",
            2,
            "infinity 1",
            "holds \"infinity\", not a number",
        ),
        ("Float64", 2, "1e 1 2", "holds \"1e\", not a number"),
        ("Float64", 2, "x inf 2", "holds \"x\", not a number"),
        (
            "Float32",
            2,
            "1e39 1",
            "holds \"1e39\", which VTK cannot read as a Float32 value (out of its range)",
        ),
    ] {
        let file = field(ty, tuples, text);
        let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(want), "{ty} {text:?}: {err}");
    }
}

#[test]
fn a_metadata_block_that_swallows_the_points_is_refused_as_vtk_reads_no_mesh() {
    // The data set's CYCLE has two components and one name: VTK takes the
    // empty line for the second and reads on to the next empty line as the
    // block, POINTS and CELLS with it, then stops at POINT_DATA 4 ("Number
    // of points don't match!"), with no mesh; vtkio, which skips the data
    // set's field data, read the mesh (session 11, from a structure-aware
    // mutant; read with VTK 9.7.2).
    let file = |names: &str| {
        format!(
            "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n\
             FIELD FieldData 1\nCYCLE 2 1 int\n3 4\nMETADATA\nCOMPONENT_NAMES\n{names}\n\
             POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\n\
             CELL_TYPES 1\n10\n\nPOINT_DATA 4\nSCALARS density float 1\n\
             LOOKUP_TABLE default\n0.1 0.2 0.3 0.4\n"
        )
    };
    let err = mesh::from_bytes(file("first\n").as_bytes(), true, "density").unwrap_err();
    assert!(
        err.to_string().contains(
            "POINT_DATA 4 does not match the mesh's 0 points (VTK read no such section before it)"
        ),
        "{err}"
    );
    let m = mesh::from_bytes(file("first\nsecond\n").as_bytes(), true, "density").unwrap();
    assert_eq!((m.points.len(), m.tets.len()), (4, 1));
}

#[test]
fn metadata_blocks_vtkio_cannot_parse_are_left_out_as_vtk_reads_past_them() {
    // A last METADATA block that ends the file in a line without its line
    // end: VTK 9.7.2 reads both arrays; vtkio's parser stopped ("Parse
    // error: CrLf"; two fuzzed files, session 14). psi-render hands vtkio
    // the file without its METADATA blocks when it stops.
    let plain = "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n\
                 POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\n\
                 CELL_TYPES 1\n10\n\nPOINT_DATA 4\nSCALARS density float 1\n\
                 LOOKUP_TABLE default\n0.1 0.2 0.3 0.4\n\
                 SCALARS pressure float 1\nLOOKUP_TABLE default\n1 2 3 4\n";
    for end in ["METADATA\nINFORMATION 0\na", "METADATA\nINFORMATION 0\n\r"] {
        let file = format!("{plain}{end}");
        for scalar in ["density", "pressure"] {
            let want = mesh::from_bytes(plain.as_bytes(), true, scalar).unwrap();
            let m = mesh::from_bytes(file.as_bytes(), true, scalar)
                .unwrap_or_else(|e| panic!("{end:?}: {e}"));
            assert_eq!(
                (&m.points, &m.tets, &m.scalars),
                (&want.points, &want.tets, &want.scalars)
            );
        }
    }
}

#[test]
fn a_last_value_glued_to_its_metadata_block_reads_as_vtk_reads_it() {
    // `0.4METADATA`: C++'s `>>` reads 0.4 and stops at the `M`, and VTK
    // 9.7.2 reads the block from there and the arrays after it (session
    // 16, from session 14's list); psi-render refused the word. Every
    // variant here VTK read or refused as psi-render now does.
    let file = |points_end: &str, ty: &str, values: &str| {
        format!(
            "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n\
             POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 {points_end}\nCELLS 1 5\n4 0 1 2 3\n\
             CELL_TYPES 1\n10\n\nPOINT_DATA 4\nSCALARS density {ty} 1\n\
             LOOKUP_TABLE default\n{values}\n\
             SCALARS pressure float 1\nLOOKUP_TABLE default\n1 2 3 4\n"
        )
    };
    let block = "METADATA\nINFORMATION 0\n";
    let plain = file("1", "float", "0.1 0.2 0.3 0.4");
    for (points_end, ty, values, density) in [
        ("1", "float", format!("0.1 0.2 0.3 0.4{block}"), 0.4),
        ("1", "float", format!("0.1 0.2 0.3 0.{block}"), 0.0),
        (
            "1",
            "float",
            format!("0.1 0.2 0.3 0.4{}", block.to_lowercase()),
            0.4,
        ),
        (
            "1",
            "float",
            "0.1 0.2 0.3 0.4METADATAxyz\nINFORMATION 0\n".into(),
            0.4,
        ),
        (
            "1",
            "float",
            "0.1 0.2 0.3 0.4METADATA\r\nINFORMATION 0\r\n\r".into(),
            0.4,
        ),
        (
            "1",
            "float",
            "0.1 0.2 0.3 0.4METADATA\nINFORMATION 1\n\
             NAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA 2 0.5 1.5\n"
                .into(),
            0.4,
        ),
        ("1", "int", format!("1 2 3 4{block}"), 4.0),
        (&format!("1{block}"), "float", "0.1 0.2 0.3 0.4".into(), 0.4),
    ] {
        let text = file(points_end, ty, &values);
        for scalar in ["density", "pressure"] {
            let want = mesh::from_bytes(plain.as_bytes(), true, scalar).unwrap();
            let m = mesh::from_bytes(text.as_bytes(), true, scalar)
                .unwrap_or_else(|e| panic!("{text}: {e}"));
            assert_eq!((&m.points, &m.tets), (&want.points, &want.tets), "{text}");
            if scalar == "pressure" {
                assert_eq!(m.scalars, want.scalars, "{text}");
            } else {
                assert_eq!(m.scalars[3] as f32, density, "{text}");
            }
        }
    }
    // The block at the end of the file, without its empty line.
    let end = plain.replace(
        "0.3 0.4\nSCALARS pressure",
        "0.3 0.4METADATA\nINFORMATION 0",
    );
    let end = &end[..end.find("INFORMATION 0").unwrap() + "INFORMATION 0".len()];
    let m = mesh::from_bytes(end.as_bytes(), true, "density").unwrap();
    assert_eq!(m.scalars[3] as f32, 0.4);
    // VTK refuses these: a value before the last glued (it reads
    // `METADATA` as the next value), `0.4e` (no number), and other bytes
    // between the number and the block (an unknown keyword).
    for (ty, values) in [
        ("float", format!("0.1 0.2 0.3{block} 0.4")),
        ("float", format!("0.1 0.2 0.3 0.4e{block}")),
        ("float", format!("0.1 0.2 0.3 0.4x{block}")),
        ("int", format!("1 2 3 4.{block}")),
    ] {
        let text = file("1", ty, &values);
        let err = mesh::from_bytes(text.as_bytes(), true, "density").unwrap_err();
        assert!(err.to_string().contains("METADATA"), "{text}: {err}");
    }
}

#[test]
fn an_information_key_the_file_ends_in_reads_as_vtk_reads_it() {
    // A key whose DATA line is missing or short at the end of the file:
    // VTK 9.7.2 reads everything before it, with no error (session 14, from
    // the fuzzed fuzz/corpus/vtk/1ed4a92f…). One whose NAME line is missing
    // VTK reports, and one followed by more of the file VTK reads another
    // way; both stay refused.
    let base = "# vtk DataFile Version 4.2\nt\nASCII\nDATASET UNSTRUCTURED_GRID\n\
                POINTS 4 float\n0 0 0 1 0 0 0 1 0 0 0 1\nCELLS 1 5\n4 0 1 2 3\n\
                CELL_TYPES 1\n10\n\nPOINT_DATA 4\nSCALARS density float 1\n\
                LOOKUP_TABLE default\n0.1 0.2 0.3 0.4\n";
    let key = "NAME L2_NORM_RANGE LOCATION vtkDataArray\n";
    let plain = mesh::from_bytes(base.as_bytes(), true, "density").unwrap();
    for end in [
        format!("METADATA\nINFORMATION 1\n{key}"),
        format!("METADATA\nINFORMATION 1\n{key}\n\n"),
        format!("METADATA\nINFORMATION 1\n{key}DATA 2 0.1\n"),
    ] {
        let m = mesh::from_bytes(format!("{base}{end}").as_bytes(), true, "density")
            .unwrap_or_else(|e| panic!("{end}: {e}"));
        assert_eq!(
            (&m.points, &m.tets, &m.scalars),
            (&plain.points, &plain.tets, &plain.scalars)
        );
    }
    // A key without its DATA line, then more of the file: VTK's `ReadString`
    // takes `SCALARS` for the key's `DATA` word, which it is not, and its
    // block reads on over the array (read the same without it, as VTK
    // reads it: finding 101, session 26; refused before).
    let more = "\nSCALARS pressure float 1\nLOOKUP_TABLE default\n1 2 3 4\n";
    let file = format!("{base}METADATA\nINFORMATION 1\n{key}{more}");
    let m = mesh::from_bytes(file.as_bytes(), true, "density").unwrap();
    assert_eq!(m.scalars, plain.scalars);
    let err = mesh::from_bytes(file.as_bytes(), true, "pressure").unwrap_err();
    assert!(err.to_string().contains("pressure"), "{err}");
    let end = format!("METADATA\nINFORMATION 2\n{key}DATA 2 0.1 0.4\n");
    let err = mesh::from_bytes(format!("{base}{end}").as_bytes(), true, "density").unwrap_err();
    assert!(
        err.to_string().contains("more keys than its block holds"),
        "{end}: {err}"
    );
}

#[test]
fn arrays_vtk_skips_must_still_be_well_formed_xml() {
    // VTK skips a later copy of a name and a foreign `Cells` array only
    // after expat has parsed them; psi-render blanks them before its XML
    // check, and read a fuzzed file whose foreign `Cells` array's start
    // tag was `type="UInt="density" …`, which VTK 9.7.2 refuses ("not
    // well-formed (invalid token)"; session 15). VTK refused every variant
    // here, for the reason psi-render now gives.
    let file = regression("vtu", "vtkfail-skipped-array-malformed-tag-20549ea3.vtu");
    let err = mesh::from_bytes(&file, false, "density").unwrap_err();
    assert!(
        err.to_string()
            .contains("no white space before an attribute"),
        "{err}"
    );
    let text = two_arrays_ascii();
    let with = |after: &str, array: &str| -> String {
        let at = text.find(after).unwrap();
        let end = at + text[at..].find("</DataArray>").unwrap() + "</DataArray>".len();
        format!("{}\n{array}{}", &text[..end], &text[end..])
    };
    let pressure = r#"<DataArray type="Float32" Name="pressure""#;
    let offsets = r#"<DataArray type="Int64" Name="offsets""#;
    let array = |attrs: &str, text: &str| format!("<DataArray {attrs}>{text}</DataArray>");
    for (file, want) in [
        (
            with(
                pressure,
                &array(r#"type="Float32" Name="pressure"format="ascii""#, "1"),
            ),
            "no white space before an attribute",
        ),
        (
            with(
                pressure,
                &array(r#"type="Float32" Name="pres<sure" format="ascii""#, "1"),
            ),
            "'<' in an attribute value",
        ),
        (
            with(
                pressure,
                &array(
                    r#"type="Float32" Name="pressure" format="ascii""#,
                    "1 &foo; 2",
                ),
            ),
            "an undefined entity &foo;",
        ),
        (
            with(offsets, &array(r#"type="Foo" format="zzz""#, "x\0y")),
            "(0x00) is a character XML does not allow",
        ),
        (
            with(
                offsets,
                &array(
                    r#"type="Int64" Name="offsets" format="ascii""#,
                    "4 <!-- a -- b --> 8",
                ),
            ),
            "\"--\" in a comment",
        ),
        (
            with(
                offsets,
                &array(
                    r#"type="Int64" Name="offsets" Name="x" format="ascii""#,
                    "4",
                ),
            ),
            "attribute Name given twice",
        ),
    ] {
        let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(want), "{file}: {err}");
        assert!(err.to_string().contains("expat"), "{file}: {err}");
    }
}

#[test]
fn arrays_vtk_skips_are_skipped_and_a_second_points_array_is_refused() {
    // VTK 9.7.2 reads the first array of a name in point data, cell data
    // and Cells, and skips later ones whatever they hold; vtkio 0.7 reads
    // them all (session 14, from two fuzzed files psi-render refused for a
    // corrupt later copy). Every variant here VTK read as the plain file.
    // The fuzzed files: "types" three times and "Labels" twice, later
    // copies corrupt. VTK reads the first 8 of density's values.
    for name in ["2b9b4ba4", "33240531"] {
        let file = regression(
            "vtu",
            &format!("libfuzzer-point-array-copies-corrupt-{name}.vtu"),
        );
        let m = mesh::from_bytes(&file, false, "density").unwrap();
        assert_eq!(
            m.scalars,
            [5.0, 20.0, 31.0, 39.0, 22.0, 19.0, 26.0, 33.0],
            "{name}"
        );
    }
    let text = two_arrays_ascii();
    let plain = mesh::from_bytes(text.as_bytes(), false, "density").unwrap();
    // The file with `array` inserted after the array whose start tag
    // begins with `after`.
    let with = |after: &str, array: &str| -> String {
        let at = text.find(after).unwrap();
        let end = at + text[at..].find("</DataArray>").unwrap() + "</DataArray>".len();
        format!("{}\n{array}{}", &text[..end], &text[end..])
    };
    let density = r#"<DataArray type="Float32" Name="density""#;
    let pressure = r#"<DataArray type="Float32" Name="pressure""#;
    let quality = r#"<DataArray type="Float32" Name="quality""#;
    let offsets = r#"<DataArray type="Int64" Name="offsets""#;
    let array = |attrs: &str, text: &str| format!("<DataArray {attrs}>{text}</DataArray>");
    let skipped = [
        // Of the scalar's name, valid and other values, or corrupt.
        with(
            density,
            &array(
                r#"type="Float32" Name="density" format="ascii""#,
                "9 9 9 9 9 9 9 9",
            ),
        ),
        with(
            pressure,
            &array(r#"type="Float32" Name="density" format="ascii""#, "x"),
        ),
        // Of another name: short, bad base64, an offset past the end, of a
        // type or components vtkio does not read as VTK would.
        with(
            pressure,
            &array(r#"type="Float32" Name="pressure" format="ascii""#, "0.1"),
        ),
        with(
            pressure,
            &array(r#"type="Float32" Name="pressure" format="binary""#, "!!!!"),
        ),
        with(
            pressure,
            &array(
                r#"type="Float32" Name="pressure" format="appended" offset="999""#,
                "",
            ),
        ),
        with(
            pressure,
            &array(r#"type="String" Name="pressure" format="ascii""#, "0.1"),
        ),
        with(
            pressure,
            &array(
                r#"type="Float32" Name="pressure" NumberOfComponents="abc" format="ascii""#,
                "",
            ),
        ),
        with(
            pressure,
            r#"<Array type="Float32" Name="pressure" format="ascii">x</Array>"#,
        ),
        with(
            pressure,
            &array(
                r#"type="Float32" Name="pressure" format="ascii""#,
                "1 <a>2</a> 3",
            ),
        ),
        // In cell data.
        with(
            quality,
            &array(r#"type="Float32" Name="quality" format="ascii""#, "0.1 0.2"),
        ),
        // In Cells: a second `offsets`, corrupt or of a type VTK does not
        // know, and an array of no name and such a type.
        with(
            offsets,
            &array(r#"type="Int64" Name="offsets" format="ascii""#, "x"),
        ),
        with(
            offsets,
            &array(r#"type="Foo" Name="offsets" format="ascii""#, "4"),
        ),
        with(offsets, &array(r#"type="Foo" format="zzz""#, "x")),
    ];
    for file in &skipped {
        let m = mesh::from_bytes(file.as_bytes(), false, "density")
            .unwrap_or_else(|e| panic!("{file}: {e}"));
        assert_eq!(
            (&m.points, &m.tets, &m.scalars),
            (&plain.points, &plain.tets, &plain.scalars),
            "{file}"
        );
        assert!(
            mesh::from_bytes(file.as_bytes(), false, "pressure").is_ok(),
            "{file}"
        );
    }
    // What VTK refuses: a later copy of a type it does not know or none,
    // a first copy that is corrupt, and a second array in Points (VTK: "A
    // piece is missing its Points element or element does not have
    // exactly 1 array").
    let refused = [
        (
            with(
                pressure,
                &array(r#"type="Foo" Name="pressure" format="ascii""#, "1"),
            ),
            "not a VTK data type",
        ),
        (
            with(pressure, &array(r#"Name="pressure" format="ascii""#, "1")),
            "not a VTK data type",
        ),
        // (Inserted before the valid one.)
        (
            with(
                density,
                &array(r#"type="Float32" Name="pressure" format="ascii""#, "x"),
            ),
            "the point-data array \"pressure\" holds \"x\", not a number VTK reads",
        ),
        (
            with(
                r#"<DataArray type="Float32" Name="Points""#,
                &array(
                    r#"type="Float32" Name="P2" NumberOfComponents="3" format="ascii""#,
                    "0 0 0",
                ),
            ),
            "the Points element holds more than one data array (VTK refuses the file",
        ),
    ];
    for (file, want) in &refused {
        let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(want), "{file}: {err}");
    }
    // Two pieces. VTK skips a copy in the first piece only: a later piece's
    // arrays it reads by position into the first piece's (VTK 9.7.2: a
    // copy of density before pressure gave pressure the copy's values).
    let piece = |file: &str| -> String {
        let at = file.find("<Piece").unwrap();
        file[at..file.find("</Piece>").unwrap() + "</Piece>".len()].to_string()
    };
    let copy = with(
        density,
        &array(
            r#"type="Float32" Name="density" format="ascii""#,
            "9 9 9 9 9 9 9 9",
        ),
    );
    let two =
        |first: &str, second: &str| text.replacen(&piece(&text), &format!("{first}\n{second}"), 1);
    let m = mesh::from_bytes(
        two(&piece(&copy), &piece(&text)).as_bytes(),
        false,
        "density",
    )
    .unwrap();
    assert_eq!(m.scalars, [&plain.scalars[..], &plain.scalars[..]].concat());
    let err = mesh::from_bytes(
        two(&piece(&text), &piece(&copy)).as_bytes(),
        false,
        "density",
    )
    .unwrap_err();
    assert!(
        err.to_string()
            .contains("piece 2 declares other arrays than the first piece"),
        "{err}"
    );
    // A type VTK does not know: in the first piece VTK refuses the file,
    // in a later one it reads the piece's values as the first piece's
    // type (VTK 9.7.2, session 23); the message says which.
    let foo = text.replacen(
        r#"type="Float32" Name="density""#,
        r#"type="Foo" Name="density""#,
        1,
    );
    assert_ne!(foo, text);
    for (file, want) in [
        (
            two(&piece(&foo), &piece(&text)),
            "array \"density\" has type \"Foo\", which is not a VTK data type (VTK refuses the file",
        ),
        (
            two(&piece(&text), &piece(&foo)),
            "array \"density\" of piece 2 has type \"Foo\", which is not a VTK data type (VTK reads \
             the piece's values as the first piece's type",
        ),
    ] {
        let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(want), "{err}");
    }
}

#[test]
fn compressed_arrays_are_decoded_as_leniently_as_vtkio_decodes_them() {
    // vtkio's base64 for compressed arrays allows non-zero trailing bits;
    // the checks before it must read such text too, or a full last block
    // (here: density, 32 bytes in one 32-byte block) goes unrepaired.
    let path = seed("vtu", "two-arrays-full-blocks-zlib.vtu");
    let text = String::from_utf8(std::fs::read(path).unwrap()).unwrap();
    let header = "AQAAACAAAAAAAAAAKAAAAA=="; // 1 block of 32, last 0, 40 compressed
    assert!(text.contains(header));
    let trailing = text.replacen(header, "AQAAACAAAAAAAAAAKAAAAP==", 1);
    let plain = load("vtu", "two-arrays-full-blocks-zlib.vtu").unwrap();
    let m = mesh::from_bytes(trailing.as_bytes(), false, "density").unwrap();
    assert_eq!(m.scalars, plain.scalars);
}

#[test]
fn legacy_files_vtk_reads_otherwise_or_not_at_all_are_refused() {
    // Fuzzed files psi-render read before the layout check (mesh/
    // legacy_layout.rs) and VTK 9.7.2 read otherwise or refused:
    // fuzz/vtk_differential.py on the fuzzed corpora, session 8.
    for (name, needle) in [
        // `LOOKUP_TABLE \r\r\rault` (AFL++, session 8): VTK skips the carriage
        // returns as white space, vtkio's line fails and it reads the line
        // as values.
        (
            "diff-lookup-table-carriage-returns-afl2808.vtk",
            "carriage return or form feed between its words",
        ),
        // `0 METADATA` after the last value: to VTK not a block but an
        // unknown keyword (AFL++, session 8).
        (
            "vtkfail-metadata-after-a-value-afl5954.vtk",
            "found \"METADATA\" where an attribute keyword belongs",
        ),
        // `LOOKUP_TABLE dIELD   efault`: vtkio read the line as values.
        (
            "diff-lookup-table-line-misaligns-binary-13f655ad.vtk",
            "words after its last one",
        ),
        (
            "diff-scalars-without-lookup-table-13e96d14.vtk",
            "LOOKUP_TABLE line",
        ),
        ("diff-color-scalars-above-one-afl2885.vtk", "outside [0, 1]"),
        (
            "vtkfail-offsets-in-version-2-00c03c76.vtk",
            "version 5 or later",
        ),
        (
            "vtkfail-values-after-array-011d6714.vtk",
            "where an attribute keyword belongs",
        ),
    ] {
        let err = mesh::from_bytes(&regression("vtk", name), true, "density").unwrap_err();
        assert!(err.to_string().contains(needle), "{name}: {err}");
    }
}

#[test]
fn vtu_files_vtk_refuses_and_vtkio_read_its_own_way_are_refused() {
    // Fuzzed files psi-render read, and VTK 9.7.2 refused (session 8).
    for (name, scalar, needle) in [
        // `oufset="72"`: vtkio read density's data as pressure.
        (
            "vtkfail-appended-without-offset-afl3381.vtu",
            "pressure",
            "appended but has no offset",
        ),
        (
            "vtkfail-unused-array-corrupt-31c1c2f0.vtu",
            "density",
            "the point-data array \"Keys\" holds \"1Source=\"09951162777…\", of which VTK reads \
             \"1\" and then \"Source=\"099511627777\", not a number it reads",
        ),
        // `eing="raw"`: not raw appended data to VTK.
        (
            "vtkfail-appended-encoding-misspelt-afl813.vtu",
            "density",
            "not UTF-8",
        ),
        // A block size of 7 for a last block of 32 (AFL++, session 8): VTK
        // decompresses into a block-sized buffer and fails.
        (
            "vtkfail-last-block-larger-than-blocks-afl4172.vtu",
            "density",
            "last block (32 bytes) is larger than its block size (7)",
        ),
        // XML that expat finds not well-formed (mesh/xml_syntax.rs).
        (
            "vtkfail-xml-nul-byte-18249aef.vtu",
            "density",
            "byte 534 (0x00) is a character XML does not allow",
        ),
        (
            "vtkfail-xml-unquoted-attribute-2138e4c1.vtu",
            "density",
            "an attribute value without quotes",
        ),
        (
            "vtkfail-xml-attributes-run-together-5ea4cc2f.vtu",
            "density",
            "no white space before an attribute",
        ),
        (
            "vtkfail-xml-word-in-tag-afl3274.vtu",
            "density",
            "an attribute without a name",
        ),
        // A processing instruction whose target is no name (finding 84).
        (
            "vtkfail-xml-pi-target-not-a-name-180ec242.vtu",
            "density",
            "a processing instruction <?x+<xml version=\"1.0\"…> whose target is not a name",
        ),
        // The raw `AppendedData` tag, which psi-render writes anew for vtkio
        // and had not checked as written (finding 83, session 20).
        (
            "vtkfail-xml-raw-appended-tag-65a296f3.vtu",
            "density",
            "<AppendedData encoding=\"raw\"5…>: no white space before an attribute",
        ),
    ] {
        let err = mesh::from_bytes(&regression("vtu", name), false, scalar).unwrap_err();
        assert!(err.to_string().contains(needle), "{name}: {err}");
    }
    // The same in a file VTK wrote: an appended array without its offset,
    // and one written as an empty element, are checked as the others.
    let text = String::from_utf8(
        std::fs::read(seed("vtu", "two-arrays-appended-base64-zlib.vtu")).unwrap(),
    )
    .unwrap();
    let no_offset = text.replacen(r#"offset="80""#, "", 1);
    let err = mesh::from_bytes(no_offset.as_bytes(), false, "density").unwrap_err();
    assert!(
        err.to_string()
            .contains("\"pressure\" is appended but has no offset"),
        "{err}"
    );
    let start = text
        .find(r#"<DataArray type="Float32" Name="pressure""#)
        .unwrap();
    let open_end = start + text[start..].find('>').unwrap();
    let close_end = open_end + text[open_end..].find("</DataArray>").unwrap() + 12;
    let empty = format!(
        "{}/>{}",
        &text[..open_end].replacen(
            r#"type="Float32" Name="pressure""#,
            r#"type="Float33" Name="pressure""#,
            1
        ),
        &text[close_end..]
    );
    let err = mesh::from_bytes(empty.as_bytes(), false, "density").unwrap_err();
    assert!(err.to_string().contains("\"Float33\""), "{err}");
    let honest = format!("{}/>{}", &text[..open_end], &text[close_end..]);
    let m = mesh::from_bytes(honest.as_bytes(), false, "pressure").unwrap();
    let plain = mesh::from_bytes(text.as_bytes(), false, "pressure").unwrap();
    assert_eq!(m.scalars, plain.scalars);
}

#[test]
fn xml_that_is_not_well_formed_is_refused_as_expat_refuses_it() {
    let text = two_arrays_ascii();
    assert!(mesh::from_bytes(text.as_bytes(), false, "density").is_ok());
    let decl_end = text.find("?>").unwrap() + 2;
    for (file, needle) in [
        (
            format!("{text}<VTKFile/>"),
            "a second element after the root",
        ),
        (format!("{text}junk"), "text outside the root element"),
        (format!("\n{text}"), "an XML declaration not at the start"),
        (
            text.replacen("<UnstructuredGrid>", "<UnstructuredGrid>&nbsp;", 1),
            "an undefined entity &nbsp;",
        ),
        (
            text.replacen("<UnstructuredGrid>", "<UnstructuredGrid><!-- a -- b -->", 1),
            "\"--\" in a comment",
        ),
        (
            text.replacen(
                "<UnstructuredGrid>",
                "<UnstructuredGrid a=\"1\" a=\"1\">",
                1,
            ),
            "attribute a given twice",
        ),
        (
            format!(
                "{}<?xml version=\"1.0\"?>{}",
                &text[..decl_end],
                &text[decl_end..]
            ),
            "an XML declaration not at the start",
        ),
        // An error that stops quick-xml, after something else refused:
        // the file is not well-formed, whatever came before (session 23;
        // the type's refusal had been reported).
        (
            text.replacen(r#"type="Float32""#, r#"type="Foo""#, 1)
                .replacen("</Piece>", "</Pice>", 1),
            "the XML is not well-formed: ill-formed document: expected `</Piece>`",
        ),
    ] {
        let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(needle), "{needle}: {err}");
    }
    // What XML allows stays readable: comments, white space and processing
    // instructions around the root, references, single quotes, a BOM.
    let fine = text
        .replacen("<UnstructuredGrid>", "<UnstructuredGrid\n  ><!-- ok -->", 1)
        .replacen(
            "<Piece ",
            "<?psi note?><Piece data-x = 'a &amp; &#x3C; b' ",
            1,
        );
    for file in [format!("{fine}\n<!-- end -->\n"), format!("\u{feff}{fine}")] {
        let m = mesh::from_bytes(file.as_bytes(), false, "density").unwrap();
        assert_eq!(m.scalars.len(), 8);
    }
    // An entity the file's DTD declares: expat expands it and VTK reads
    // the file, so the refusal says it is psi-render's own (session 10:
    // the message had said VTK refuses it). A DTD without entities reads.
    let dtd = |subset: &str, body: &str| {
        format!(
            "{}<!DOCTYPE VTKFile [{subset}]>{}",
            &text[..decl_end],
            &text[decl_end..]
        )
        .replacen(
            "<UnstructuredGrid>",
            &format!("<UnstructuredGrid>{body}"),
            1,
        )
    };
    let err = mesh::from_bytes(
        dtd("<!ENTITY a \"ha\">", "<Foo x=\"&a;\"/>").as_bytes(),
        false,
        "density",
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("an undefined entity &a;, byte 2")
            && err.contains("which psi-render does not expand")
            && err.contains("VTK's parser would read it"),
        "{err}"
    );
    let m = mesh::from_bytes(dtd("", "<Foo/>").as_bytes(), false, "density").unwrap();
    assert_eq!(m.scalars.len(), 8);
}

#[test]
fn legacy_array_names_are_read_as_vtk_decodes_them() {
    // VTK's legacy writer stores "pressure (Pa/m2)" as
    // "pressure%20(Pa/m2)" and its reader decodes it; the name is the
    // same in every encoding, as in ParaView.
    let text = std::fs::read(seed("vtk", "spaced-name-ascii.vtk")).unwrap();
    assert!(String::from_utf8_lossy(&text).contains("pressure%20(Pa/m2) 1 8 float"));
    let want = load("vtk", "spaced-name-ascii.vtk").unwrap().scalars;
    for (target, encoding) in ENCODINGS {
        let name = format!("spaced-name-{encoding}.{target}");
        let bytes = std::fs::read(seed(target, &name)).unwrap();
        let m = mesh::from_bytes(&bytes, target == "vtk", "pressure (Pa/m2)")
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.scalars, want, "{name}");
        if target == "vtk" {
            let err = mesh::from_bytes(&bytes, true, "temperature").unwrap_err();
            assert!(
                err.to_string().contains("density, pressure (Pa/m2)"),
                "{err}"
            );
        }
    }
}

#[test]
fn structure_aware_mutants_vtk_reads_otherwise_or_not_at_all_are_refused() {
    // fuzz/vtk_mutants.py edits VTK-written files' structure (an attribute,
    // an array, a count); these mutants psi-render read while VTK 9.7.2
    // read other values or nothing (session 8).
    for (target, name, needle) in [
        // INFORMATION 0 → 1: VTK took the next section for a key and read
        // other densities (its block then reads on over the FIELD's last
        // array, to the file's end).
        (
            "vtk",
            "mutant-information-count-1-f64-m3.vtk",
            "the file ends inside a FIELD array header",
        ),
        // DATA 2 → 3: VTK read the next section's first word as the third
        // value, and its stream failed there.
        (
            "vtk",
            "mutant-information-data-count-1-i32-m2.vtk",
            "VTK reads no more of the file",
        ),
        // VTK reads a Bit array's bits, 0 and 1, as coordinates.
        ("vtu", "mutant-points-bit-1-i8-m2.vtu", "has type Bit"),
        // Field data VTK cannot read: VTK reads no cells at all.
        (
            "vtu",
            "mutant-field-tuples-1-f32-m4.vtu",
            "holds 8 bytes of 8-byte values, where NumberOfTuples × NumberOfComponents = 2",
        ),
        (
            "vtu",
            "mutant-field-ascii-base64-1-i32-m1.vtu",
            "not a number",
        ),
        // Int8 → UInt16: vtkio read 16 bytes of an 8-byte array.
        (
            "vtu",
            "mutant-appended-retyped-5-i8-m2.vtu",
            "stores 8 bytes, where its type UInt16 and its 8 values need 16",
        ),
        (
            "vtu",
            "mutant-cell-array-length-5-u32-m2.vtu",
            "its 5 values need 40",
        ),
        (
            "vtu",
            "mutant-array-without-name-1-f32-m2.vtu",
            "has no Name",
        ),
        // `long` → `bit`: VTK reads the densities as 0 and 1.
        ("vtk", "mutant-bit-scalar-1-long-m19.vtk", "is a bit array"),
        // `DATA 2` without its values: VTK read the FIELD's keyword after
        // the block as the first, and its stream failed there.
        (
            "vtk",
            "mutant-information-vector-empty-1-f32-m19.vtk",
            "VTK reads no more of the file",
        ),
        (
            "vtu",
            "mutant-field-string-1-u64-m5.vtu",
            "holds 0 strings, where NumberOfTuples × NumberOfComponents = 1",
        ),
        (
            "vtu",
            "mutant-field-appended-tuples-1-u8-m10.vtu",
            "holds 8 bytes of 8-byte values, where NumberOfTuples × NumberOfComponents = \
             2147483648",
        ),
        (
            "vtu",
            "mutant-appended-offset-past-end-5-f64-m9.vtu",
            "past the appended data",
        ),
        // Two "velocity" arrays, one of them not ASCII as it says: vtkio
        // dropped it and kept the other (a mutant of a mutant).
        (
            "vtu",
            "mutant-twin-arrays-one-dropped-1-u32-m17-m1.vtu",
            "the point-data array \"velocity\" holds \"MAAAALDoZj/I4AU9bGDf…\", not a number \
             VTK reads",
        ),
        (
            "vtu",
            "mutant-xml-declaration-1-f32-m0.vtu",
            "an XML declaration without a version",
        ),
        // Session 9. The "types" array's header gives 0 bytes: VTK reads
        // none ("not long enough"), vtkio read the byte that follows.
        (
            "vtu",
            "mutant-inline-header-short-1-f32-pf-x1-binary-m2.vtu",
            "has a header giving 0 bytes, where 1 follow it",
        ),
        // Arrays vtkio skips and VTK reads: VTK refuses the first, crashes
        // on the next three, and reads no cells of the last.
        (
            "vtu",
            "mutant-array-element-retyped-1-i32-pf-x3-binary-m1.vtu",
            "\"labels\" holds 12 bytes of 8-byte values, where NumberOfPoints",
        ),
        (
            "vtu",
            "mutant-string-array-too-few-1-long-pd-x3-ascii-m1.vtu",
            "\"labels\" holds 3 strings, where NumberOfPoints × NumberOfComponents = 4",
        ),
        (
            "vtu",
            "mutant-string-byte-not-short-1-u32-pd-x3-ascii-m10.vtu",
            "holds \"2147483648\", not a byte VTK reads",
        ),
        (
            "vtu",
            "mutant-unread-offset-negative-5-i16-pd-x3-app-b64-m8.vtu",
            "has an offset that is not a byte count",
        ),
        (
            "vtu",
            "mutant-field-string-compressed-1-i8-pd-x2-zlib-be-m10-m2.vtu",
            "\"TimeValue\" holds 0 strings",
        ),
        // A cell-data FIELD array of 0 tuples (and a doubled METADATA
        // line): VTK silently stops reading arrays there, and had none of
        // the point data.
        (
            "vtk",
            "mutant-field-zero-tuples-1-i64-pd-x1-v42-asc-m0-m0.vtk",
            "the FIELD array \"quality\" has 1 components of 0 tuples",
        ),
        // A compressed field-data String array whose block list claims a
        // byte more than its base64 holds: the check of arrays vtkio skips
        // sliced past the decoded blocks and panicked (AFL++, session 9;
        // caught, as "the VTK reader gave up").
        (
            "vtu",
            "field-string-blocks-shorter-than-header-x4-zlib.vtu",
            "the field-data array \"note\" ends before the compressed blocks its header gives",
        ),
        // A fuzzed `header_type="UInt48"`: VTK refuses it.
        (
            "vtu",
            "header-type-uint48-1d65a815.vtu",
            "header_type \"UInt48\" is not UInt32 or UInt64",
        ),
        // Multi-piece files whose pieces declare other arrays: VTK reads
        // every piece into the first piece's arrays, by position (it read
        // the Float32 densities' bits as Int32s; it crashed on the extra
        // "velocity").
        (
            "vtu",
            "mutant-piece-retyped-p2-appended-m204.vtu",
            "piece 2 declares other arrays than the first piece (its \"density\" is \
             Float32 where the first piece's is Int32)",
        ),
        (
            "vtu",
            "mutant-piece-extra-array-p2-appended-lz4-m34.vtu",
            "(\"velocity\" where the first piece has \"labels\")",
        ),
        // GUI_HIDE's DATA 1 → 2147483648: VTK's `>>` into an int fails, and
        // VTK then reads nothing more (it had no density).
        (
            "vtk",
            "mutant-information-int-overflow-meta-v42-asc-m63.vtk",
            "VTK reads no more of the file",
        ),
        // A blank line between SCALARS and LOOKUP_TABLE in a binary file:
        // VTK skips it; vtkio read the densities a byte out of place.
        (
            "vtk",
            "mutant-blank-line-before-lookup-table-5-i64-v51-bin-m15.vtk",
            "2 line ends within SCALARS and its LOOKUP_TABLE line",
        ),
        // A meshio-written file with its CELL_DATA line doubled: VTK fails
        // at the second ("Unsupported cell attribute type") and reads no
        // more arrays.
        (
            "vtk",
            "mutant-cell-data-twice-meshio-float32-vtk42-bin-m35.vtk",
            "an attribute keyword",
        ),
        // `LOOKUP_TABLE l\x81okup_table` before binary densities: vtkio read
        // the line as the values (AFL++, session 9).
        (
            "vtk",
            "afl-lookup-table-name-not-ascii-4520.vtk",
            "has a byte that is not ASCII",
        ),
        // A METADATA block without its blank line, binary values after it:
        // VTK ends the block at the line starting with a NUL byte and meets
        // the next METADATA as a keyword (libFuzzer, session 9).
        (
            "vtk",
            "libfuzzer-metadata-ended-by-binary-2474844.vtk",
            "found \"METADATA\" where an attribute keyword belongs",
        ),
        // `GLOBAL_IDS gids vtkIdType` → `string`: VTK reads it out of step.
        (
            "vtk",
            "mutant-global-ids-string-1-f64-pd-x5-v42-asc-m19.vtk",
            "a GLOBAL_IDS array of type string, which VTK does not read as numbers",
        ),
        // `COLOR_SCALARS density` → `LOOKUP_TABLE density`: a color table,
        // whose RGBA bytes vtkio gave as the point array "density".
        (
            "vtk",
            "mutant-lookup-table-as-scalar-1-u8-pd-x2-v51-bin-m8.vtk",
            "no point-data array named \"density\"",
        ),
    ] {
        let err =
            mesh::from_bytes(&regression(target, name), target == "vtk", "density").unwrap_err();
        assert!(err.to_string().contains(needle), "{name}: {err}");
    }
}

#[test]
fn multi_piece_files_read_as_one_mesh_and_their_pieces_must_agree() {
    // Written by VTK 9.7.2 in 2 and 3 pieces (fuzz/vtk_variants.py), with
    // String arrays of points, cells and the data set. VTK's writer asks
    // its input for each piece, and a grid in memory gives all of itself:
    // each piece holds the 5 tetrahedra, and VTK reads them all (the
    // differential: the same mesh).
    for (name, pieces) in [
        ("vtk-pieces-5-f32-pf-x4-binary-p2.vtu", 2),
        ("vtk-pieces-5-f64-pd-x2-app-raw-zlib-p3.vtu", 3),
        ("vtk-pieces-5-i32-pf-x3-ascii-p2.vtu", 2),
        ("vtk-pieces-5-f32-pd-x4-lz4-p3.vtu", 3),
    ] {
        let m = load("vtu", name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.tets.len(), 5 * pieces, "{name}");
        assert_eq!(
            m.tets[..5],
            m.tets[5..10]
                .iter()
                .map(|t| t.map(|v| v - 8))
                .collect::<Vec<_>>()[..],
            "{name}"
        );
    }
    // The last piece's density retyped: refused, whichever array is the
    // scalar.
    let text = std::fs::read_to_string(seed("vtu", "vtk-pieces-5-i32-pf-x3-ascii-p2.vtu")).unwrap();
    let tag = r#"<DataArray type="Int32" Name="density""#;
    let last = text.rfind(tag).unwrap();
    assert_ne!(text.find(tag), Some(last));
    let retyped = format!(
        "{}{}{}",
        &text[..last],
        tag.replace("Int32", "Float64"),
        &text[last + tag.len()..]
    );
    let err = mesh::from_bytes(retyped.as_bytes(), false, "density").unwrap_err();
    assert!(
        err.to_string().contains(
            "piece 2 declares other arrays than the first piece (its \"density\" is Float64 \
             where the first piece's is Int32)"
        ),
        "{err}"
    );
}

#[test]
fn grids_without_cells_are_refused_as_such_in_every_encoding() {
    // Written by VTK (tests/data/make_vtk_meshes.py): VTK writes an empty
    // compressed array as 0 blocks, which vtkio cannot read, and a legacy
    // grid without cells without a CELLS section, which vtkio cannot parse;
    // the message says what the file holds, not how vtkio fails on it.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data");
    for grid in ["vtk-no-cells", "vtk-empty"] {
        for encoding in [
            "-ascii.vtu",
            "-binary-zlib.vtu",
            "-appended-raw.vtu",
            ".vtk",
        ] {
            let path = dir.join(format!("{grid}{encoding}"));
            let err = mesh::read(&path, "density").unwrap_err();
            assert!(
                err.to_string().contains("the mesh has no cells"),
                "{}: {err}",
                path.display()
            );
        }
    }
}

#[test]
fn legacy_sections_vtkio_does_not_know_are_read_past() {
    // VTK-written files (fuzz/vtk_variants.py) with cell global ids before
    // the point data, point global and pedigree ids, texture coordinates,
    // a 6-component tensor (TENSORS6), edge flags and the density's own
    // lookup table. vtkio 0.7 stopped at GLOBAL_IDS without a word (the
    // point data were missing) and failed on TENSORS6; every encoding now
    // reads the densities of the .vtu VTK wrote from the same mesh.
    let want = load("vtu", "vtk-ids-5-f32-pf-x5-binary.vtu").unwrap();
    for name in [
        "vtk-ids-5-f32-pf-x5-v42-asc",
        "vtk-ids-5-f32-pf-x5-v42-bin",
        "vtk-ids-5-f32-pf-x5-v51-asc",
        "vtk-ids-5-f32-pf-x5-v51-bin",
    ] {
        let text = std::fs::read(seed("vtk", name)).unwrap();
        for keyword in ["GLOBAL_IDS", "PEDIGREE_IDS", "TENSORS6", "EDGE_FLAGS"] {
            assert!(
                text.windows(keyword.len()).any(|w| w == keyword.as_bytes()),
                "{name}: {keyword}"
            );
        }
        let m = load("vtk", name).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.tets, want.tets, "{name}");
        // VTK's ASCII legacy writer keeps 6 significant digits.
        let tolerance = if name.ends_with("asc") { 5e-6 } else { 0.0 };
        for (a, b) in m.scalars.iter().zip(&want.scalars) {
            assert!((a - b).abs() <= tolerance * b.abs(), "{name}: {a} vs {b}");
        }
    }
}

#[test]
fn thousands_of_arrays_and_pieces_are_read_in_linear_time() {
    // The reader's own bookkeeping compared every array with every other
    // one of its piece, and every piece's arrays with every array: a 5 MB
    // `.vtu` of 2 × 30,000 small arrays took 19.3 s (release build) before,
    // 0.22 s after (session 9). Here 40,000 arrays and 2,000 pieces: the
    // debug build takes about 2.5 s; the quadratic code took 13 s for half
    // the arrays, and four times that for these.
    let text = two_arrays_ascii();
    let at = text.find("<PointData").unwrap();
    let at = at + text[at..].find('>').unwrap() + 1;
    let values = "0.1 0.2 0.3 0.4 0.5 0.6 0.7 0.8";
    let arrays: String = (0..40_000)
        .map(|i| {
            format!(
                "<DataArray type=\"Float32\" Name=\"a{i}\" format=\"ascii\">{values}</DataArray>\n"
            )
        })
        .collect();
    let many = format!("{}{arrays}{}", &text[..at], &text[at..]);
    let start = std::time::Instant::now();
    let m = mesh::from_bytes(many.as_bytes(), false, "density").unwrap();
    assert_eq!(m.scalars.len(), 8);
    let piece_at = text.find("<Piece").unwrap();
    let piece_end = text.find("</Piece>").unwrap() + "</Piece>".len();
    let pieces = format!(
        "{}{}{}",
        &text[..piece_at],
        text[piece_at..piece_end].repeat(2_000),
        &text[piece_end..]
    );
    let m = mesh::from_bytes(pieces.as_bytes(), false, "density").unwrap();
    assert_eq!(m.scalars.len(), 8 * 2_000);
    // The same number of appended arrays (all at offset 0: 8 floats after
    // their byte count), whose header check also searched every array by
    // name: 2.4 s for 30,000 in the release build before, 0.15 s after.
    let block = {
        use base64::Engine as _;
        let mut bytes = 32u32.to_le_bytes().to_vec();
        for v in [0.1f32, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7, 0.8] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        base64::engine::general_purpose::STANDARD.encode(bytes)
    };
    let appended: String = (0..40_000)
        .map(|i| {
            format!(
                "<DataArray type=\"Float32\" Name=\"b{i}\" format=\"appended\" offset=\"0\"/>\n"
            )
        })
        .collect();
    // Uncompressed (the root names zlib, as VTK writes even ASCII files).
    let text = text.replace(r#" compressor="vtkZLibDataCompressor""#, "");
    let at = text.find("<PointData").unwrap();
    let at = at + text[at..].find('>').unwrap() + 1;
    let end = text.rfind("</VTKFile>").unwrap();
    let with_appended = format!(
        "{}{appended}{}<AppendedData encoding=\"base64\">_{block}</AppendedData>\n{}",
        &text[..at],
        &text[at..end],
        &text[end..]
    );
    let m = mesh::from_bytes(with_appended.as_bytes(), false, "density").unwrap();
    assert_eq!(m.scalars.len(), 8);
    let took = start.elapsed();
    assert!(took.as_secs_f64() < 20.0, "{took:?}");
}

/// What vtkio's XML reader refuses is said in words, on one line of at
/// most a few hundred characters: vtkio prints its errors in Rust's debug
/// notation ("Deserialization error: InvalidXml(IllFormed(MismatchedEndTag
/// { … }))"), and quotes whatever text its deserializer met (a fuzzed
/// corpus file's message ran to 131,676 characters, session 17).
#[test]
fn what_vtkio_refuses_is_said_in_words_on_one_short_line() {
    let ascii = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vtk-ascii.vtu"),
    )
    .unwrap();
    let after = |name: &str, insert: &str| -> String {
        let at = ascii.find(&format!("Name=\"{name}\"")).unwrap();
        let at = at + ascii[at..].find('>').unwrap() + 1;
        format!("{}{insert}{}", &ascii[..at], &ascii[at..])
    };
    let refused = |xml: &str| mesh::from_bytes(xml.as_bytes(), false, "density").unwrap_err();
    let types = ascii.find("Name=\"types\"").unwrap();
    let from = ascii[..types].rfind("<DataArray").unwrap();
    let to = types + ascii[types..].find("</DataArray>").unwrap() + "</DataArray>".len();
    let without_types = format!("{}{}", &ascii[..from], &ascii[to..]);
    for (xml, says) in [
        (
            ascii.replacen("</PointData>", "</Cells>", 1),
            "the XML is not well-formed: ill-formed document: expected `</PointData>`, \
             but `</Cells>` was found",
        ),
        (
            after("connectivity", " 1x "),
            "the array \"connectivity\" holds \"1x\", of which VTK reads \"1\" and then \"x\", \
             not a number it reads (VTK cannot read the file)",
        ),
        (
            ascii.replacen("0 0 0 1 0 0", "0 0 0 1 0 x", 1),
            "the Points array holds \"x\", not a number VTK reads (VTK cannot read the file)",
        ),
        (
            after("types", &format!(" 256 {} ", "9".repeat(50))),
            "the array \"types\" holds \"99999999999999999999…\", which VTK cannot read as a \
             UInt8 value (-32768 to 32767) (VTK cannot read the file)",
        ),
        (
            after("offsets", &format!(" {} ", "x".repeat(50))),
            &format!(
                "the array \"offsets\" holds \"{}…\", not a number VTK reads",
                "x".repeat(20)
            ),
        ),
        // A point array vtkio drops (it reads the rest of the file).
        (
            after("density", " 1x "),
            "the point-data array \"density\" holds \"1x\", of which VTK reads \"1\" and then \
             \"x\", not a number it reads (VTK cannot read the file)",
        ),
        // A reference in the data: VTK reads it as the bytes it is
        // (finding 87).
        (
            after("density", " &#49;x "),
            "the array \"density\" has a character or entity reference inside its data",
        ),
        (
            after("connectivity", " &#49;x "),
            "the array \"connectivity\" has a character or entity reference inside its data",
        ),
        (
            after("offsets", " -4 "),
            "the cells' connectivity, offsets or types hold a value out of range",
        ),
        (
            without_types,
            "its elements are not those of a VTK XML file: Cells data arrays must contain \
             three DataArrays",
        ),
    ] {
        let e = refused(&xml).to_string();
        assert!(e.contains(says), "{e}");
        assert!(!e.contains("error: "), "{e}");
    }
    let quoting = regression("vtu", "message-quotes-131676-characters-3dec7239");
    let e = mesh::from_bytes(&quoting, false, "density")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("its elements are not those of a VTK XML file: invalid type: string"),
        "{e}"
    );
    assert!(e.contains(" characters) … "), "{e}");
    assert!(e.chars().count() < 500 && !e.contains('\n'), "{e}");
}

/// A field-data array that holds no values is read as it is, at once,
/// however many components it declares: on this 9 kB file (a `Float32`
/// field array of 2³¹ − 1 components and 0 tuples beside the test mesh),
/// VTK 9.7.2 spent 428 s and 17 GB and aborted on an uncaught
/// `std::length_error` (session 19; `docs/upstream.md`, vtk-4).
#[test]
fn a_field_array_of_no_values_is_read_at_once_whatever_components_it_declares() {
    let bytes = regression(
        "vtu",
        "vtkabort-field-data-2147483647-components-528dfaa1.vtu",
    );
    let start = std::time::Instant::now();
    let m = mesh::from_bytes(&bytes, false, "density").unwrap();
    let took = start.elapsed();
    assert_eq!((m.points.len(), m.tets.len()), (40, 170));
    assert!(took.as_secs_f64() < 5.0, "{took:?}");
}

/// A UTF-8 byte-order mark changes nothing of what is read: quick-xml
/// counts its positions after the mark, and every edit made by position
/// (the arrays holding more values than VTK reads cut to those) fell 3
/// bytes off, so such a file was refused where VTK 9.7.2 reads it
/// (finding 77, session 19: a fuzzed file whose `types` held 2 values for
/// 1 cell). A second mark VTK's parser refuses, as psi-render does.
#[test]
fn a_byte_order_mark_changes_nothing_of_what_is_read() {
    const BOM: &str = "\u{feff}";
    let ascii = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/vtk-ascii.vtu"),
    )
    .unwrap();
    let read = |xml: &str| mesh::from_bytes(xml.as_bytes(), false, "density");
    let at = ascii.find("Name=\"density\"").unwrap();
    let end = at + ascii[at..].find("</DataArray>").unwrap();
    let extra = format!("{} 0.5 {}", &ascii[..end], &ascii[end..]);
    for xml in [&ascii, &extra] {
        let want = read(xml).unwrap();
        let got = read(&format!("{BOM}{xml}")).unwrap();
        assert_eq!(
            (&got.points, &got.tets, &got.scalars),
            (&want.points, &want.tets, &want.scalars)
        );
    }
    let e = read(&format!("{BOM}{BOM}{ascii}")).unwrap_err().to_string();
    assert!(e.contains("a second byte-order mark"), "{e}");
    let fuzzed = regression("vtu", "vtkreads-bom-and-excess-types-e11f12aa.vtu");
    let m = mesh::from_bytes(&fuzzed, false, "density").unwrap();
    assert_eq!((m.points.len(), m.tets.len()), (5, 1));
}

#[test]
fn a_root_without_byte_order_is_read_in_little_endian_order_as_vtk_reads_it() {
    // Session 22: vtkio wants a `byte_order` and psi-render refused a file
    // without one ("missing field `@byte_order`"), or with an empty one;
    // VTK 9.7.2 reads both in its machine's order, little-endian on
    // x86-64, and refuses any value other than `LittleEndian` and
    // `BigEndian`. Binary, compressed and raw appended arrays alike.
    for name in [
        "tiny-binary.vtu",
        "tiny-zlib.vtu",
        "two-arrays-appended-raw.vtu",
        "two-arrays-appended-raw-uint64-zlib.vtu",
    ] {
        let bytes = std::fs::read(seed("vtu", name)).unwrap();
        let read = |order: &[u8]| {
            let edited = replace_once(&bytes, br#" byte_order="LittleEndian""#, order);
            mesh::from_bytes(&edited, false, "density")
        };
        let whole = read(br#" byte_order="LittleEndian""#).unwrap();
        for order in [&b""[..], br#" byte_order="""#] {
            let mesh = read(order).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(mesh.points, whole.points, "{name}");
            assert_eq!(mesh.tets, whole.tets, "{name}");
            assert_eq!(mesh.scalars, whole.scalars, "{name}");
        }
        for order in [&br#" byte_order=" ""#[..], br#" byte_order="littleendian""#] {
            let err = read(order).unwrap_err().to_string();
            assert!(
                err.contains("expected `BigEndian` or `LittleEndian`"),
                "{name}: {err}"
            );
        }
    }
}

/// `bytes` with the first `old` replaced by `new`, which must be there.
fn replace_once(bytes: &[u8], old: &[u8], new: &[u8]) -> Vec<u8> {
    let at = (bytes.windows(old.len()))
        .position(|w| w == old)
        .expect("the text to replace");
    [&bytes[..at], new, &bytes[at + old.len()..]].concat()
}

#[test]
fn white_space_inside_the_base64_of_an_array_vtkio_skips_is_refused_as_vtk_misreads_it() {
    // Finding 85 (session 22): the arrays vtkio skips were counted with
    // their base64 white space skipped, which VTK 9.7.2's decoder does
    // not skip: a space or line break inside a field, `String` or cell
    // `String` array's text made VTK crash, refuse the file or read no
    // cells of it (`fuzz/vtk_edits.py base64-space`, 880 files: of the
    // 778 psi-render read, VTK crashed on 283 and refused or read no
    // cells of 376; a compressed one it never read).
    for name in [
        "vtkcrash-space-in-string-array-base64-0a1a17e2.vtu",
        "vtkcrash-line-break-in-lz4-string-array-08ebafbb.vtu",
        "vtkfail-line-break-in-field-array-header-14b13460.vtu",
        "vtkfail-space-in-field-string-array-base64-fbbf55f6.vtu",
    ] {
        assert_refused_saying(name, "has white space in its base64 text");
    }
    // At every place of a cell `String` array's text, and not after it.
    let bytes = std::fs::read(seed("vtu", "vtk-pieces-5-f32-pf-x4-binary-p2.vtu")).unwrap();
    let text = b"FwAAAG4wAG4xbjEAbjJuMm4yAG4zAG40bjQA";
    let at = bytes.windows(text.len()).position(|w| w == text).unwrap();
    let with = |i: usize, space: &[u8]| [&bytes[..at + i], space, &bytes[at + i..]].concat();
    for i in 1..text.len() {
        for space in [&b" "[..], b"\n", b"\t", b"\r\n"] {
            let err = mesh::from_bytes(&with(i, space), false, "density").unwrap_err();
            assert!(err.to_string().contains("white space"), "{i}: {err}");
        }
    }
    for i in [0, text.len()] {
        mesh::from_bytes(&with(i, b" \n "), false, "density").unwrap();
    }
}

#[test]
fn an_empty_name_on_point_or_cell_data_is_refused_as_vtk_refuses_it() {
    // Finding 86 (session 22): VTK 9.7.2 reads nothing of a file one of
    // whose point- or cell-data arrays has `Name=""` (40 of 40 such files,
    // every encoding), and psi-render read those whose empty-named array
    // was not the scalar. An empty field-data name, and a name of white
    // space, VTK reads.
    assert_refused_saying(
        "vtkfail-empty-point-data-name-e829313e.vtu",
        "has an empty Name",
    );
    for name in [
        "two-arrays-ascii.vtu",
        "two-arrays-appended-raw.vtu",
        "two-arrays-lz4.vtu",
    ] {
        let bytes = std::fs::read(seed("vtu", name)).unwrap();
        for array in ["pressure", "quality"] {
            let old = format!(r#"Name="{array}""#);
            let empty = replace_once(&bytes, old.as_bytes(), br#"Name="""#);
            let err = mesh::from_bytes(&empty, false, "density").unwrap_err();
            assert!(
                err.to_string().contains("has an empty Name"),
                "{name}: {err}"
            );
            let space = replace_once(&bytes, old.as_bytes(), br#"Name=" ""#);
            mesh::from_bytes(&space, false, "density").unwrap_or_else(|e| panic!("{name}: {e}"));
        }
    }
}

#[test]
fn counts_with_white_space_around_them_are_read_as_vtk_reads_them() {
    // Session 22: VTK reads `NumberOfPoints="       8"` (a fixed-width
    // writer's, Fortran's `I8`) as 8, and vtkio refused it ("invalid digit
    // found in string"): 88 files with white space before or after a
    // count or offset, all of which VTK 9.7.2 read. Session 23: `+8`,
    // `8x`, `8.5`, `+8e3` too (238 probe files read, all as VTK reads
    // them).
    for name in [
        "two-arrays-ascii.vtu",
        "two-arrays-appended-base64-zlib.vtu",
        "two-arrays-appended-raw.vtu",
        "two-arrays-zlib.vtu",
    ] {
        let bytes = std::fs::read(seed("vtu", name)).unwrap();
        let whole = mesh::from_bytes(&bytes, false, "density").unwrap();
        let text = String::from_utf8_lossy(&bytes);
        for key in [
            "NumberOfPoints",
            "NumberOfCells",
            "NumberOfComponents",
            "offset",
        ] {
            let Some(at) = text.find(&format!(r#" {key}=""#)) else {
                continue;
            };
            let start = at + key.len() + 3;
            let end = start + text[start..].find('"').unwrap();
            // And what else VTK's stream reads as the number (session 23):
            // a sign, and text after the digits.
            for (lead, trail) in [
                ("       ", ""),
                ("", " "),
                ("\t", "\n"),
                (" ", "  "),
                ("+", ""),
                ("", "x"),
                ("", ".5"),
                ("+", "e3"),
            ] {
                let edited = [
                    &bytes[..start],
                    lead.as_bytes(),
                    &bytes[start..end],
                    trail.as_bytes(),
                    &bytes[end..],
                ]
                .concat();
                let mesh = mesh::from_bytes(&edited, false, "density")
                    .unwrap_or_else(|e| panic!("{name} {key} {lead:?} {trail:?}: {e}"));
                assert_eq!(mesh.points, whole.points, "{name} {key}");
                assert_eq!(mesh.tets, whole.tets, "{name} {key}");
                assert_eq!(mesh.scalars, whole.scalars, "{name} {key}");
            }
        }
    }
}

#[test]
fn markup_or_a_reference_inside_inline_data_is_refused_as_vtk_reads_the_bytes() {
    // Finding 87 (session 22): VTK 9.7.2 reads inline data from the file's
    // bytes after the start tag, not as XML, so a comment, processing
    // instruction, CDATA section or reference inside them was read as
    // data: VTK refused the file or read other values (`0.&#56;` as 0),
    // where psi-render read them as XML. After the data they are harmless.
    for (name, says) in [
        (
            "vtkfail-comment-inside-ascii-data-00602afd.vtu",
            "has a comment inside its data",
        ),
        (
            "vtkdiff-reference-inside-base64-data-3524d2a8.vtu",
            "has a character or entity reference inside its data",
        ),
        (
            "vtkdiff-reference-inside-ascii-value-ffad85f0.vtu",
            "has a character or entity reference inside its data",
        ),
    ] {
        assert_refused_saying(name, says);
    }
    let bytes = std::fs::read(seed("vtu", "tiny-ascii.vtu")).unwrap();
    let data = b"0.1 0.2 0.3 0.4 0.5 0.6\n          0.7 0.8";
    let whole = mesh::from_bytes(&bytes, false, "density").unwrap();
    let with = |new: &[u8]| mesh::from_bytes(&replace_once(&bytes, data, new), false, "density");
    for markup in [&b"<!-- c -->"[..], b"<?p x?>", b"<![CDATA[]]>"] {
        let before = with(&[markup, &data[..]].concat()).unwrap_err().to_string();
        assert!(before.contains("inside its data"), "{before}");
        let within = [&data[..8], markup, &data[8..]].concat();
        let err = with(&within).unwrap_err().to_string();
        assert!(err.contains("inside its data"), "{err}");
        let after = with(&[&data[..], markup].concat()).unwrap();
        assert_eq!(after.scalars, whole.scalars);
    }
}

#[test]
fn elements_vtk_takes_for_arrays_and_prefixed_names_are_refused_as_vtk_refuses_them() {
    // Finding 88 (session 22): VTK 9.7.2 takes every element of point,
    // cell and field data for an array and the one element of `Points`
    // for the points, and refuses a file with any other there; vtkio
    // skips them. And VTK reads names as written, where quick-xml and
    // vtkio take `<x:DataArray>` for a `DataArray` (VTK skipped it).
    assert_refused_saying(
        "vtkfail-unknown-element-in-point-data-79c19b6b.vtu",
        "<PointData> holds a <Foo> element",
    );
    assert_refused_saying(
        "vtkfail-information-key-in-points-c4d3bd1f.vtu",
        "<Points> holds a <InformationKey> element",
    );
    assert_refused_saying(
        "vtkdiff-prefixed-data-array-8d76c5ec.vtu",
        "has a namespace prefix",
    );
    // Elsewhere VTK skips such an element, and a prefixed attribute
    // neither reads (a schema location).
    let bytes = std::fs::read(seed("vtu", "tiny-ascii.vtu")).unwrap();
    for (old, new) in [
        (&b"<Cells>"[..], &b"<Cells><Foo/>"[..]),
        (b"<Piece ", b"<Foo/><Piece "),
        (
            b"<VTKFile ",
            b"<VTKFile xmlns:xsi=\"x\" xsi:schemaLocation=\"y\" ",
        ),
    ] {
        let edited = replace_once(&bytes, old, new);
        mesh::from_bytes(&edited, false, "density").unwrap();
    }
}

#[test]
fn a_root_without_type_and_appended_data_without_encoding_are_read_as_vtk_reads_them() {
    // Session 22: vtkio wants the root's `type` and the appended data's
    // `encoding`; VTK 9.7.2 reads the data set by its element and the
    // appended data as base64 without them (an attribute-deletion probe:
    // 8 such files, every one read by VTK, refused by psi-render).
    for (name, attribute) in [
        ("tiny-ascii.vtu", &br#" type="UnstructuredGrid""#[..]),
        ("tiny-zlib.vtu", br#" type="UnstructuredGrid""#),
        (
            "two-arrays-appended-base64-zlib.vtu",
            br#" type="UnstructuredGrid""#,
        ),
        (
            "two-arrays-appended-base64-zlib.vtu",
            br#" encoding="base64""#,
        ),
    ] {
        let bytes = std::fs::read(seed("vtu", name)).unwrap();
        let whole = mesh::from_bytes(&bytes, false, "density").unwrap();
        let without = replace_once(&bytes, attribute, b"");
        let mesh =
            mesh::from_bytes(&without, false, "density").unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(mesh.points, whole.points, "{name}");
        assert_eq!(mesh.scalars, whole.scalars, "{name}");
    }
}

#[test]
fn files_are_read_as_far_as_vtk_parses_them_as_xml() {
    // VTK's parser stops at the file's first "<AppendedData" and ends the
    // document there itself (finding 89, session 23): VTK 9.7.2 refused
    // every file below that psi-render read, 298 of a probe's files.
    let seeds = ["two-arrays-appended-base64-zlib.vtu", "tiny-ascii.vtu"];
    for name in seeds {
        let plain = std::fs::read(seed("vtu", name)).unwrap();
        let text = String::from_utf8(plain.clone()).unwrap();
        let reference = mesh::from_bytes(&plain, false, "density").unwrap();
        let grid = text.find("<UnstructuredGrid").unwrap();
        let points = text.find("<Points>").unwrap();
        let mut refused = vec![];
        for mark in [
            "<!-- <AppendedData -->",
            "<?x <AppendedData?>",
            "<AppendedDataX/>",
        ] {
            for at in [grid, points] {
                refused.push((format!("{}{mark}{}", &text[..at], &text[at..]), at));
            }
        }
        // A comment without the name, or with it after the data set, the
        // appended data VTK stops at: VTK reads those as psi-render does.
        let fine = text.replacen("<Points>", "<!-- <Appended -->\n<Points>", 1);
        assert_reads_as(fine.as_bytes(), "density", &reference, name);
        if let Some(appended) = text.find("<AppendedData") {
            let end = text.find("</AppendedData>").unwrap() + "</AppendedData>".len();
            let element = &text[appended..end];
            let rest = format!("{}{}", &text[..appended], &text[end..]);
            // Before the data set, and inside it.
            refused.push((format!("{}{element}{}", &rest[..grid], &rest[grid..]), grid));
            refused.push((
                format!("{}{element}{}", &rest[..points], &rest[points..]),
                points,
            ));
            let tag_end = appended + text[appended..].find('>').unwrap();
            refused.push((
                format!("{} x=\">\"{}", &text[..tag_end], &text[tag_end..]),
                appended,
            ));
            // After the start tag VTK parses nothing: what is there is
            // psi-render's reader's to refuse, and it says so.
            for junk in ["<a></b>", "&nbsp;", "</VTKFile>"] {
                let file = format!("{}{junk}{}", &text[..end], &text[end..]);
                let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
                assert!(
                    err.to_string()
                        .contains("the XML after the appended data's start tag is not well-formed"),
                    "{junk}: {err}"
                );
            }
            let comment = format!("{}<!-- <AppendedData -->{}", &text[..end], &text[end..]);
            assert_reads_as(comment.as_bytes(), "density", &reference, "comment after");
        }
        for (file, at) in refused {
            let at = at + file[at..].find("<AppendedData").unwrap();
            let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
            assert!(
                err.to_string().contains(&format!(
                    "the first \"<AppendedData\" in the file (byte {at})"
                )) && err.to_string().contains("VTK's XML parser stops there"),
                "{name}: {err}"
            );
        }
    }
    // The probe's files kept as regressions, each of a kind VTK refused.
    for (name, says) in [
        (
            "vtkfail-appended-data-before-grid-327cab68.vtu",
            "starts an AppendedData element before the UnstructuredGrid element",
        ),
        (
            "vtkfail-gt-in-appended-data-tag-a721e1f9.vtu",
            "starts an AppendedData element with '>' in an attribute value",
        ),
        (
            "vtkfail-appended-data-name-in-comment-30ec9a3d.vtu",
            "is in a comment",
        ),
        (
            "vtkfail-appended-data-name-in-pi-88916626.vtu",
            "is in a processing instruction",
        ),
        (
            "vtkfail-appended-data-x-element-in-cells-037ddc4b.vtu",
            "is in the name of another element",
        ),
    ] {
        assert_refused_saying(name, says);
    }
}

#[test]
fn field_array_sizes_are_read_as_vtk_reads_them() {
    // VTK reads a field array's NumberOfTuples and NumberOfComponents with
    // a stream: no number is 0 tuples (the array read empty, whatever it
    // holds) and 1 component, `2x` is 2, and 0 components are 1. VTK 9.7.2
    // read each such file (session 23), where psi-render had said VTK
    // reads nothing of them (13 of 13 as VTK read them); it crashed on or
    // read nothing of negative sizes.
    let plain = mesh::from_bytes(one_tet("", "").as_bytes(), false, "density").unwrap();
    let field = |attrs: &str, ty: &str, data: &str| {
        format!(
            "<FieldData><Array type=\"{ty}\" Name=\"f\" {attrs} format=\"ascii\">{data}</Array>\
             </FieldData>"
        )
    };
    for (attrs, ty, data) in [
        ("", "Float64", "1.5"),
        ("NumberOfTuples=\"\"", "Float64", "1.5"),
        ("NumberOfTuples=\"x\"", "Float64", "1.5"),
        ("NumberOfTuples=\"99999999999999999999\"", "Float64", "1.5"),
        ("NumberOfTuples=\"2x\"", "Float64", "1.5 2.5"),
        ("NumberOfTuples=\"+1\"", "Float64", "1.5"),
        ("NumberOfTuples=\"1.9\"", "Float64", "1.5"),
        (
            "NumberOfTuples=\"1\" NumberOfComponents=\"0\"",
            "Float64",
            "1.5",
        ),
        (
            "NumberOfTuples=\"1\" NumberOfComponents=\"x\"",
            "Float64",
            "1.5",
        ),
        ("", "String", "104 105 0 106 0"),
    ] {
        let file = one_tet("", &field(attrs, ty, data));
        assert_reads_as(file.as_bytes(), "density", &plain, &file);
    }
    for (attrs, says) in [
        ("NumberOfTuples=\"-1\"", "has a negative NumberOfTuples"),
        (
            "NumberOfTuples=\"1\" NumberOfComponents=\"-1\"",
            "has a negative NumberOfTuples",
        ),
        // One value, where 3 are wanted (VTK read no cells of it).
        ("NumberOfTuples=\"3.0\"", "holds 1 numbers"),
    ] {
        let file = one_tet("", &field(attrs, "Float64", "1.5"));
        let err = mesh::from_bytes(file.as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(says), "{attrs}: {err}");
    }
}

#[test]
fn legacy_nan_and_infinity_are_refused_saying_vtk_reads_them() {
    // VTK's legacy reader reads `nan`, `inf` and `infinity` in any case
    // and with a sign (VTK 9.7.2, session 23: 13 words, in a coordinate
    // and a scalar); vtkio 0.7's parser stops at them. Words that only
    // begin so VTK does not read either.
    let text = std::fs::read_to_string(seed("vtk", "tiny-ascii.vtk")).unwrap();
    for (word, says) in [
        ("nan", "found \"nan\", which VTK reads as NaN or ±∞"),
        (
            "-Infinity",
            "found \"-Infinity\", which VTK reads as NaN or ±∞",
        ),
        ("+INF", "found \"+INF\", which VTK reads as NaN or ±∞"),
        (
            "nan(1)",
            "found \"nan(1)\" where a number of the array's type belongs",
        ),
        (
            "infx",
            "found \"infx\" where a number of the array's type belongs",
        ),
    ] {
        let file = text.replacen("0.1 0.2 0.3", &format!("0.1 {word} 0.3"), 1);
        assert_ne!(file, text);
        let err = mesh::from_bytes(file.as_bytes(), true, "density").unwrap_err();
        assert!(err.to_string().contains(says), "{word}: {err}");
    }
}

#[test]
fn a_gt_in_an_inline_array_s_attribute_is_refused_as_vtk_misreads_it() {
    // VTK reads an inline array's data from the first '>' after its start
    // tag begins (finding 90, session 23: VTK 9.7.2 refused or crashed on
    // every such file of 10 seeds). XML allows '>' in a value: elsewhere
    // it is read as written.
    for name in ["tiny-ascii.vtu", "tiny-binary.vtu", "tiny-zlib.vtu"] {
        let plain = std::fs::read(seed("vtu", name)).unwrap();
        let reference = mesh::from_bytes(&plain, false, "density").unwrap();
        let text = String::from_utf8(plain).unwrap();
        for (tag, refused) in [
            ("<DataArray type=\"Float32\" Name=\"density\"", true),
            ("<DataArray type=\"Int64\" Name=\"connectivity\"", true),
            ("<PointData", false),
            ("<Piece", false),
        ] {
            let file = text.replacen(tag, &format!("{tag} x=\"a>b\""), 1);
            assert_ne!(file, text, "{tag}");
            match mesh::from_bytes(file.as_bytes(), false, "density") {
                Ok(m) if !refused => assert_eq!(m.scalars, reference.scalars),
                Err(e) if refused => assert!(
                    e.to_string().contains("has '>' in an attribute value"),
                    "{name} {tag}: {e}"
                ),
                other => panic!("{name} {tag}: {:?}", other.map(|m| m.scalars.len())),
            }
        }
    }
    let appended = std::fs::read(seed("vtu", "two-arrays-appended-base64-zlib.vtu")).unwrap();
    let reference = mesh::from_bytes(&appended, false, "density").unwrap();
    let text = String::from_utf8(appended).unwrap();
    let file = text.replacen("Name=\"density\"", "Name=\"density\" x=\">\"", 1);
    assert_ne!(file, text);
    assert_reads_as(file.as_bytes(), "density", &reference, "an appended array");
    assert_refused_saying(
        "vtkcrash-gt-in-array-attribute-5271195d.vtu",
        "has '>' in an attribute value",
    );
    assert_refused_saying(
        "vtkfail-gt-in-ascii-array-attribute-23f14e35.vtu",
        "has '>' in an attribute value",
    );
}

#[test]
fn white_space_vtk_does_not_skip_before_base64_is_refused() {
    // vtkio trims Unicode white space from base64 text; VTK skips only
    // ASCII white space to an array's data or the appended data's '_',
    // and refused every such file (finding 91, session 23). After the
    // data VTK reads, it is harmless.
    for name in ["tiny-binary.vtu", "tiny-zlib.vtu"] {
        let plain = std::fs::read(seed("vtu", name)).unwrap();
        let reference = mesh::from_bytes(&plain, false, "density").unwrap();
        let text = String::from_utf8(plain).unwrap();
        let tag = "Name=\"connectivity\" format=\"binary\" RangeMin=\"0\" RangeMax=\"7\">";
        let at = text.find(tag).unwrap() + tag.len();
        let data = at + text[at..].find(|c: char| !c.is_ascii_whitespace()).unwrap();
        let end = data + text[data..].find(char::is_whitespace).unwrap();
        for space in ["\u{a0}", "\u{85}", "\u{2028}", "\u{3000}"] {
            let before = format!("{}{space}{}", &text[..data], &text[data..]);
            let err = mesh::from_bytes(before.as_bytes(), false, "density").unwrap_err();
            assert!(
                err.to_string()
                    .contains("begins with a character that is not ASCII"),
                "{name} {space:?}: {err}"
            );
            let after = format!("{}{space}{}", &text[..end], &text[end..]);
            assert_reads_as(after.as_bytes(), "density", &reference, name);
        }
    }
    assert_refused_saying(
        "vtkfail-nbsp-before-zlib-connectivity.vtu",
        "begins with a character that is not ASCII",
    );
    assert_refused_saying(
        "vtkfail-line-separator-before-appended-data.vtu",
        "the appended data begins with a character that is not ASCII",
    );
}

/// `file` with its first `from` replaced by `to`.
fn replaced(file: &[u8], from: &str, to: &str) -> Vec<u8> {
    let at = file
        .windows(from.len())
        .position(|w| w == from.as_bytes())
        .unwrap();
    [&file[..at], to.as_bytes(), &file[at + from.len()..]].concat()
}

#[test]
fn raw_appended_data_s_attributes_are_read_as_xml_reads_them() {
    // Finding 92 (session 24): the raw appended data's conversion to base64
    // found its offsets and the root's header type and byte order by a
    // text search, which missed `offset = "96"`, `offset='96'` and
    // `offset="&#57;6"` (VTK reads all three as 96) and took an attribute
    // `x="BigEndian"` for the byte order. Such files were refused, some
    // saying VTK refuses them; VTK 9.7.2 read all 36 files of a probe, 18 of
    // which psi-render had refused.
    let plain = std::fs::read(seed("vtu", "two-arrays-appended-raw.vtu")).unwrap();
    let reference = mesh::from_bytes(&plain, false, "density").unwrap();
    let root = "header_type=\"UInt32\"";
    for (from, to) in [
        ("offset=\"96\"", "offset = \"96\""),
        ("offset=\"96\"", "offset='96'"),
        ("offset=\"96\"", "offset\n=\"96\""),
        ("offset=\"96\"", "offset=\"&#57;6\""),
        ("offset=\"360\"", "offset=\"&#x33;60\""),
        (root, "header_type=\"UInt32\" x=\"BigEndian\""),
        (root, "header_type=\"UInt32\" x='header_type=\"UInt64\"'"),
        (root, "header_type=\"UInt32\" x=\"compressor=\""),
        (root, "header_type=\"&#85;Int32\""),
        (root, "header_type=\"\""),
        ("encoding=\"raw\"", "encoding=\"&#114;aw\""),
        ("encoding=\"raw\"", "encoding = 'raw'"),
    ] {
        let file = replaced(&plain, from, to);
        assert_reads_as(&file, "density", &reference, to);
    }
}

#[test]
fn counts_written_with_references_are_read_as_vtk_reads_them() {
    // VTK's XML parser (expat) replaces references in attribute values
    // before VTK reads them: NumberOfPoints="&#56;" is 8. vtkio reads
    // integers as written ("invalid digit found in string"); it is handed
    // the number (session 24: of a probe, 60 count files, 28 offset files
    // and 18 header-type files, all read by VTK 9.7.2).
    for name in ["tiny-ascii.vtu", "tiny-binary.vtu", "tiny-zlib.vtu"] {
        let plain = std::fs::read(seed("vtu", name)).unwrap();
        let reference = mesh::from_bytes(&plain, false, "density").unwrap();
        for (from, to) in [
            ("NumberOfPoints=\"8\"", "NumberOfPoints=\"&#56;\""),
            ("NumberOfCells=\"5\"", "NumberOfCells=\"&#x35;\""),
            ("NumberOfCells=\"5\"", "NumberOfCells=\"&#32;5\""),
            ("NumberOfComponents=\"3\"", "NumberOfComponents=\"&#51;\""),
            ("header_type=\"UInt32\"", "header_type=\"&#85;Int32\""),
            ("header_type=\"UInt32\"", "header_type=\"\""),
        ] {
            let file = replaced(&plain, from, to);
            assert_reads_as(&file, "density", &reference, &format!("{name}: {to}"));
        }
        // A header type VTK does not read, written so, is still refused.
        let file = replaced(
            &plain,
            "header_type=\"UInt32\"",
            "header_type=\"&#85;Int16\"",
        );
        let err = mesh::from_bytes(&file, false, "density").unwrap_err();
        assert!(
            err.to_string().contains("header_type \"UInt16\""),
            "{name}: {err}"
        );
    }
    let plain = std::fs::read(seed("vtu", "two-arrays-appended-base64-zlib.vtu")).unwrap();
    let reference = mesh::from_bytes(&plain, false, "density").unwrap();
    let file = replaced(&plain, "offset=\"80\"", "offset=\"&#56;0\"");
    assert_reads_as(&file, "density", &reference, "offset=\"&#56;0\"");
}

#[test]
fn numbers_of_components_are_read_as_vtk_reads_them() {
    // VTK reads no NumberOfComponents, an empty one (it keeps no empty
    // attribute), one the stream reads no number from and 0 as 1
    // component (session 24, VTK 9.7.2: 25 files of 5 seeds read as the
    // seed); vtkio refused them. It crashed on -1 (std::length_error) and
    // spent minutes on 2147483648 (naming as many components) and on white
    // space only (an undefined count): those are refused.
    let says = "a NumberOfComponents that is negative, out of range or white space";
    for name in [
        "tiny-ascii.vtu",
        "tiny-binary.vtu",
        "two-arrays-appended-raw.vtu",
    ] {
        let plain = std::fs::read(seed("vtu", name)).unwrap();
        let reference = mesh::from_bytes(&plain, false, "density").unwrap();
        let with = |v: &str| {
            replaced(
                &plain,
                "Name=\"density\"",
                &format!("Name=\"density\" NumberOfComponents=\"{v}\""),
            )
        };
        for v in ["x", "", "0", "1x", " 1", "&#49;", "+1", "-"] {
            assert_reads_as(&with(v), "density", &reference, &format!("{name}: {v:?}"));
        }
        for v in [
            "-1",
            "2147483648",
            "4294967296",
            " ",
            "99999999999999999999",
        ] {
            let err = mesh::from_bytes(&with(v), false, "density").unwrap_err();
            assert!(err.to_string().contains(says), "{name} {v:?}: {err}");
        }
    }
    // The same in field data.
    let plain = mesh::from_bytes(one_tet("", "").as_bytes(), false, "density").unwrap();
    let field = |v: &str| {
        one_tet(
            "",
            &format!(
                "<FieldData><Array type=\"Float64\" Name=\"f\" NumberOfTuples=\"1\" \
                 NumberOfComponents=\"{v}\" format=\"ascii\">1.5</Array></FieldData>"
            ),
        )
    };
    assert_reads_as(field("").as_bytes(), "density", &plain, "field, empty");
    for v in ["2147483648", " "] {
        let err = mesh::from_bytes(field(v).as_bytes(), false, "density").unwrap_err();
        assert!(err.to_string().contains(says), "field {v:?}: {err}");
    }
}

#[test]
fn appended_data_encodings_other_than_raw_are_read_as_base64_as_vtk_reads_them() {
    // VTK reads appended data as raw for `encoding="raw"` only, and as
    // base64 for any other value (`vtkXMLDataParser::StartElement`); vtkio
    // refused all but `base64` ("unknown variant"). Session 22's attribute
    // probe had 20 such files, all of which VTK 9.7.2 read.
    let plain = std::fs::read(seed("vtu", "two-arrays-appended-base64-zlib.vtu")).unwrap();
    let reference = mesh::from_bytes(&plain, false, "density").unwrap();
    for v in ["base64 ", "BASE64", "", "x", "&#98;ase64", "raw "] {
        let file = replaced(&plain, "encoding=\"base64\"", &format!("encoding=\"{v}\""));
        assert_reads_as(&file, "density", &reference, v);
    }
}

#[test]
fn attributes_of_cells_are_ignored_as_vtk_ignores_them() {
    // vtkio refuses any attribute of `Cells` ("unknown field `@x`,
    // expected `DataArray`"), and of no other element; VTK reads none of
    // them (session 24: 38 files of 11 seeds, all read by VTK 9.7.2).
    for name in [
        "tiny-ascii.vtu",
        "tiny-zlib.vtu",
        "two-arrays-appended-raw.vtu",
    ] {
        let plain = std::fs::read(seed("vtu", name)).unwrap();
        let reference = mesh::from_bytes(&plain, false, "density").unwrap();
        for attrs in [" x=\"1\"", " Name=\"x\"", " x=\"a>b\" y='2'"] {
            let file = replaced(&plain, "<Cells>", &format!("<Cells{attrs}>"));
            assert_reads_as(&file, "density", &reference, &format!("{name}:{attrs}"));
        }
    }
}

#[test]
fn arrays_without_a_name_are_read_or_refused_as_vtk_reads_them() {
    // VTK 9.7.2 refuses a file whose first piece has a point- or cell-data
    // array without a Name, or with an empty one (VTK keeps no empty
    // attribute: the two are one), and reads a field array without one
    // and a later piece's, which it reads into the first piece's arrays
    // by position (session 24: 6 files of the attribute-deletion probe,
    // 10 made for it). psi-render refused all, saying VTK does.
    let plain = std::fs::read(seed("vtu", "vtk-pieces-5-f32-pf-x4-binary-p2.vtu")).unwrap();
    let reference = mesh::from_bytes(&plain, false, "density").unwrap();
    for field in ["Name=\"TimeValue\" ", "Name=\"note\" "] {
        assert_reads_as(&replaced(&plain, field, ""), "density", &reference, field);
    }
    let second = plain
        .windows(6)
        .enumerate()
        .filter(|(_, w)| w == b"<Piece")
        .nth(1)
        .unwrap()
        .0;
    for (name, to) in [("Name=\"quality\"", ""), ("Name=\"labels\"", "Name=\"\"")] {
        let mut later = plain[..second].to_vec();
        later.extend(replaced(&plain[second..], name, to));
        let err = mesh::from_bytes(&later, false, "density").unwrap_err();
        assert!(
            err.to_string().contains("piece 2 declares other arrays"),
            "{name}: {err}"
        );
        let err = mesh::from_bytes(&replaced(&plain, name, to), false, "density").unwrap_err();
        assert!(
            err.to_string().contains("has no Name") || err.to_string().contains("an empty Name"),
            "{name}: {err}"
        );
    }
}

#[test]
fn base64_vtk_misreads_in_arrays_vtkio_skips_is_refused_saying_so() {
    // VTK's decoder reads `=` in a quartet's first two places as `A` and
    // ends at one in the last two or at a byte that is not base64; it read
    // 103 of 216 such files of session 24's `base64-padding` probe as a
    // mesh, the array misread, where psi-render had said it cannot.
    let plain = std::fs::read(seed("vtu", "vtk-pieces-5-f32-pf-x4-binary-p2.vtu")).unwrap();
    let tag = "Name=\"labels\" format=\"binary\">";
    let at = plain
        .windows(tag.len())
        .position(|w| w == tag.as_bytes())
        .unwrap()
        + tag.len();
    let data = at
        + plain[at..]
            .iter()
            .position(|b| !b.is_ascii_whitespace())
            .unwrap();
    for (place, byte) in [(9, b'='), (16, b'*'), (1, b'=')] {
        let mut file = plain.clone();
        file[data + place] = byte;
        let err = mesh::from_bytes(&file, false, "density").unwrap_err();
        assert!(
            err.to_string().contains("VTK's decoder misreads such text"),
            "{place} {}: {err}",
            byte as char
        );
    }
}

#[test]
fn legacy_files_vtk_reads_otherwise_or_loops_on_are_refused() {
    // Session 24, from reading `vtkDataReader`: VTK keeps the last of two
    // point arrays of one name (finding 93: psi-render read the first, 3
    // of 3 files read other values than VTK); `getline(line, 256)` fails on
    // 256 blanks after a binary header's last word (finding 94: VTK
    // refused 2 of 2); and 256 spaces or carriage returns after an array's
    // values make its search for `METADATA` loop forever (finding 95: 5 of
    // 5 ran past 10 s). 255 are read, as VTK reads them.
    let ascii = std::fs::read(seed("vtk", "tiny-ascii.vtk")).unwrap();
    let reference = mesh::from_bytes(&ascii, true, "density").unwrap();
    let legacy = |bytes: &[u8]| mesh::from_bytes(bytes, true, "density");
    let scalars = b"SCALARS density float 1\nLOOKUP_TABLE default\n9 9 9 9 9 9 9 9\n";
    let err = legacy(&[&ascii[..], scalars].concat()).unwrap_err();
    assert!(
        err.to_string()
            .contains("2 point-data arrays named \"density\""),
        "{err}"
    );
    let line = "1e-37 1e-37 1e-37 \n";
    for (blanks, refused) in [
        (" ".repeat(255), false),
        (" ".repeat(256), true),
        ("\r".repeat(300), true),
    ] {
        let file = replaced(&ascii, line, &format!("1e-37 1e-37 1e-37{blanks}\n"));
        match legacy(&file) {
            Ok(m) => assert!(
                !refused && m.scalars == reference.scalars,
                "{}",
                blanks.len()
            ),
            Err(e) => assert!(refused && e.to_string().contains("loops forever"), "{e}"),
        }
    }
    let binary = std::fs::read(seed("vtk", "tiny-binary.vtk")).unwrap();
    let reference = mesh::from_bytes(&binary, true, "density").unwrap();
    for (blanks, refused) in [(255, false), (256, true)] {
        let file = replaced(
            &binary,
            "POINTS 8 float",
            &format!("POINTS 8 float{}", " ".repeat(blanks)),
        );
        match legacy(&file) {
            Ok(m) => assert!(!refused && m.points == reference.points, "{blanks}"),
            Err(e) => assert!(
                refused && e.to_string().contains("256 or more blanks"),
                "{e}"
            ),
        }
    }
}

#[test]
fn legacy_information_blocks_are_read_as_vtk_reads_them() {
    // Finding 96 (session 24): VTK reads an INFORMATION count with
    // `sscanf("information %d")` (`INFORMATION 2\t3` is 2 keys: the walk
    // had read 0, and VTK read no cells of such a file), and after the
    // last key a vector's `DATA 0` ends the block (VTK read the line after
    // it as a section, and refused the file).
    let ascii = std::fs::read(seed("vtk", "tiny-ascii.vtk")).unwrap();
    let reference = mesh::from_bytes(&ascii, true, "density").unwrap();
    let line = "0 1e-37 1e-37 1e-37 1e-37 1e-37 \n";
    let key = |data: &str| format!("NAME L2_NORM_RANGE LOCATION vtkDataArray\n{data}\n");
    let block = |body: String| replaced(&ascii, line, &format!("{line}METADATA\n{body}\n"));
    for (body, reads) in [
        (format!("INFORMATION 1\n{}", key("DATA 2 0 1")), true),
        (format!("information1\n{}", key("DATA 2 0 1")), true),
        (format!("INFORMATION 1x\n{}", key("DATA 2 0 1")), true),
        (format!("INFORMATION 2\t3\n{}", key("DATA 2 0 1")), false),
        (format!("INFORMATION 1\n{}", key("DATA 0")), true),
        (
            format!("INFORMATION 2\n{}{}", key("DATA 0"), key("DATA 2 0 1")),
            true,
        ),
        (format!("INFORMATION 1\n{}CELLS_X\n", key("DATA 0")), false),
    ] {
        match mesh::from_bytes(&block(body.clone()), true, "density") {
            Ok(m) => assert!(reads && m.scalars == reference.scalars, "{body:?}"),
            Err(e) => assert!(!reads, "{body:?}: {e}"),
        }
    }
}

#[test]
fn legacy_information_keys_are_read_by_the_types_vtk_reads_them_as() {
    // Session 25: VTK reads a key it finds by its name and location by the
    // key's type (`fuzz/vtk_keys.py` lists VTK 9.7.2's 157 keys), skips
    // empty lines before a key, and reads nothing more of a key it does
    // not find. The walk had typed six keys and refused empty lines between
    // keys; a string vector's `DATA vtkDataSet`, which fails VTK's stream
    // (VTK then read no arrays after the block), it took for one word.
    let ascii = std::fs::read(seed("vtk", "tiny-ascii.vtk")).unwrap();
    let reference = mesh::from_bytes(&ascii, true, "density").unwrap();
    let line = "0 1e-37 1e-37 1e-37 1e-37 1e-37 \n";
    let key = |name: &str, data: &str| format!("NAME {name}\n{data}\n");
    let block = |n: usize, keys: &str| {
        replaced(
            &ascii,
            line,
            &format!("{line}METADATA\nINFORMATION {n}\n{keys}\n"),
        )
    };
    const L2: &str = "L2_NORM_RANGE LOCATION vtkDataArray";
    // A string vector and an integer vector.
    const TYPES: &str = "INPUT_REQUIRED_DATA_TYPE LOCATION vtkAlgorithm";
    const EXTENT: &str = "WHOLE_EXTENT LOCATION vtkStreamingDemandDrivenPipeline";
    let two = format!("{}\n{}", key(L2, "DATA 2 0 1"), key(L2, "DATA 2 0 1"));
    for (n, keys, reads) in [
        (2, two, true),
        (1, format!("\n\n{}", key(L2, "DATA 2 0 1")), true),
        (1, key("X LOCATION Y", "DATA abc def"), true),
        (1, key(TYPES, "DATA 2\nvtkDataSet\nvtkPolyData"), true),
        (1, key(TYPES, "DATA vtkDataSet"), false),
        // An empty value VTK reads as one; vtkio is handed the file
        // without its blocks.
        (1, key(TYPES, "DATA 2\n\nvtkPolyData"), true),
        (1, key(EXTENT, "DATA 6 0 1 0 1 0 1"), true),
        (1, format!("{}CELLS_X\n", key(EXTENT, "DATA 0")), false),
        (
            1,
            key("GUI_HIDE LOCATION vtkAbstractArray", "DATA x"),
            false,
        ),
        (
            1,
            key("UNITS_LABEL LOCATION vtkDataArray", "DATA m/s"),
            true,
        ),
        // The second key's place is a line after the block's empty line.
        (2, format!("{}\nCELLS_X", key(L2, "DATA 2 0 1")), false),
        // VTK crashes on a string vector of 0 (`fuzz/vtk_edits.py
        // information`: 16 of 16 files), and reads a string key's data
        // from the block's empty line.
        (1, key(TYPES, "DATA 0"), false),
        (
            1,
            "NAME UNITS_LABEL LOCATION vtkDataArray\n".to_string(),
            false,
        ),
    ] {
        match mesh::from_bytes(&block(n, &keys), true, "density") {
            Ok(m) => assert!(reads && m.scalars == reference.scalars, "{keys:?}"),
            Err(e) => assert!(!reads, "{keys:?}: {e}"),
        }
    }
    // A block that ends the file may end short of its values (VTK reads
    // what came before), but not with a negative count, on which VTK's
    // reading fails.
    for (data, reads) in [("DATA 2 0", true), ("DATA -1", false)] {
        let file = [
            &ascii[..],
            b"METADATA\nINFORMATION 1\n",
            key(L2, data).as_bytes(),
        ]
        .concat();
        assert_eq!(
            mesh::from_bytes(&file, true, "density").is_ok(),
            reads,
            "{data}"
        );
    }
}

#[test]
fn legacy_array_names_are_decoded_byte_for_byte_as_vtk_decodes_them() {
    // Finding 97 (session 25): VTK decodes a `%` without two hexadecimal
    // digits too (to a byte 0, which ends the name, or to the first
    // digit's value), and drops one in a name's last two bytes. Of a
    // SCALARS `density` and a later FIELD array `density%zz` VTK keeps the
    // second (both are "density" to it); psi-render read the first.
    let ascii = std::fs::read(seed("vtk", "tiny-ascii.vtk")).unwrap();
    let reference = mesh::from_bytes(&ascii, true, "density").unwrap();
    let values = "9 9 9 9 9 9 9 9\n";
    for name in [
        "density%zz",
        "density%",
        "density%g1",
        "density%%",
        "density%00",
    ] {
        let file = replaced(
            &ascii,
            "density 1 8 float\n",
            &format!("d 1 8 float\n{values}{name} 1 8 float\n"),
        );
        let file = replaced(&file, "FIELD FieldData 1", "FIELD FieldData 2");
        // `d` first: the second array is the density.
        let m = mesh::from_bytes(&file, true, "density").unwrap();
        assert_eq!(m.scalars, reference.scalars, "{name}");
        let two = replaced(&file, "d 1 8 float", "density 1 8 float");
        let err = mesh::from_bytes(&two, true, "density").unwrap_err();
        assert!(
            err.to_string()
                .contains("2 point-data arrays named \"density\""),
            "{name}: {err}"
        );
    }
    for (name, scalar) in [
        ("dens%7", "dens7"),
        ("dens%4gity", "dens\u{4}ity"),
        ("de%6Esity", "density"),
    ] {
        let file = replaced(&ascii, "density 1 8 float", &format!("{name} 1 8 float"));
        let m = mesh::from_bytes(&file, true, scalar).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(m.scalars.len(), 8);
    }
    // VTK's decoding of a name of 1 or 2 bytes with a `%` reads past it.
    let file = replaced(&ascii, "density 1 8 float", "d 1 8 float");
    let file = replaced(&file, "FIELD FieldData 1", "FIELD FieldData 2");
    let file = [&file[..], b"a% 1 8 float\n", values.as_bytes()].concat();
    let err = mesh::from_bytes(&file, true, "d").unwrap_err();
    assert!(
        err.to_string().contains("reads past the name's end"),
        "{err}"
    );
}

#[test]
fn legacy_component_names_are_read_where_vtk_ends_their_block() {
    // Finding 98 (session 25): VTK reads every component name with
    // `ReadLine`, an empty one too, and vtkio ends the METADATA block at
    // the first empty line. Of `x`, an empty name and a FIELD, VTK took the
    // FIELD's line for the third name and lost its arrays; psi-render read
    // the density from it. Such files are handed to vtkio without their
    // blocks, where VTK ends them: the FIELD is lost as VTK loses it, and
    // VTK's own files (an unnamed component, then INFORMATION) read.
    let ascii = std::fs::read(seed("vtk", "tiny-ascii.vtk")).unwrap();
    let reference = mesh::from_bytes(&ascii, true, "density").unwrap();
    let vectors = format!("VECTORS v float\n{}\n", ["1"; 24].join(" "));
    let range = "INFORMATION 1\nNAME L2_NORM_RANGE LOCATION vtkDataArray\nDATA 2 0 1\n\n";
    for (names, reads) in [
        ("x\ny\nz\n\n", true),
        // VTK writes an empty name for a component without one.
        ("x\ny\n\n\n", true),
        (&format!("first\n\n\n{range}"), true),
        ("x\n\nz\n\n", true),
        // VTK reads the FIELD's line as a name, or as the block's.
        ("x\n\n", false),
        ("x\ny\n\n", false),
    ] {
        let block = format!("{vectors}METADATA\nCOMPONENT_NAMES\n{names}FIELD FieldData 1");
        let file = replaced(&ascii, "FIELD FieldData 1", &block);
        match mesh::from_bytes(&file, true, "density") {
            Ok(m) => assert!(reads && m.scalars == reference.scalars, "{names:?}"),
            Err(e) => assert!(!reads, "{names:?}: {e}"),
        }
    }
}

#[test]
fn legacy_version_lines_vtk_reads_are_read_whatever_vtkio_parses() {
    // Session 25: VTK reads the version with `sscanf("%d.%d")` (0.0 where
    // it reads none), vtkio 0.7 as `u32.u32` or not at all. The walk reads
    // the cells' layout by VTK's version, and vtkio is handed the version
    // line as VTK reads it: 258 probe files VTK read had been refused for
    // vtkio's "Parse error".
    for (name, versions) in [
        (
            "tiny-ascii.vtk",
            &[
                ("+5.1", true),
                ("\t5.1", true),
                ("5.1x", true),
                ("05.1", true),
                ("5", false),
                ("2147483653.1", false),
            ][..],
        ),
        (
            "two-arrays-v42-ascii.vtk",
            &[("4.2x", true), ("2", true), ("-5.1", true), ("5.0", false)][..],
        ),
    ] {
        let file = std::fs::read(seed("vtk", name)).unwrap();
        let reference = mesh::from_bytes(&file, true, "density").unwrap();
        let line = String::from_utf8_lossy(&file[..file.iter().position(|&b| b == b'\n').unwrap()])
            .into_owned();
        for &(version, reads) in versions {
            let edited = replaced(&file, &line, &format!("# vtk DataFile Version {version}"));
            match mesh::from_bytes(&edited, true, "density") {
                Ok(m) => assert!(
                    reads && m.scalars == reference.scalars,
                    "{name} {version:?}"
                ),
                Err(e) => assert!(!reads, "{name} {version:?}: {e}"),
            }
        }
    }
}
