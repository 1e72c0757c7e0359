//! Ψ tables as OpenEXR images (spec: `docs/table-format.md`).
//!
//! A single-part scanline image with one channel `Y` (HALF or FLOAT), data
//! window (0, 0)–(width − 1, height − 1): column x is the back axis
//! (γ_b = x/(width − 1)), row y the front axis (γ_f = y/(height − 1)).
//! Header attributes:
//!
//! | name                   | type   | value                                  |
//! |------------------------|--------|----------------------------------------|
//! | `psi.format`           | int    | format version, 1                      |
//! | `psi.mapping.back`     | string | e.g. `power:0.25`                      |
//! | `psi.mapping.front`    | string | e.g. `power:0.5`                       |
//! | `psi.tolerance`        | double | quadrature error target                |
//! | `psi.maxErrorEstimate` | double | largest quadrature error estimate      |
//! | `psi.generator`        | string | e.g. `psi-bake 0.1.0`                  |
//!
//! The writer is our own, because the `exr` crate keeps custom attributes in
//! a `HashMap` and so writes them in a different order from run to run; ours
//! writes attributes sorted by name, uncompressed, so that the same table
//! gives the same bytes everywhere. The reader is the `exr` crate, so files
//! re-saved by other tools load too, scanline or tiled (the largest level of
//! a mip- or rip-map), with any lossless compression (none, RLE, ZIPS, ZIP,
//! PIZ; PXR24 for HALF; B44 and B44A for FLOAT, which they leave
//! uncompressed). Lossy ones are refused. The header is read and checked
//! before any pixel memory is allocated; the crate reads pedantically, and
//! each chunk of the largest level must be where the offset table says
//! (a table with an entry outside the chunks is first rebuilt by walking
//! them, as OpenEXR does), name its own block and fit it, and a ZIP chunk's
//! zlib stream must end where the chunk does (found by comparing with
//! OpenEXR, `fuzz/exr_differential.py`, `fuzz/exr_mutants.py`). A
//! multi-part file of one part reads as OpenEXR reads it.

use std::io::Cursor;

use exr::meta::attribute::{AttributeValue, SampleType, Text};

use crate::error::{excerpt, TableError};
use crate::format::{check_dimensions, Precision, TableMeta, EXR_MAGIC, FORMAT_VERSION};
use crate::mapping::AxisMapping;
use crate::table::PsiTable;

/// The channel name the writer uses (any single channel is accepted).
pub const CHANNEL: &str = "Y";

/// Most header attributes a file may have, over all its parts; a Ψ table
/// has 14. The `exr` crate keeps each in about 2.3 KB whatever its size:
/// a 21 MB header of 1,048,576 one-byte strings took 2.4 GB and 10 s to
/// refuse, 113 bytes of memory per byte of file (`fuzz/scale.py`, session
/// 10). OpenEXR 3.5.3 took 232 s over a quarter as many.
pub const MAX_ATTRIBUTES: usize = 1024;

/// Most bytes the headers may take, from the magic number to the offset
/// table. The `exr` crate keeps a `stringvector` in about 110 bytes per
/// entry of 5 (a 5 MB header took 138 MB; `fuzz/scale.py`, session 10), so
/// this bounds what reading any header can take to about 400 MB; a
/// 1024 × 1024 preview image fits four times over.
pub const MAX_HEADER_BYTES: usize = 16 << 20;

