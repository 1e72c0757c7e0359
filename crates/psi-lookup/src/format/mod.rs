//! The two table file formats, specified byte by byte in `docs/table-format.md`.
//!
//! - [`psit`]: a fixed 128-byte little-endian header and a row-major payload,
//!   memory-mappable and uploadable as a texture as it is.
//! - [`exr`](mod@self::exr) (feature `exr`): a one-channel OpenEXR image with
//!   the metadata in header attributes, readable by the reference OpenEXR
//!   library.
//!
//! Both store the same [`TableMeta`]; [`decode`] tells them apart by content.
//! Writers produce the same bytes for the same table on every machine.

use std::io::Write;
use std::path::{Path, PathBuf};

use crate::error::TableError;
use crate::mapping::AxisMapping;
use crate::table::PsiTable;

#[cfg(feature = "exr")]
pub mod exr;
pub mod psit;

/// The table format version, shared by `.psit` (header field) and EXR
/// (attribute `psi.format`).
pub const FORMAT_VERSION: u32 = 1;

/// How entries are stored in a file. In memory a table is always f32.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Precision {
    /// IEEE 754 binary32.
    F32,
    /// IEEE 754 binary16 (`half`), about 3 decimal digits.
    F16,
}

impl Precision {
    /// Bits a stored sample takes.
    #[must_use]
    pub fn bits(self) -> u32 {
        match self {
            Precision::F32 => 32,
            Precision::F16 => 16,
        }
    }

    /// Bytes a stored sample takes.
    #[must_use]
    pub fn bytes(self) -> usize {
        self.bits() as usize / 8
    }

    /// Append `values` to `out` as this precision's little-endian samples.
    pub fn encode_into(self, values: &[f32], out: &mut Vec<u8>) {
        match self {
            Precision::F32 => values
                .iter()
                .for_each(|v| out.extend_from_slice(&v.to_le_bytes())),
            Precision::F16 => values
                .iter()
                .for_each(|v| out.extend_from_slice(&half::f16::from_f32(*v).to_le_bytes())),
        }
    }

    /// Round an f32 value to what this precision stores.
    #[must_use]
    pub fn round(self, v: f32) -> f32 {
        match self {
            Precision::F32 => v,
            Precision::F16 => half::f16::from_f32(v).to_f32(),
        }
    }
}

impl std::fmt::Display for Precision {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Precision::F32 => "f32",
            Precision::F16 => "f16",
        })
    }
}

impl std::str::FromStr for Precision {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "f32" => Ok(Precision::F32),
            "f16" => Ok(Precision::F16),
            other => Err(format!("unknown precision {other:?} (expected f32 or f16)")),
        }
    }
}

/// Everything a table file says about its table besides the entries.
#[derive(Debug, Clone, PartialEq)]
pub struct TableMeta {
    /// Columns: nodes on the back axis (τ_bD, texture s).
    pub width: usize,
    /// Rows: nodes on the front axis (τ_fD, texture t).
    pub height: usize,
    /// Mapping of the back axis.
    pub mapping_back: AxisMapping,
    /// Mapping of the front axis.
    pub mapping_front: AxisMapping,
    /// How the file stores entries.
    pub precision: Precision,
    /// The absolute error target the baker integrated each entry to.
    pub tolerance: f64,
    /// The largest error estimate the quadrature reported over all entries.
    pub max_error_estimate: f64,
    /// Program and version that made the table, e.g. `psi-bake 0.1.0`.
    pub generator: String,
}

/// Which format a file is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// The `.psit` binary format.
    Psit,
    /// OpenEXR.
    Exr,
}

impl Format {
    /// The format an output path's extension asks for (`.psit` or `.exr`,
    /// any case), or `None`.
    #[must_use]
    pub fn from_extension(path: &Path) -> Option<Format> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "psit" => Some(Format::Psit),
            "exr" => Some(Format::Exr),
            _ => None,
        }
    }

    /// The file extension this format is written with (`psit` or `exr`).
    #[must_use]
    pub fn extension(self) -> &'static str {
        match self {
            Format::Psit => "psit",
            Format::Exr => "exr",
        }
    }

    /// Detect the format from the first bytes.
    #[must_use]
    pub fn sniff(bytes: &[u8]) -> Option<Format> {
        if bytes.starts_with(&psit::MAGIC) {
            Some(Format::Psit)
        } else if bytes.starts_with(&EXR_MAGIC) {
            Some(Format::Exr)
        } else {
            None
        }
    }
}

