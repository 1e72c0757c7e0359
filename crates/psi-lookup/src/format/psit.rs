//! The `.psit` binary table format, version 1 (spec: `docs/table-format.md`).
//!
//! ```text
//! offset size type      field
//!      0    8 bytes     magic  89 50 53 49 0D 0A 1A 0A  ("\x89PSI\r\n\x1a\n")
//!      8    4 u32       format version (1)
//!     12    4 u32       header size in bytes (128) = payload offset
//!     16    4 u32       width  (back axis, columns)
//!     20    4 u32       height (front axis, rows)
//!     24    4 u32       sample bits: 32 = binary32, 16 = binary16
//!     28    4 u32       payload CRC-32 (ISO-HDLC, as zlib.crc32)
//!     32    4 u32       back mapping family (1 = power)
//!     36    4 u32       front mapping family (1 = power)
//!     40    8 f64       back mapping P
//!     48    8 f64       back mapping S
//!     56    8 f64       front mapping P
//!     64    8 f64       front mapping S
//!     72    8 f64       quadrature tolerance (absolute)
//!     80    8 f64       largest quadrature error estimate
//!     88    8 u64       payload size in bytes = width·height·bits/8
//!     96   28 bytes     generator, UTF-8, NUL-padded
//!    124    4 u32       header CRC-32 of bytes 0..124
//!    128    …           payload: height rows of width samples, row 0 = τ_fD = 0
//! ```
//! All integers and floats are little-endian.

use crate::error::TableError;
use crate::format::{check_dimensions, le_f64, le_u32, le_u64, Precision, TableMeta};
use crate::mapping::AxisMapping;
use crate::table::PsiTable;

/// The eight bytes a `.psit` file starts with.
pub const MAGIC: [u8; 8] = [0x89, b'P', b'S', b'I', b'\r', b'\n', 0x1a, b'\n'];
/// The format version this module reads and writes.
pub const VERSION: u32 = crate::format::FORMAT_VERSION;
/// Size of the fixed header, and offset of the payload.
pub const HEADER_BYTES: usize = 128;
/// Bytes reserved for the generator string.
pub const GENERATOR_BYTES: usize = 28;

/// Encode a table as `.psit` bytes.
#[must_use]
pub fn encode(table: &PsiTable) -> Vec<u8> {
    let meta = table.meta();
    let payload = payload_bytes(table.values(), meta.precision);
    let mut h = Vec::with_capacity(HEADER_BYTES + payload.len());
    h.extend_from_slice(&MAGIC);
    for v in [
        VERSION,
        HEADER_BYTES as u32,
        meta.width as u32,
        meta.height as u32,
        meta.precision.bits(),
        crc32fast::hash(&payload),
        meta.mapping_back.family_code(),
        meta.mapping_front.family_code(),
    ] {
        h.extend_from_slice(&v.to_le_bytes());
    }
    for v in [
        meta.mapping_back.exponent(),
        meta.mapping_back.scale(),
        meta.mapping_front.exponent(),
        meta.mapping_front.scale(),
        meta.tolerance,
        meta.max_error_estimate,
    ] {
        h.extend_from_slice(&v.to_le_bytes());
    }
    h.extend_from_slice(&(payload.len() as u64).to_le_bytes());
    let mut generator = [0u8; GENERATOR_BYTES];
    let text = truncate_utf8(&meta.generator, GENERATOR_BYTES);
    generator[..text.len()].copy_from_slice(text.as_bytes());
    h.extend_from_slice(&generator);
    let crc = crc32fast::hash(&h);
    h.extend_from_slice(&crc.to_le_bytes());
    debug_assert_eq!(h.len(), HEADER_BYTES);
    h.extend_from_slice(&payload);
    h
}

/// The payload bytes: samples row-major, little-endian.
fn payload_bytes(values: &[f32], precision: Precision) -> Vec<u8> {
    let mut out = Vec::with_capacity(values.len() * precision.bytes());
    precision.encode_into(values, &mut out);
    out
}

fn truncate_utf8(s: &str, max: usize) -> &str {
    let mut end = s.len().min(max);
    while !s.is_char_boundary(end) {
        end -= 1;
    }
    &s[..end]
}