enum Value<'a> {
    Int(i32),
    Double(f64),
    Float(f32),
    Str(&'a str),
    Raw(&'static str, Vec<u8>),
}

/// Encode a table as an uncompressed single-channel OpenEXR file.
#[must_use]
pub fn encode(table: &PsiTable) -> Vec<u8> {
    let meta = table.meta();
    let (w, h) = (meta.width, meta.height);
    let back = meta.mapping_back.to_string();
    let front = meta.mapping_front.to_string();
    let (pixel_type, sample_bytes) = match meta.precision {
        Precision::F16 => (1i32, 2usize),
        Precision::F32 => (2i32, 4usize),
    };
    let mut chlist = Vec::new();
    chlist.extend_from_slice(CHANNEL.as_bytes());
    chlist.push(0);
    chlist.extend_from_slice(&pixel_type.to_le_bytes());
    chlist.extend_from_slice(&[0, 0, 0, 0]); // pLinear, reserved
    chlist.extend_from_slice(&1i32.to_le_bytes());
    chlist.extend_from_slice(&1i32.to_le_bytes());
    chlist.push(0);
    let mut window = Vec::new();
    for v in [0i32, 0, w as i32 - 1, h as i32 - 1] {
        window.extend_from_slice(&v.to_le_bytes());
    }
    let mut attrs: Vec<(&str, Value<'_>)> = vec![
        ("channels", Value::Raw("chlist", chlist)),
        ("compression", Value::Raw("compression", vec![0])),
        ("dataWindow", Value::Raw("box2i", window.clone())),
        ("displayWindow", Value::Raw("box2i", window)),
        ("lineOrder", Value::Raw("lineOrder", vec![0])),
        ("pixelAspectRatio", Value::Float(1.0)),
        ("psi.format", Value::Int(FORMAT_VERSION as i32)),
        ("psi.generator", Value::Str(&meta.generator)),
        ("psi.mapping.back", Value::Str(&back)),
        ("psi.mapping.front", Value::Str(&front)),
        (
            "psi.maxErrorEstimate",
            Value::Double(meta.max_error_estimate),
        ),
        ("psi.tolerance", Value::Double(meta.tolerance)),
        ("screenWindowCenter", Value::Raw("v2f", [0u8; 8].to_vec())),
        ("screenWindowWidth", Value::Float(1.0)),
    ];
    attrs.sort_by(|a, b| a.0.cmp(b.0));

    let mut out = Vec::with_capacity(4096 + w * h * sample_bytes + h * 16);
    out.extend_from_slice(&EXR_MAGIC);
    out.extend_from_slice(&2u32.to_le_bytes()); // version 2, single-part scanline
    for (name, value) in &attrs {
        let (ty, bytes): (&str, Vec<u8>) = match value {
            Value::Int(v) => ("int", v.to_le_bytes().to_vec()),
            Value::Double(v) => ("double", v.to_le_bytes().to_vec()),
            Value::Float(v) => ("float", v.to_le_bytes().to_vec()),
            Value::Str(s) => ("string", s.as_bytes().to_vec()),
            Value::Raw(ty, b) => (ty, b.clone()),
        };
        out.extend_from_slice(name.as_bytes());
        out.push(0);
        out.extend_from_slice(ty.as_bytes());
        out.push(0);
        out.extend_from_slice(&(bytes.len() as i32).to_le_bytes());
        out.extend_from_slice(&bytes);
    }
    out.push(0); // end of header
                 // Offset table: one chunk (scanline) per row.
    let row_bytes = w * sample_bytes;
    let chunk_bytes = 8 + row_bytes;
    let first = out.len() + 8 * h;
    for y in 0..h {
        out.extend_from_slice(&((first + y * chunk_bytes) as u64).to_le_bytes());
    }
    for (y, row) in table.values().chunks_exact(w).enumerate() {
        out.extend_from_slice(&(y as i32).to_le_bytes());
        out.extend_from_slice(&(row_bytes as i32).to_le_bytes());
        meta.precision.encode_into(row, &mut out);
    }
    out
}

/// What a chunk's leader holds before its byte count, in 32-bit fields: the
/// part number in a multi-part file (`part` fields, 0 or 1), then a
/// scanline block's first y or a tile's x, y, level x and level y.
struct Leaders {
    part: usize,
    fields: usize,
    /// Scanlines per block and the data window's first y.
    lines: i64,
    top: i64,
}

impl Leaders {
    /// The leaders of `header`'s chunks, in a multi-part file or not.
    fn of(header: &exr::meta::header::Header, multi_part: bool) -> Self {
        let tiled = matches!(header.blocks, exr::meta::BlockDescription::Tiles(_));
        Leaders {
            part: usize::from(multi_part),
            fields: if tiled { 4 } else { 1 },
            lines: header.compression.scan_lines_per_block() as i64,
            top: i64::from(header.own_attributes.layer_position.y()),
        }
    }

    /// The scanline block, in increasing y order, whose lines include
    /// `y`. (OpenEXR divides toward zero: a y inside a block names it, and
    /// reading it then finds the leader corrupt.)
    fn block_of_line(&self, y: i64) -> Option<usize> {
        usize::try_from((y - self.top) / self.lines.max(1)).ok()
    }

    /// The fields a chunk's leader must hold for `block` (part 0).
    fn names(&self, block: exr::block::chunk::TileCoordinates) -> Vec<i64> {
        let mut want = vec![0; self.part];
        let exr::math::Vec2(x, y) = block.tile_index;
        if self.fields == 4 {
            let exr::math::Vec2(lx, ly) = block.level_index;
            want.extend([x as i64, y as i64, lx as i64, ly as i64]);
        } else {
            want.push(self.top + y as i64 * self.lines);
        }
        want
    }
}

/// Rebuild a part's offset table by walking its chunks, as OpenEXR 3.5.3
/// does when an entry lies outside the chunks (OpenEXRCore `chunk.c`:
/// `extract_chunk_table` finds such an entry, `reconstruct_chunk_table`
/// walks; in its lenient mode, the binding's, a chunk it does not find is
/// an error only when read). For each entry k in turn: the walk jumps to
/// the file's entry when that lies at or past where the walk is and inside
/// the file; it reads the leader there (part 0, then a scanline's y or a
/// tile's indices, and a byte count from 0 to the file's length) and steps
/// past the chunk's bytes. The block the leader names gets this offset,
/// unless an earlier chunk named it; a scanline leader must name block k
/// (block n − 1 − k in decreasing line order). A leader that does not read
/// leaves the walk where it was. Entries no chunk claims are 0.
fn walk_chunks(
    bytes: &[u8],
    blocks: &[exr::block::chunk::TileCoordinates],
    layout: &Leaders,
    chunks_at: usize,
    decreasing: bool,
    table: &[u64],
) -> Vec<u64> {
    let n = blocks.len();
    let end = bytes.len() as u64;
    let fields = layout.part + layout.fields + 1;
    // (Tiles: the block a leader names, found by its indices and level.)
    let tiles: std::collections::HashMap<Vec<i64>, usize> = if layout.fields == 4 {
        (blocks.iter().enumerate())
            .map(|(k, &b)| (layout.names(b), k))
            .collect()
    } else {
        Default::default()
    };
    let mut rebuilt = vec![0u64; n];
    let mut at = chunks_at as u64;
    for (k, &entry) in table.iter().enumerate() {
        if entry >= at && entry < end {
            at = entry;
        }
        let start = at;
        let leader: Option<Vec<i64>> = (0..fields)
            .map(|f| {
                let from = usize::try_from(start + 4 * f as u64).ok()?;
                let field = bytes.get(from..from.checked_add(4)?)?;
                Some(i64::from(i32::from_le_bytes(field.try_into().ok()?)))
            })
            .collect();
        let Some(leader) = leader else { continue };
        let (names, size) = leader.split_at(fields - 1);
        let size = size[0];
        if names[..layout.part].iter().any(|&p| p != 0) || size < 0 || size as u64 > end {
            continue;
        }
        at = start + 4 * fields as u64 + size as u64;
        let expected = if decreasing { n - 1 - k } else { k };
        let found = if layout.fields == 4 {
            tiles.get(names).copied()
        } else {
            layout
                .block_of_line(names[layout.part])
                .filter(|&b| b == expected)
        };
        if let Some(found) = found.filter(|&b| b < n) {
            if rebuilt[found] == 0 {
                rebuilt[found] = start;
            }
        }
    }
    rebuilt
}

/// Refuse a file whose chunks are not where and what its offset table and
/// header say, as OpenEXR refuses it ("corrupt leader"): chunk k of the
/// largest level must start inside the file, name block k in its leader
/// (a multi-part file's part 0 first, then a scanline block's first y, or a
/// tile's indices and level) and hold at most the block's raw bytes,
/// exactly those when uncompressed (OpenEXR stores a block raw when
/// compressing would not make it smaller). The `exr` crate puts a chunk
/// where its own leader says and takes its bytes as they are; found by
/// comparing with OpenEXR 3.5.3: fuzzed files whose leaders named one row
/// twice loaded with a row of zeros, and a mutant whose two leaders were
/// swapped loaded with its rows swapped; a mutant whose compression was
/// changed from RLE to none loaded its RLE bytes as entries
/// (fuzz/exr_differential.py, fuzz/exr_mutants.py). Chunks of the smaller
/// levels of a mip- or rip-map are not read, so not checked here.
///
/// An offset table with an entry outside the chunks is rebuilt first, as
/// OpenEXR rebuilds it ([`walk_chunks`]); the file with the rebuilt table
/// is returned, for the `exr` crate to read, which refuses such a table.
fn check_chunks(
    bytes: &[u8],
    header: &exr::meta::header::Header,
    table_at: usize,
    sample_bytes: usize,
    multi_part: bool,
) -> Result<Option<Vec<u8>>, TableError> {
    use exr::math::Vec2;
    // The offset table holds 8 bytes per chunk: a header that claims more
    // chunks than the file could list is refused before they are counted.
    if header.chunk_count.saturating_mul(8) > bytes.len() {
        return Err(TableError::Truncated {
            what: "the OpenEXR offset table",
            needed: (header.chunk_count as u64).saturating_mul(8),
            actual: bytes.len() as u64,
        });
    }
    let blocks: Vec<_> = header
        .blocks_increasing_y_order()
        .map(|b| b.location)
        .collect();
    let chunks_at = table_at.saturating_add(8 * blocks.len());
    if chunks_at > bytes.len() {
        return Err(TableError::Truncated {
            what: "the OpenEXR offset table",
            needed: chunks_at as u64,
            actual: bytes.len() as u64,
        });
    }
    let layout = Leaders::of(header, multi_part);
    // (In the file: chunks_at ≤ bytes.len().)
    let mut table: Vec<u64> = bytes[table_at..chunks_at]
        .chunks_exact(8)
        .map(|e| u64::from_le_bytes([e[0], e[1], e[2], e[3], e[4], e[5], e[6], e[7]]))
        .collect();
    let inside = |o: u64| o >= chunks_at as u64 && o < bytes.len() as u64;
    let rebuilt = if table.iter().all(|&o| inside(o)) {
        None
    } else {
        let decreasing = header.line_order == exr::meta::attribute::LineOrder::Decreasing;
        table = walk_chunks(bytes, &blocks, &layout, chunks_at, decreasing, &table);
        // OpenEXR refuses a table the walk leaves incomplete, even where
        // the missing chunk is of a smaller level, which is not read
        // ("Unable to use generic API to read with (partially?) corrupt
        // chunk table").
        if let Some(k) = table.iter().position(|&o| o == 0) {
            return Err(TableError::Exr(format!(
                "the offset table has entries outside the chunks, and walking the chunks \
                 from the first, as OpenEXR rebuilds such a table, does not find chunk {k}"
            )));
        }
        let mut patched = bytes.to_vec();
        for (entry, o) in patched[table_at..chunks_at].chunks_exact_mut(8).zip(&table) {
            entry.copy_from_slice(&o.to_le_bytes());
        }
        Some(patched)
    };
    let i32_at = |at: usize| -> Option<i64> {
        Some(i64::from(i32::from_le_bytes(
            bytes.get(at..at.checked_add(4)?)?.try_into().ok()?,
        )))
    };
    let uncompressed = header.compression == exr::compression::Compression::Uncompressed;
    let zlib = matches!(
        header.compression,
        exr::compression::Compression::ZIP1
            | exr::compression::Compression::ZIP16
            | exr::compression::Compression::PXR24
    );
    let piz = header.compression == exr::compression::Compression::PIZ;
    let mut inflated = Vec::new();
    for (k, block) in blocks.iter().enumerate() {
        if block.level_index != Vec2(0, 0) {
            continue;
        }
        let offset = usize::try_from(table[k])
            .ok()
            .filter(|&o| inside(o as u64))
            .ok_or_else(|| {
                TableError::Exr(format!(
                    "chunk {k}'s offset {} is outside the chunks",
                    table[k]
                ))
            })?;
        let want = layout.names(*block);
        let leader = want.len();
        let got: Option<Vec<i64>> = (0..leader).map(|f| i32_at(offset + 4 * f)).collect();
        let size = i32_at(offset + 4 * leader);
        let (Some(got), Some(size)) = (got, size) else {
            return Err(TableError::Exr(format!("chunk {k} is cut short")));
        };
        if got != want {
            return Err(TableError::Exr(format!(
                "chunk {k}'s leader names {got:?} where {want:?} belongs (a corrupt leader, \
                 which OpenEXR refuses)"
            )));
        }
        let raw = header
            .get_absolute_block_pixel_coordinates(*block)
            .map_err(exr_error)?
            .size
            .area()
            .saturating_mul(sample_bytes) as i64;
        let end = (offset + 4 * (leader + 1)) as i64 + size;
        if size < 0 || end > bytes.len() as i64 || size > raw || (uncompressed && size != raw) {
            return Err(TableError::Exr(format!(
                "chunk {k} holds {size} bytes, where its pixels take {raw}{}",
                if uncompressed {
                    " uncompressed"
                } else {
                    " before compression"
                }
            )));
        }
        // A chunk as large as its raw pixels is stored raw (OpenEXR's
        // writers fall back to that when compressing does not pay).
        if zlib && size < raw {
            let start = offset + 4 * (leader + 1);
            // In the file: `end` is, and size ≥ 0.
            zlib_fills(
                &bytes[start..start + size as usize],
                raw as usize,
                &mut inflated,
            )
            .map_err(|why| TableError::Exr(format!("chunk {k}'s zlib data {why}")))?;
        }
        if piz && size < raw {
            let start = offset + 4 * (leader + 1);
            let chunk = &bytes[start..start + size as usize];
            let values = raw as u64 / 2;
            if let Some(PizCode {
                space,
                comparisons: bound,
            }) = piz_code(chunk)
            {
                if space != PIZ_FULL_SPACE {
                    return Err(TableError::Exr(format!(
                        "chunk {k}'s PIZ Huffman code lengths are not those of a complete \
                         prefix code (they fill {space} of its {PIZ_FULL_SPACE} 58-bit codes; \
                         an encoder builds a full tree, and OpenEXR refuses such a chunk)"
                    )));
                }
                if bound > PIZ_COMPARISONS_PER_VALUE * values + (1 << 16) {
                    return Err(TableError::Exr(format!(
                        "chunk {k}'s PIZ Huffman code could take {bound} comparisons to \
                         decode its {values} values, more than {PIZ_COMPARISONS_PER_VALUE} \
                         a value (too many long codes share a 14-bit prefix; the exr crate's \
                         decoder compares a long code with each in turn)"
                    )));
                }
            }
        }
    }
    Ok(rebuilt)
}

/// Long-code comparisons per decoded value allowed in a PIZ chunk
/// ([`piz_code`]). Codes an encoder builds need far fewer: a 4096²
/// table of random entries that OpenEXR wrote 15 (a bound of 5.1e8 over
/// its 3.4e7 values), Huffman codes of skewed frequencies at most 24.5
/// (`fuzz/piz_codes.py`), a Ψ table none.
const PIZ_COMPARISONS_PER_VALUE: u64 = 64;

/// The code space a complete PIZ Huffman code fills, in codes of 58 bits
/// (the longest a code length of 6 bits can give): Kraft's sum
/// Σ 2⁻ˡ = 1 over the code lengths `l`.
const PIZ_FULL_SPACE: u128 = 1 << 58;

/// What a PIZ chunk's Huffman code table says before anything is decoded.
struct PizCode {
    /// The code space its lengths fill, in 58-bit codes: Σ 2⁵⁸⁻ˡ. An
    /// encoder (OpenEXR's `hufBuildEncTable`, the `exr` crate's) builds a
    /// full binary tree, with the run symbol always in it, so this is
    /// [`PIZ_FULL_SPACE`]. More is a code whose canonical codes collide: the
    /// `exr` crate's `build_decoding_table` lets the later one overwrite the
    /// earlier and decodes on, where OpenEXR 3.5.3 refuses the chunk
    /// (`internal_huf.c`: the fast decoder's table build, "Huffman decode
    /// error (Overrun)", and `hufBuildDecTable`'s check of a taken entry). A
    /// fuzzed table (`fuzz/corpus/exr/234a1242…`, session 11) had one 6-bit
    /// length changed from 0 to 12: 2⁵⁸ + 2⁴⁶, found by reading OpenEXR's
    /// decoder (session 13). Less leaves gaps, which OpenEXR's fast decoder
    /// refuses where a gap covers a 14-bit prefix.
    space: u128,
    /// An upper bound on the comparisons the `exr` crate's decoder makes.
    comparisons: u64,
}

/// The code space and an upper bound on the comparisons the `exr` crate's
/// PIZ Huffman decoder (`piz::huffman::decode_with_tables`, as OpenEXR's
/// `hufDecode`) makes on one chunk, `None` when the chunk's code table does
/// not parse (the crate refuses it). The decoder looks a code up by its first 14 bits; a longer
/// code is found by comparing it with every code longer than 14 bits under
/// that prefix, one by one. A code table is free to put all 65,537 codes
/// there (length 30: 65,536 · 2⁻³⁰ fits under one 2⁻¹⁴ prefix), and then
/// each value costs up to 65,537 comparisons: fuzz/scale.py's crafted
/// 254 KB file took 25.8 s, a 64 MiB one would take hours (finding 49,
/// session 11). Each long code takes at least 15 of the chunk's data bits,
/// so the decoder makes at most `bits / 15` searches of at most the most
/// codes under one prefix each.
///
/// The chunk: the bitmap's first and last byte (u16 each) and the bitmap,
/// the Huffman data's length (i32), then the Huffman header (the first and
/// last symbol, the table's length, the data's bit count, a reserved word:
/// u32 each), the code lengths (6 bits each, 59–62 a run of 2–5 zero
/// lengths, 63 and 8 bits a run of 6–261), and the data; codes are
/// canonical (OpenEXR's `hufCanonicalCodeTable`): the longest first, from
/// code 0, in symbol order within a length.
fn piz_code(chunk: &[u8]) -> Option<PizCode> {
    let u16_at = |at: usize| -> Option<usize> {
        Some(usize::from(u16::from_le_bytes(
            chunk.get(at..at + 2)?.try_into().ok()?,
        )))
    };
    let u32_at = |at: usize| -> Option<usize> {
        usize::try_from(u32::from_le_bytes(chunk.get(at..at + 4)?.try_into().ok()?)).ok()
    };
    let (low, high) = (u16_at(0)?, u16_at(2)?);
    let huffman = 4 + if low <= high { high - low + 1 } else { 0 } + 4;
    let (first, last, bits) = (
        u32_at(huffman)?,
        u32_at(huffman + 4)?,
        u32_at(huffman + 12)?,
    );
    const SYMBOLS: usize = (1 << 16) + 1;
    if first >= SYMBOLS || last >= SYMBOLS {
        return None;
    }
    let packed = chunk.get(huffman + 20..)?;
    let mut lengths = vec![0u8; SYMBOLS];
    let (mut at_bit, mut symbol) = (0usize, first);
    let mut take = |n: usize| -> Option<usize> {
        let mut v = 0;
        for _ in 0..n {
            let byte = *packed.get(at_bit / 8)?;
            v = (v << 1) | usize::from((byte >> (7 - at_bit % 8)) & 1);
            at_bit += 1;
        }
        Some(v)
    };
    while symbol <= last {
        match take(6)? {
            63 => symbol += take(8)? + 6,
            run @ 59..=62 => symbol += run - 57,
            length => {
                lengths[symbol] = length as u8;
                symbol += 1;
            }
        }
    }
    let data_bits = 8 * (packed.len() - at_bit.div_ceil(8));
    // (At most 65,537 terms of at most 2⁵⁷: no overflow in 128 bits.)
    let space = (lengths.iter())
        .filter(|&&l| l > 0)
        .map(|&l| 1u128 << (58 - l))
        .sum();
    let mut next = [0u64; 59];
    for &l in &lengths {
        next[usize::from(l)] += 1;
    }
    let mut code = 0u64;
    for n in next.iter_mut().rev() {
        let lowest = (code + *n) >> 1;
        *n = code;
        code = lowest;
    }
    let mut under = vec![0u32; 1 << 14];
    for &l in &lengths {
        let l = usize::from(l);
        let code = next[l];
        next[l] += 1;
        if l > 14 {
            // (A code too long for its length: the crate refuses the table.)
            under[usize::try_from(code >> (l - 14))
                .ok()
                .filter(|&p| p < 1 << 14)?] += 1;
        }
    }
    let most = u64::from(under.iter().copied().max().unwrap_or(0));
    Some(PizCode {
        space,
        comparisons: (bits.min(data_bits) / 15) as u64 * most,
    })
}

/// Check that `chunk` is one zlib stream that ends where the chunk does and
/// inflates to at most `raw` bytes, as OpenEXR checks a ZIP chunk
/// (libdeflate's `actual_in_nbytes` must be the chunk's size). The `exr`
/// crate stops at the stream's end, so it read chunks with bytes after it,
/// which OpenEXR 3.5.3 refuses (fuzz/exr_mutants.py, session 8: a chunk's
/// byte count one more than its stream).
fn zlib_fills(chunk: &[u8], raw: usize, out: &mut Vec<u8>) -> Result<(), String> {
    use miniz_oxide::inflate::core::{decompress, inflate_flags, DecompressorOxide};
    use miniz_oxide::inflate::TINFLStatus;
    out.clear();
    out.resize(raw, 0);
    let mut state = DecompressorOxide::new();
    let flags = inflate_flags::TINFL_FLAG_PARSE_ZLIB_HEADER
        | inflate_flags::TINFL_FLAG_USING_NON_WRAPPING_OUTPUT_BUF;
    let (status, read, _) = decompress(&mut state, chunk, out, 0, flags);
    match status {
        TINFLStatus::Done if read == chunk.len() => Ok(()),
        TINFLStatus::Done => Err(format!(
            "end after {read} of the chunk's {} bytes (OpenEXR refuses such a chunk)",
            chunk.len()
        )),
        TINFLStatus::HasMoreOutput => Err(format!("inflate to more than {raw} bytes")),
        _ => Err("are corrupt".to_string()),
    }
}

/// A `box2i` attribute: its name and (x min, y min, x max, y max).
type NamedBox<'a> = (&'a [u8], [i32; 4]);

