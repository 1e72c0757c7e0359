//! Errors of table loading and saving.

use std::path::PathBuf;

use crate::mapping::MappingError;

/// Why a Ψ table could not be read, checked or written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TableError {
    /// Reading or writing a file failed.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        #[source]
        source: std::io::Error,
    },
    /// The bytes start with neither the `.psit` nor the OpenEXR magic number.
    #[error("not a Ψ table: the data starts with neither the .psit nor the OpenEXR magic number")]
    UnknownFormat,
    /// The `.psit` format version is not one this reader knows.
    #[error("unsupported .psit format version {0} (this reader knows version {known})", known = crate::format::psit::VERSION)]
    UnsupportedVersion(u32),
    /// The data ends before what the header promises.
    #[error("truncated table: {what} needs {needed} bytes, the data has {actual}")]
    Truncated {
        /// Which part is cut short.
        what: &'static str,
        /// Bytes needed.
        needed: u64,
        /// Bytes present.
        actual: u64,
    },
    /// The data holds bytes after the payload.
    #[error("{0} unexpected bytes after the payload")]
    TrailingBytes(u64),
    /// Width or height outside `2..=MAX_SIDE`, or more than `MAX_ENTRIES` entries.
    #[error("table dimensions {width}×{height} are outside the supported range (each side 2..={max_side}, at most {max_entries} entries)", max_side = crate::MAX_SIDE, max_entries = crate::MAX_ENTRIES)]
    BadDimensions {
        /// Columns (back axis).
        width: u64,
        /// Rows (front axis).
        height: u64,
    },
    /// A header field holds a value the format does not allow.
    #[error("invalid header field {field}: {detail}")]
    BadHeader {
        /// The field's name, as in docs/table-format.md.
        field: &'static str,
        /// What is wrong with it.
        detail: String,
    },
    /// The stored CRC-32 does not match the bytes.
    #[error("{what} checksum mismatch: stored {stored:#010x}, computed {computed:#010x}")]
    ChecksumMismatch {
        /// `header` or `payload`.
        what: &'static str,
        /// The CRC-32 the file holds.
        stored: u32,
        /// The CRC-32 of the bytes.
        computed: u32,
    },
    /// An entry is NaN or outside [0, 1].
    #[error("entry at column {column}, row {row} is {value}, outside [0, 1]")]
    BadEntry {
        /// Column (back index).
        column: usize,
        /// Row (front index).
        row: usize,
        /// The stored value.
        value: f32,
    },
    /// A mapping in the header is unknown or invalid.
    #[error("mapping: {0}")]
    Mapping(#[from] MappingError),
    /// The OpenEXR decoder refused the data.
    #[error("OpenEXR: {0}")]
    Exr(String),
    /// The file was an OpenEXR image but this build has no EXR support.
    #[error("this build of psi-lookup was compiled without the `exr` feature")]
    ExrDisabled,
}

impl TableError {
    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        TableError::Io {
            path: path.into(),
            source,
        }
    }

    pub(crate) fn header(field: &'static str, detail: impl Into<String>) -> Self {
        TableError::BadHeader {
            field,
            detail: detail.into(),
        }
    }
}

/// The longest excerpt of a file's text a message quotes, in characters.
const EXCERPT_CHARS: usize = 64;

/// Text from a file, as a message quotes it: invalid UTF-8 replaced, control
/// characters escaped (`\n`), and at most [`EXCERPT_CHARS`] characters, then
/// `…`. A message stays one short line whatever the file holds (an OpenEXR
/// attribute's name or a mapping's text may run to the header's 16 MiB).
pub(crate) fn excerpt(text: impl AsRef<[u8]>) -> String {
    let text = String::from_utf8_lossy(text.as_ref());
    let mut out: String = text
        .chars()
        .take(EXCERPT_CHARS)
        .flat_map(|c| {
            let escaped: Vec<char> = if c.is_control() {
                c.escape_default().collect()
            } else {
                vec![c]
            };
            escaped
        })
        .collect();
    if text.chars().nth(EXCERPT_CHARS).is_some() {
        out.push('…');
    }
    out
}

#[cfg(test)]
mod tests {
    #[test]
    fn an_excerpt_is_one_short_line() {
        use super::excerpt;
        assert_eq!(excerpt("power:1"), "power:1");
        assert_eq!(excerpt(b"a\nb\xff"), "a\\nb\u{fffd}");
        let long = excerpt("x".repeat(1 << 20));
        assert_eq!(long, format!("{}…", "x".repeat(64)));
    }
}