/// Parse and check the 128-byte header; returns the metadata and the payload
/// length it promises. Checks, in order: length, magic, version, header CRC,
/// header size, dimensions, sample bits, payload size, mappings, numbers.
pub fn parse_header(bytes: &[u8]) -> Result<TableMeta, TableError> {
    if bytes.len() < MAGIC.len() || bytes[..MAGIC.len()] != MAGIC {
        return Err(TableError::UnknownFormat);
    }
    if bytes.len() < HEADER_BYTES {
        return Err(TableError::Truncated {
            what: "the .psit header",
            needed: HEADER_BYTES as u64,
            actual: bytes.len() as u64,
        });
    }
    let version = le_u32(bytes, 8);
    if version != VERSION {
        return Err(TableError::UnsupportedVersion(version));
    }
    let stored = le_u32(bytes, 124);
    let computed = crc32fast::hash(&bytes[..124]);
    if stored != computed {
        return Err(TableError::ChecksumMismatch {
            what: "header",
            stored,
            computed,
        });
    }
    let header_size = le_u32(bytes, 12);
    if header_size as usize != HEADER_BYTES {
        return Err(TableError::header(
            "header size",
            format!("{header_size} (version 1 requires {HEADER_BYTES})"),
        ));
    }
    let (width, height) = check_dimensions(le_u32(bytes, 16).into(), le_u32(bytes, 20).into())?;
    let precision = match le_u32(bytes, 24) {
        32 => Precision::F32,
        16 => Precision::F16,
        other => {
            return Err(TableError::header(
                "sample bits",
                format!("{other} (expected 32 or 16)"),
            ))
        }
    };
    let payload = le_u64(bytes, 88);
    let expected = (width * height * precision.bytes()) as u64;
    if payload != expected {
        return Err(TableError::header(
            "payload size",
            format!("{payload} bytes, but {width}×{height} {precision} samples take {expected}"),
        ));
    }
    let mapping_back =
        AxisMapping::from_code(le_u32(bytes, 32), le_f64(bytes, 40), le_f64(bytes, 48))?;
    let mapping_front =
        AxisMapping::from_code(le_u32(bytes, 36), le_f64(bytes, 56), le_f64(bytes, 64))?;
    let tolerance = le_f64(bytes, 72);
    let max_error_estimate = le_f64(bytes, 80);
    for (field, v) in [
        ("tolerance", tolerance),
        ("largest error estimate", max_error_estimate),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(TableError::header(
                field,
                format!("{v} is not a finite number ≥ 0"),
            ));
        }
    }
    let raw = &bytes[96..96 + GENERATOR_BYTES];
    let end = raw.iter().position(|&c| c == 0).unwrap_or(raw.len());
    let generator = std::str::from_utf8(&raw[..end])
        .map_err(|_| TableError::header("generator", "not UTF-8"))?
        .to_owned();
    Ok(TableMeta {
        width,
        height,
        mapping_back,
        mapping_front,
        precision,
        tolerance,
        max_error_estimate,
        generator,
    })
}

/// Decode `.psit` bytes: header, then length, checksum and entries.
pub fn decode(bytes: &[u8]) -> Result<PsiTable, TableError> {
    let meta = parse_header(bytes)?;
    let n = meta.width * meta.height;
    let needed = HEADER_BYTES + n * meta.precision.bytes();
    if bytes.len() < needed {
        return Err(TableError::Truncated {
            what: "the payload",
            needed: needed as u64,
            actual: bytes.len() as u64,
        });
    }
    if bytes.len() > needed {
        return Err(TableError::TrailingBytes((bytes.len() - needed) as u64));
    }
    let payload = &bytes[HEADER_BYTES..];
    let stored = le_u32(bytes, 28);
    let computed = crc32fast::hash(payload);
    if stored != computed {
        return Err(TableError::ChecksumMismatch {
            what: "payload",
            stored,
            computed,
        });
    }
    let values: Vec<f32> = match meta.precision {
        Precision::F32 => payload
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect(),
        Precision::F16 => payload
            .chunks_exact(2)
            .map(|c| half::f16::from_le_bytes([c[0], c[1]]).to_f32())
            .collect(),
    };
    PsiTable::new(meta, values)
}