/// One header's attributes as the file lays them out (`name\0type\0size
/// value`, to an empty name), from byte `at`: each as (name, type, where
/// its value starts, its size). When it ends, `at` is past the header's
/// closing 0 byte (`closed`), or where the walk met the end of the file.
struct RawAttributes<'a> {
    bytes: &'a [u8],
    at: usize,
    closed: bool,
}

impl<'a> RawAttributes<'a> {
    fn from(bytes: &'a [u8], at: usize) -> Self {
        RawAttributes {
            bytes,
            at,
            closed: false,
        }
    }
}

impl<'a> Iterator for RawAttributes<'a> {
    type Item = (&'a [u8], &'a [u8], usize, usize);

    fn next(&mut self) -> Option<Self::Item> {
        let bytes = self.bytes;
        let name_len = bytes.get(self.at..)?.iter().position(|&b| b == 0)?;
        if name_len == 0 {
            self.at += 1;
            self.closed = true;
            return None;
        }
        let name = &bytes[self.at..self.at + name_len];
        self.at += name_len + 1;
        let type_len = bytes.get(self.at..)?.iter().position(|&b| b == 0)?;
        let kind = &bytes[self.at..self.at + type_len];
        self.at += type_len + 1;
        let size = bytes
            .get(self.at..self.at + 4)
            .map(|s| i32::from_le_bytes([s[0], s[1], s[2], s[3]]))
            .and_then(|s| usize::try_from(s).ok())?;
        let value = self.at + 4;
        self.at = value.saturating_add(size);
        Some((name, kind, value, size))
    }
}