/// The four bytes every OpenEXR file starts with.
pub const EXR_MAGIC: [u8; 4] = [0x76, 0x2f, 0x31, 0x01];

/// Decode a table from bytes of either format, told apart by content.
pub fn decode(bytes: &[u8]) -> Result<PsiTable, TableError> {
    match Format::sniff(bytes) {
        Some(Format::Psit) => psit::decode(bytes),
        #[cfg(feature = "exr")]
        Some(Format::Exr) => exr::decode(bytes),
        #[cfg(not(feature = "exr"))]
        Some(Format::Exr) => Err(TableError::ExrDisabled),
        None => Err(TableError::UnknownFormat),
    }
}

/// Encode a table in the given format.
pub fn encode(table: &PsiTable, format: Format) -> Result<Vec<u8>, TableError> {
    match format {
        Format::Psit => Ok(psit::encode(table)),
        #[cfg(feature = "exr")]
        Format::Exr => Ok(exr::encode(table)),
        #[cfg(not(feature = "exr"))]
        Format::Exr => Err(TableError::ExrDisabled),
    }
}

/// Write a table to `path` in the format its extension names, atomically (see
/// [`write_atomically`]).
pub fn save(table: &PsiTable, path: &Path) -> Result<(), TableError> {
    let format = Format::from_extension(path).ok_or_else(|| {
        TableError::header(
            "file name",
            format!(
                "{}: unknown extension (expected .exr or .psit)",
                path.display()
            ),
        )
    })?;
    let bytes = encode(table, format)?;
    write_atomically(path, |w| w.write_all(&bytes)).map_err(|e| TableError::io(path, e))
}

/// Write a file so that `path` holds either its old content or the complete
/// new one, never a part: the bytes go to a temporary file beside the target
/// (`.NAME.<pid>.tmp`), are flushed to disk, and the file is renamed over the
/// target. On any error the temporary file is removed.
///
/// A `path` that exists and is not a regular file (a device such as
/// `/dev/full` or `/dev/null`, a FIFO, a directory, or a symbolic link to
/// one) is refused with [`std::io::ErrorKind::InvalidInput`] before anything
/// is written: renaming over it would replace the device node itself.
pub fn write_atomically(
    path: &Path,
    fill: impl FnOnce(&mut std::io::BufWriter<std::fs::File>) -> std::io::Result<()>,
) -> std::io::Result<()> {
    if let Ok(meta) = std::fs::metadata(path) {
        if !meta.is_file() {
            return Err(std::io::Error::new(
                std::io::ErrorKind::InvalidInput,
                "exists and is not a regular file; refusing to replace it",
            ));
        }
    }
    let tmp = temporary_path(path);
    let result = (|| {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)?;
        let mut w = std::io::BufWriter::new(file);
        fill(&mut w)?;
        let file = w.into_inner().map_err(|e| e.into_error())?;
        file.sync_all()?;
        drop(file);
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

/// The temporary file [`write_atomically`] writes before renaming: a hidden
/// sibling of `path`, unique per process.
#[must_use]
pub fn temporary_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Read a little-endian u32 at `off`; the caller has checked the length.
pub(crate) fn le_u32(b: &[u8], off: usize) -> u32 {
    let mut a = [0u8; 4];
    a.copy_from_slice(&b[off..off + 4]);
    u32::from_le_bytes(a)
}

/// Read a little-endian u64 at `off`; the caller has checked the length.
pub(crate) fn le_u64(b: &[u8], off: usize) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[off..off + 8]);
    u64::from_le_bytes(a)
}

/// Read a little-endian f64 at `off`; the caller has checked the length.
pub(crate) fn le_f64(b: &[u8], off: usize) -> f64 {
    f64::from_bits(le_u64(b, off))
}

/// Check table dimensions against the documented limits before anything is
/// allocated for them.
pub(crate) fn check_dimensions(width: u64, height: u64) -> Result<(usize, usize), TableError> {
    let ok = (2..=crate::MAX_SIDE as u64).contains(&width)
        && (2..=crate::MAX_SIDE as u64).contains(&height)
        && width * height <= crate::MAX_ENTRIES as u64;
    if ok {
        Ok((width as usize, height as usize))
    } else {
        Err(TableError::BadDimensions { width, height })
    }
}
