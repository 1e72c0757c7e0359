//! Legacy `.vtk` array types VTK writes and vtkio 0.7's legacy parser does
//! not know (it fails on them with "Parse error: Tag", wherever they are):
//! the four numeric ones are renamed, in memory, to vtkio's names of the
//! same width and byte layout; the others are named in the error.
//!
//! An array's type is the last word of its header line (VTK's file-format
//! guide, "Dataset attribute format"): `SCALARS name type [components]`,
//! `VECTORS`/`NORMALS`/`TENSORS name type`, `TEXTURE_COORDINATES name dim
//! type`, `POINTS n type`, a field array's `name components tuples type`.

/// VTK's names and vtkio's for the same values: 64-bit integers (VTK writes
/// IDs so), signed bytes, and unsigned 16-bit integers (CT volumes), which
/// vtkio has no name for: in an ASCII file read as `unsigned_int` (the
/// same numbers), in a binary one as `short` (the same width), their bits
/// kept, and the caller puts the scalar's values back
/// ([`Aliased::unsigned_short`]).
const ALIASES: [(&str, &str, &str); 4] = [
    ("vtktypeint64", "long", "long"),
    ("vtktypeuint64", "unsigned_long", "unsigned_long"),
    ("signed_char", "char", "char"),
    ("unsigned_short", "unsigned_int", "short"),
];

/// Types neither vtkio nor a rename can read. (String arrays vtkio cannot
/// read either; the walk cuts those VTK reads from what vtkio is handed,
/// and says why where VTK would not read one, `legacy_layout`.)
const UNREADABLE: [&str; 1] = ["variant"];

/// A legacy file with its array types renamed for vtkio.
pub(crate) struct Aliased {
    pub(crate) bytes: Vec<u8>,
    /// Names of the arrays read as `short` that are `unsigned_short` (in a
    /// binary file).
    pub(crate) unsigned_short: Vec<String>,
}

/// The file with every array type of [`ALIASES`] renamed, or `None` if it
/// has none. Only lines that read as array headers are touched (a binary
/// file's data between them is left as it is); the lines are found from
/// the type names, so a file without them costs one search per name.
pub(crate) fn alias_types(bytes: &[u8]) -> Option<Aliased> {
    // The third line says ASCII or BINARY.
    let binary = bytes
        .split(|&b| b == b'\n')
        .nth(2)
        .is_some_and(|l| l.trim_ascii().eq_ignore_ascii_case(b"BINARY"));
    let mut edits: Vec<(usize, usize, &str, Option<String>)> = Vec::new();
    for (vtk_name, in_ascii, in_binary) in ALIASES {
        let vtkio_name = if binary { in_binary } else { in_ascii };
        for at in memchr::memmem::find_iter(bytes, vtk_name.as_bytes()) {
            let start = memchr::memrchr(b'\n', &bytes[..at]).map_or(0, |p| p + 1);
            let end = memchr::memchr(b'\n', &bytes[at..]).map_or(bytes.len(), |p| at + p);
            let Ok(line) = std::str::from_utf8(&bytes[start..end]) else {
                continue;
            };
            let Some((name, ty)) = array_header(line) else {
                continue;
            };
            if start + ty.start != at || ty.len() != vtk_name.len() {
                continue; // the name elsewhere on the line, or a longer word
            }
            let renamed = (vtkio_name == "short").then(|| name.to_string());
            edits.push((at, at + vtk_name.len(), vtkio_name, renamed));
        }
    }
    if edits.is_empty() {
        return None;
    }
    edits.sort_by_key(|e| e.0);
    let mut out = Vec::with_capacity(bytes.len());
    let mut last = 0;
    let mut unsigned_short = Vec::new();
    for (start, end, replacement, renamed) in edits {
        out.extend_from_slice(&bytes[last..start]);
        out.extend_from_slice(replacement.as_bytes());
        last = end;
        unsigned_short.extend(renamed);
    }
    out.extend_from_slice(&bytes[last..]);
    Some(Aliased {
        bytes: out,
        unsigned_short,
    })
}

/// Why vtkio's legacy parser refused a file, when the reason is an array
/// type it cannot read even renamed; only used for the message, after
/// vtkio has refused the file.
pub(crate) fn unsupported_type(bytes: &[u8]) -> Option<String> {
    for line in bytes.split(|&b| b == b'\n') {
        let Ok(line) = std::str::from_utf8(line) else {
            continue;
        };
        let Some((name, ty)) = array_header(line) else {
            continue;
        };
        let ty = &line[ty];
        if let Some(ty) = UNREADABLE.iter().find(|u| ty.eq_ignore_ascii_case(u)) {
            return Some(format!(
                "its array \"{name}\" has type {ty}, which the legacy VTK reader used here \
                 (vtkio 0.7) cannot read; save the mesh as .vtu (VTK XML) instead"
            ));
        }
    }
    None
}

/// An array header line's array name and the byte range of its type word.
fn array_header(line: &str) -> Option<(&str, std::ops::Range<usize>)> {
    let words: Vec<(usize, &str)> = line
        .split_ascii_whitespace()
        .map(|w| (w.as_ptr() as usize - line.as_ptr() as usize, w))
        .collect();
    let is_count = |s: &str| s.parse::<u64>().is_ok();
    let keyword = |w: &str, k: &str| w.eq_ignore_ascii_case(k);
    let (name, (at, ty)) = match words.as_slice() {
        [(_, kw), (_, name), ty, ..]
            if ["SCALARS", "VECTORS", "NORMALS", "TENSORS"]
                .iter()
                .any(|k| keyword(kw, k)) =>
        {
            (*name, *ty)
        }
        [(_, kw), (_, name), _, ty] if keyword(kw, "TEXTURE_COORDINATES") => (*name, *ty),
        [(_, kw), _, ty] if keyword(kw, "POINTS") => ("points", *ty),
        [(_, name), (_, c), (_, n), ty] if is_count(c) && is_count(n) => (*name, *ty),
        _ => return None,
    };
    Some((name, at..at + ty.len()))
}

#[cfg(test)]
mod tests {
    use super::alias_types;

    fn file(format: &str, body: &str) -> Vec<u8> {
        format!("# vtk DataFile Version 4.2\ntitle\n{format}\nDATASET UNSTRUCTURED_GRID\n{body}")
            .into_bytes()
    }

    #[test]
    fn only_type_words_of_header_lines_are_renamed() {
        let body = "POINT_DATA 2\nSCALARS unsigned_short unsigned_short 1\nLOOKUP_TABLE default\n\
                    1 2\nFIELD f 2\nids 1 2 vtktypeint64\n3 4\nsigned_char 1 2 signed_char\n5 6\n";
        let ascii = alias_types(&file("ASCII", body)).unwrap();
        let text = String::from_utf8(ascii.bytes).unwrap();
        assert!(
            text.contains("SCALARS unsigned_short unsigned_int 1\n"),
            "{text}"
        );
        assert!(text.contains("ids 1 2 long\n") && text.contains("signed_char 1 2 char\n"));
        assert!(ascii.unsigned_short.is_empty()); // same numbers as unsigned_int
        let binary = alias_types(&file("BINARY", body)).unwrap();
        let text = String::from_utf8(binary.bytes).unwrap();
        assert!(text.contains("SCALARS unsigned_short short 1\n"), "{text}");
        assert_eq!(binary.unsigned_short, ["unsigned_short"]);
        // A type name in data or as a longer word is not a header's type.
        let plain = "POINT_DATA 1\nSCALARS a float\nLOOKUP_TABLE unsigned_shorts\n1\n";
        assert!(alias_types(&file("ASCII", plain)).is_none());
    }
}