/// The header's attributes as the file lays them out (the header has
/// parsed already): where the offset table starts, after the header's
/// closing 0 byte, and every `box2i` value with its name.
///
/// A part of a multi-part file must give `name` and `type` as strings, as
/// OpenEXR 3.5.3 requires ("Invalid or missing attribute"); the `exr` crate
/// read a one-part file without either (session 17, fuzz/exr_headers.py).
/// `chunkCount` OpenEXR works out when it is missing, as the crate does.
fn raw_attributes(
    bytes: &[u8],
    multi_part: bool,
) -> Result<(usize, Vec<NamedBox<'_>>), TableError> {
    let i32_at = |at: usize| -> Option<i32> {
        Some(i32::from_le_bytes(bytes.get(at..at + 4)?.try_into().ok()?))
    };
    let mut boxes = Vec::new();
    let (mut named, mut typed) = (false, false);
    let mut walk = RawAttributes::from(bytes, 8); // after magic number and version
    for (name, kind, at, size) in walk.by_ref() {
        named |= name == b"name" && kind == b"string";
        typed |= name == b"type" && kind == b"string";
        // Attributes of a fixed size have it, as OpenEXR requires ("Invalid
        // or missing attribute"); the `exr` crate reads an `int` of 5
        // bytes as its first 4 and the next attribute's name a byte late
        // (fuzz/exr_mutants.py).
        let fixed = match kind {
            b"compression" | b"lineOrder" | b"envmap" => Some(1),
            b"int" | b"float" => Some(4),
            b"double" | b"v2i" | b"v2f" | b"rational" | b"timecode" => Some(8),
            b"tiledesc" => Some(9),
            b"v3i" | b"v3f" => Some(12),
            b"box2i" | b"box2f" => Some(16),
            _ => None,
        };
        if fixed.is_some_and(|f| f != size) {
            return Err(TableError::header(
                "attributes",
                format!(
                    "{} of type {} has {size} bytes",
                    excerpt(name),
                    excerpt(kind)
                ),
            ));
        }
        if kind == b"box2i" {
            if let (Some(a), Some(b), Some(c), Some(d)) =
                (i32_at(at), i32_at(at + 4), i32_at(at + 8), i32_at(at + 12))
            {
                boxes.push((name, [a, b, c, d]));
            }
        }
    }
    for (given, field) in [(named, "name"), (typed, "type")] {
        if multi_part && !given {
            return Err(TableError::header(
                field,
                "missing or not a string: a part of a multi-part file must give it",
            ));
        }
    }
    Ok((walk.at, boxes))
}

/// Refuse a data or display window whose maximum lies below its minimum,
/// as OpenEXR does ("Invalid display window"); the `exr` crate swaps the
/// two corners silently (found by comparing with OpenEXR 3.5.3: a fuzzed
/// file psi-lookup loaded and OpenEXR refused to open).
fn windows_ordered(boxes: &[NamedBox<'_>]) -> Result<(), TableError> {
    for &(name, [x0, y0, x1, y1]) in boxes {
        let field = match name {
            b"dataWindow" => "dataWindow",
            b"displayWindow" => "displayWindow",
            _ => continue,
        };
        if x1 < x0 || y1 < y0 {
            return Err(TableError::header(
                field,
                format!("({x0}, {y0})–({x1}, {y1}): the maximum is below the minimum"),
            ));
        }
    }
    Ok(())
}

/// Whether the version field marks a multi-part file (bit 12).
fn multi_part(bytes: &[u8]) -> bool {
    bytes.get(5).is_some_and(|f| f & 0x10 != 0)
}

fn exr_error(e: exr::error::Error) -> TableError {
    TableError::Exr(e.to_string())
}

/// The chunk of the largest level whose pixels the `exr` crate fails to
/// decompress, as its index in the offset table (the blocks in increasing
/// y order, as [`check_chunks`] names them), or `None` if every chunk
/// decompresses. The crate's errors say what failed and not where (a PIZ
/// chunk's "invalid: code"); this decodes the chunks one at a time again,
/// after the whole read failed, to say which.
fn failing_chunk(bytes: &[u8]) -> Option<usize> {
    use exr::block::chunk::CompressedBlock;
    use exr::math::Vec2;
    let reader = exr::block::read(Cursor::new(bytes), true).ok()?;
    let meta = reader.meta_data().clone();
    let header = meta.headers.first()?;
    let blocks: Vec<_> = header
        .blocks_increasing_y_order()
        .map(|b| b.location)
        .collect();
    let layout = Leaders::of(header, multi_part(bytes));
    let chunks = reader
        .filter_chunks(true, |_, tile, _| tile.level_index == Vec2(0, 0))
        .ok()?;
    for chunk in chunks {
        let chunk = chunk.ok()?;
        let k = match &chunk.compressed_block {
            CompressedBlock::ScanLine(b) => layout.block_of_line(i64::from(b.y_coordinate))?,
            CompressedBlock::Tile(t) => blocks.iter().position(|&b| b == t.coordinates)?,
            _ => return None,
        };
        if exr::block::UncompressedBlock::decompress_chunk(chunk, &meta, true).is_err() {
            return Some(k);
        }
    }
    None
}

/// Run the `exr` crate's reader with its panics turned into an error, as
/// psi-render contains vtkio's: a decoder bug on a malformed file must not
/// take the renderer down. This is the second line: the panic fuzzing found
/// (a capacity overflow in the DWA decoder) is refused from the header, and
/// the fuzz targets still report any panic as a crash. Failed allocations
/// abort whatever unwinds, which is why the header is checked first; a
/// program built with `panic = "abort"` loses this containment.
fn contained<T>(read: impl FnOnce() -> T) -> Result<T, TableError> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(read))
        .map_err(|_| TableError::Exr("the decoder failed on malformed data".into()))
}

/// Refuse a file whose headers give an attribute twice, hold more than
/// [`MAX_ATTRIBUTES`] attributes or take more than [`MAX_HEADER_BYTES`],
/// walked as the file lays them out (`name\0type\0size value`; a
/// multi-part file's headers follow one another to an empty one), before
/// the `exr` crate reads them.
/// A walk that meets the end of the file stops: the crate reports that.
fn header_within_caps(bytes: &[u8]) -> Result<(), TableError> {
    let multi_part = multi_part(bytes);
    let (mut at, mut count) = (8usize, 0usize);
    loop {
        let mut walk = RawAttributes::from(bytes, at);
        let mut names = std::collections::HashSet::new();
        for (name, _, value, size) in walk.by_ref() {
            // An attribute given twice: OpenEXR 3.5.3 keeps the first copy
            // of some (`channels`, a string) and the last of others
            // (`compression`, `lineOrder`, a double), the `exr` crate the
            // last of each, so the two would read different tables, or
            // mappings (session 16: fuzzed `channels` twice, HALF then
            // FLOAT; a `psi.mapping.back` given twice).
            if !names.insert(name) {
                return Err(TableError::header(
                    "attributes",
                    format!(
                        "attribute {} given twice (OpenEXR reads the first copy of some \
                         attributes and the last of others)",
                        excerpt(name)
                    ),
                ));
            }
            count += 1;
            if count > MAX_ATTRIBUTES {
                return Err(TableError::header(
                    "attributes",
                    format!("more than {MAX_ATTRIBUTES} header attributes"),
                ));
            }
            // (An attribute past the file's end is the crate's to report.)
            let end = value.saturating_add(size);
            if end > MAX_HEADER_BYTES && end <= bytes.len() {
                return Err(TableError::header(
                    "attributes",
                    format!("headers of more than {MAX_HEADER_BYTES} bytes"),
                ));
            }
        }
        // The end of a header, or of the file: of the last header, unless a
        // multi-part file's next one starts here.
        at = walk.at;
        if !walk.closed || !multi_part || bytes.get(at).is_none_or(|&b| b == 0) {
            return Ok(());
        }
    }
}

/// Decode an OpenEXR Ψ table.
pub fn decode(bytes: &[u8]) -> Result<PsiTable, TableError> {
    // The header first: the exr crate has no allocation cap of its own, so
    // the headers' attribute count and size, then dimensions and layout,
    // are checked before the crate reads them or any pixel.
    header_within_caps(bytes)?;
    let meta = contained(|| exr::meta::MetaData::read_from_buffered(Cursor::new(bytes), true))?
        .map_err(exr_error)?;
    if meta.headers.len() != 1 {
        return Err(TableError::header(
            "parts",
            format!("{} parts (expected one)", meta.headers.len()),
        ));
    }
    let header = &meta.headers[0];
    if header.deep {
        return Err(TableError::header("type", "deep data is not a Ψ table"));
    }
    let size = header.layer_size;
    let (width, height) = check_dimensions(size.0 as u64, size.1 as u64)?;
    let multi_part = multi_part(bytes);
    let (header_end, boxes) = raw_attributes(bytes, multi_part)?;
    // (A multi-part file's headers end with an empty one: its 0 byte.)
    let table_at = header_end + usize::from(multi_part);
    windows_ordered(&boxes)?;
    // The version field's single-part tile flag (bit 9) says what the
    // header says, as OpenEXR requires (a mutant with it cleared on a
    // tiled file loaded here).
    // (In a multi-part file, bit 12, the parts' types say it instead.)
    let flags = bytes.get(5).copied().unwrap_or(0);
    // The version field: 2 in its low byte, then flags, of which OpenEXR
    // knows bits 9 to 12 (tiles, long names, deep data, multi-part) and
    // refuses a file with any other; the `exr` crate ignored them
    // (fuzz/exr_mutants.py, session 9: bit 8 set).
    let version = bytes
        .get(4..8)
        .map_or(0, |v| u32::from_le_bytes([v[0], v[1], v[2], v[3]]));
    if version & !0x1E00 != 2 {
        return Err(TableError::header(
            "version",
            format!("version field 0x{version:08x}: not version 2 with flags OpenEXR knows"),
        ));
    }
    let tiled = matches!(header.blocks, exr::meta::BlockDescription::Tiles(_));
    if flags & 0x10 == 0 && (flags & 0x02 != 0) != tiled {
        return Err(TableError::header(
            "version",
            "the single-part tile flag disagrees with the header's tiles",
        ));
    }
    // The `exr` crate reserves a whole tile for every chunk it reads, sized
    // from the tile description whatever the file holds (found by fuzzing: a
    // 1.8 kB file's 16 × 268,435,472 tiles asked for 1.6 GB, regression
    // exr/oom-tile-size-df00041a). A tile may be no larger than a table.
    if let exr::meta::BlockDescription::Tiles(tiles) = &header.blocks {
        let (tw, th) = (tiles.tile_size.0 as u64, tiles.tile_size.1 as u64);
        let (side, entries) = (crate::MAX_SIDE as u64, crate::MAX_ENTRIES as u64);
        if tw > side || th > side || tw * th > entries {
            return Err(TableError::header(
                "tiles",
                format!("{tw}×{th} tiles (at most {side} a side and {entries} samples)"),
            ));
        }
    }
    if header.channels.list.len() != 1 {
        return Err(TableError::header(
            "channels",
            format!("{} channels (expected one)", header.channels.list.len()),
        ));
    }
    let channel = &header.channels.list[0];
    let precision = match channel.sample_type {
        SampleType::F16 => Precision::F16,
        SampleType::F32 => Precision::F32,
        SampleType::U32 => {
            return Err(TableError::header(
                "channels",
                "UINT samples (expected HALF or FLOAT)",
            ))
        }
    };
    if channel.sampling.0 != 1 || channel.sampling.1 != 1 {
        return Err(TableError::header("channels", "subsampled channel"));
    }
    // A lossy compression cannot keep a table to its accuracy: OpenEXR
    // 3.5.3 changed the entries of a 32×32 table by up to 2.9e-3 with DWAA,
    // 2.0e-3 with B44 (HALF) and 7.6e-6 with PXR24 (FLOAT), against a 3e-6
    // bar, and DWAA and B44 gave entries below 0. Refusing them here
    // also keeps the `exr` crate's DWA decoder from running: it allocates
    // whatever sizes a chunk's header states, and a forged one aborted the
    // process (found by fuzzing, fuzz/regressions/exr/).
    if !header.compression.is_lossless_for(channel.sample_type) {
        return Err(TableError::header(
            "compression",
            format!(
                "{} is lossy for {} samples; store a Ψ table uncompressed or with \
                 RLE, ZIPS, ZIP or PIZ",
                header.compression,
                if precision == Precision::F16 {
                    "HALF"
                } else {
                    "FLOAT"
                }
            ),
        ));
    }
    // OpenEXR 3.4's HTJ2K, lossless, which the `exr` crate names but does
    // not decode ("yet unimplemented compression method"): refused from the
    // header rather than at the first chunk.
    use exr::compression::Compression::{HTJ2K256, HTJ2K32};
    if matches!(header.compression, HTJ2K32 | HTJ2K256) {
        return Err(TableError::header(
            "compression",
            format!(
                "{} is not supported by this reader (the exr crate); store a Ψ table \
                 uncompressed or with RLE, ZIPS, ZIP or PIZ",
                header.compression
            ),
        ));
    }
    let attr = |name: &str| -> Option<&AttributeValue> {
        let key = Text::from(name);
        header
            .own_attributes
            .other
            .get(&key)
            .or_else(|| header.shared_attributes.other.get(&key))
    };
    let text = |name: &'static str| -> Result<String, TableError> {
        match attr(name) {
            Some(AttributeValue::Text(t)) => Ok(t.to_string()),
            Some(_) => Err(TableError::header(name, "not a string")),
            None => Err(TableError::header(name, "missing")),
        }
    };
    let double = |name: &'static str| -> Result<f64, TableError> {
        let v = match attr(name) {
            Some(AttributeValue::F64(v)) => *v,
            Some(AttributeValue::F32(v)) => f64::from(*v),
            Some(_) => return Err(TableError::header(name, "not a number")),
            None => return Err(TableError::header(name, "missing")),
        };
        if v.is_finite() && v >= 0.0 {
            Ok(v)
        } else {
            Err(TableError::header(
                name,
                format!("{v} is not a finite number ≥ 0"),
            ))
        }
    };
    match attr("psi.format") {
        Some(AttributeValue::I32(v)) if *v == FORMAT_VERSION as i32 => {}
        Some(AttributeValue::I32(v)) => return Err(TableError::UnsupportedVersion(*v as u32)),
        Some(_) => return Err(TableError::header("psi.format", "not an int")),
        None => return Err(TableError::header("psi.format", "missing: not a Ψ table")),
    }
    let mapping_back: AxisMapping = text("psi.mapping.back")?.parse()?;
    let mapping_front: AxisMapping = text("psi.mapping.front")?.parse()?;
    let table_meta = TableMeta {
        width,
        height,
        mapping_back,
        mapping_front,
        precision,
        tolerance: double("psi.tolerance")?,
        max_error_estimate: double("psi.maxErrorEstimate")?,
        generator: text("psi.generator").unwrap_or_default(),
    };
    // An uncompressed file must hold every sample; refuse a short one from
    // its length alone.
    if header.compression == exr::compression::Compression::Uncompressed {
        let needed = (width * height * precision.bytes()) as u64;
        if (bytes.len() as u64) < needed {
            return Err(TableError::Truncated {
                what: "the OpenEXR pixels",
                needed,
                actual: bytes.len() as u64,
            });
        }
    }

    let rebuilt =
        contained(|| check_chunks(bytes, header, table_at, precision.bytes(), multi_part))??;
    if let Some(rebuilt) = &rebuilt {
        // The header the `exr` crate reads again from the file with the
        // rebuilt table must be the one checked above. Where a header's
        // attributes, as the crate parses them, run on past the end the
        // attributes' sizes give (into the offset table), a new table is
        // a new header: a fuzzed 8 kB file's 16 × 8 layer became
        // 823,659,009 × 3,145,216 and the crate asked for 5.2 PB (finding
        // 78, session 19; regression exr/oom-header-into-offset-table-72d643e7).
        let again = contained(|| {
            exr::meta::MetaData::read_from_buffered(Cursor::new(rebuilt.as_slice()), true)
        })?;
        // What says how much the crate allocates and what it reads: the
        // psi attributes were taken from the first reading. (Not the whole
        // header: a NaN attribute is unequal to itself.)
        let layout = |h: &exr::meta::header::Header| {
            (
                h.layer_size,
                h.own_attributes.layer_position,
                h.blocks,
                h.compression,
                h.channels.clone(),
                h.chunk_count,
                h.deep,
                h.line_order,
            )
        };
        let same = again.is_ok_and(|m| {
            m.headers
                .iter()
                .map(layout)
                .eq(meta.headers.iter().map(layout))
        });
        if !same {
            return Err(TableError::header(
                "attributes",
                "the header does not end where its attributes' sizes say: it runs into \
                 the offset table",
            ));
        }
    }
    let bytes = rebuilt.as_deref().unwrap_or(bytes);
    use exr::prelude::{ReadChannels, ReadLayers};
    let image = contained(|| {
        exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .first_valid_layer()
            .all_attributes()
            .non_parallel()
            // Pedantic, as the C++ library reads: the offset tables in
            // bounds, a PIZ chunk's Huffman length field equal to its data,
            // no bytes left over after a chunk is decompressed. Found by
            // comparing with OpenEXR 3.5.3: without it, 5 fuzzed PIZ files
            // OpenEXR refuses loaded with 1,989 to 3,874 of their 4,096
            // entries changed (and still in [0, 1]).
            .pedantic()
            .from_buffered(Cursor::new(bytes))
    })?
    .map_err(
        |e| match contained(|| failing_chunk(bytes)).ok().flatten() {
            Some(k) => TableError::Exr(format!("chunk {k}'s pixels do not decode: {e}")),
            None => exr_error(e),
        },
    )?;
    let channels = &image.layer_data.channel_data.list;
    let samples = &channels
        .first()
        .ok_or_else(|| TableError::header("channels", "no channel"))?
        .sample_data;
    let values: Vec<f32> = match samples {
        exr::image::FlatSamples::F16(v) => v.iter().map(|s| s.to_f32()).collect(),
        exr::image::FlatSamples::F32(v) => v.clone(),
        exr::image::FlatSamples::U32(_) => {
            return Err(TableError::header("channels", "UINT samples"))
        }
    };
    if values.len() != width * height {
        return Err(TableError::Exr(format!(
            "decoded {} samples for a {width}×{height} image",
            values.len()
        )));
    }
    PsiTable::new(table_meta, values)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_in_the_decoder_is_an_error() {
        // (The panic message is printed; the hook is global, so it stays.)
        let r = contained(|| -> u32 { panic!("decoder bug") });
        assert!(matches!(r, Err(TableError::Exr(m)) if m.contains("malformed")));
        assert!(matches!(contained(|| 7), Ok(7)));
    }
}
