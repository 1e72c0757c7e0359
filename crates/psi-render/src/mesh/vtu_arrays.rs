//! What psi-render reads of a `.vtu`'s compressed data arrays itself,
//! before vtkio 0.7 reads them: the block headers (which vtkio trusts), and
//! for zlib the blocks themselves (which vtkio does not check).
//!
//! A compressed array is base64 text (inline, or at its `offset` in the
//! appended data): a header `[nb][nu][np][nc_1]…[nc_nb]` of `header_type`
//! numbers, base64-encoded on its own, then the `nb` compressed blocks,
//! base64-encoded together. Block `i` holds `nu` bytes before compression,
//! the last one `np`, or `nu` when `np` is 0 (VTK's `vtkXMLDataParser`;
//! <https://vtk.org/Wiki/VTK_XML_Formats>). The file is read with the XML
//! tokenizer vtkio's deserializer uses (quick-xml, configured the same way),
//! so that every array vtkio can decompress is seen as vtkio sees it:
//! attribute values quoted either way and holding `>`, entity and character
//! references, CDATA sections and comments inside the text, namespace
//! prefixes (session 6: AFL++ found a `type="Float</CellData>64"` attribute
//! that ended the tag for a byte search but not for the XML reader, and
//! vtkio asked for 2.8·10¹⁴ bytes). Where the reading is ambiguous (a
//! repeated attribute, text split by child elements) every reading is
//! checked for sizes, and nothing is repaired or verified; a file a real
//! writer produces has one reading. Arrays vtkio cannot read are left to
//! vtkio, which refuses them.

use base64::Engine as _;
use rayon::prelude::*;
use std::collections::{HashMap, HashSet};

mod as_read;
mod cut;
mod stream;
mod unread;

pub(crate) use as_read::{as_vtk_reads, without_array_elements};
pub(crate) use cut::{borrowed_range, unparsed_ascii_word};

/// The base64 decoding vtkio 0.7 applies to compressed arrays (padded,
/// trailing bits allowed): what it decodes, this reads too. (A strict
/// decoder would skip, say, a block header with non-zero trailing bits
/// that vtkio then trusts.)
const BASE64: base64::engine::GeneralPurpose = base64::engine::GeneralPurpose::new(
    &base64::alphabet::STANDARD,
    base64::engine::general_purpose::PAD.with_decode_allow_trailing_bits(true),
);

/// Largest ratio of decompressed to compressed size that zlib (1032:1) and
/// LZ4 (255:1) can reach; a header that promises more is lying.
const MAX_COMPRESSION_RATIO: u64 = 1032;

/// [`XmlArrays::check_compressed`] of a file, scanned here.
#[cfg(test)]
pub(crate) fn check_compressed_arrays(xml: &[u8]) -> Result<Option<Vec<u8>>, String> {
    match XmlArrays::scan(xml) {
        Some(doc) => doc.check_compressed(xml),
        None => Ok(None),
    }
}

impl XmlArrays {
    /// Check a VTK XML file's compressed data arrays before vtkio reads them,
    /// and return the file repaired where vtkio would misread it (`None` when
    /// nothing needs repairing). Three things:
    ///
    /// 1. **Sizes.** Refuse an array whose header promises more bytes than the
    ///    file can hold: vtkio allocates the `nu·(nb − 1) + np` bytes a header
    ///    claims up front (found by fuzzing: a 4 KiB file asked for 2⁶⁴ − 1
    ///    bytes, and the failed allocation aborts the process, which no
    ///    `catch_unwind` can contain). The bound is the file's length times
    ///    [`MAX_COMPRESSION_RATIO`]. An empty array (0 blocks of a non-zero
    ///    block size, as VTK writes it) is refused too: vtkio computes
    ///    `nu·(nb − 1)` with `nb − 1` wrapping.
    /// 2. **A full last block.** VTK writes `np` = 0 when an array's size is a
    ///    multiple of the block size (32 KiB: a mesh of 1,024·k tetrahedra has
    ///    such a connectivity array), meaning the last block is full; vtkio
    ///    0.7 reads it as empty and drops the last block, so such files, which
    ///    VTK and ParaView read, failed with "DataArraySizeMismatch". (vtkio's
    ///    own writer adds an empty block in that case, which both read.) When
    ///    the last block is a full one, the header is rewritten with `np` =
    ///    `nu`, which vtkio reads as VTK means it.
    /// 3. **Integrity.** Every zlib block must inflate completely, pass its
    ///    Adler-32 check and give exactly its size. vtkio reads only as many
    ///    bytes as it expects and never reaches the checksum, so a bit flipped
    ///    in a compressed block could give wrong numbers without a word (8 of
    ///    924 single-bit flips of one array did); VTK refuses such files, and
    ///    so does this. LZ4 blocks carry no checksum; each is walked as the
    ///    reference decoder walks it, which refuses blocks that lz4_flex,
    ///    vtkio's, reads as other numbers.
    pub(crate) fn check_compressed(&self, xml: &[u8]) -> Result<Option<Vec<u8>>, String> {
        if self.compressors.is_empty() {
            return Ok(None);
        }
        let limit = (xml.len() as u64)
            .saturating_mul(MAX_COMPRESSION_RATIO)
            .saturating_add(1 << 16);
        let mut arrays: Vec<Array> = self.inline.iter().map(Array::from).collect();
        for blob in &self.appended {
            for (off, name) in &self.offsets {
                if let Some(text) = blob.text.get(*off..) {
                    arrays.push(Array {
                        name,
                        text,
                        at: blob.at.map(|a| a + off),
                        offset: Some(*off),
                    });
                }
            }
        }
        for &layout in &self.layouts {
            for array in &arrays {
                check_block_header(array.text, layout, limit, xml.len())?;
            }
        }
        // One reading only, from here on.
        let ([layout], [compressor]) = (self.layouts.as_slice(), self.compressors.as_slice())
        else {
            return Ok(None);
        };
        let mut patches: Vec<(usize, String)> = Vec::new();
        let bytes_read = self.bytes_read(xml);
        for array in &arrays {
            let Some(header) = BlockHeader::read(array.text, *layout) else {
                continue;
            };
            // With np = 0, is the last block a full one (VTK's writer) or an
            // empty one (vtkio's writer, which adds an empty block when the
            // size is a multiple of the block size, and reads np = 0 as that)?
            // Blocks past the bytes VTK reads of the array it never
            // decompresses, and vtkio is handed the array cut to those.
            let at = match array.offset {
                Some(offset) => Some(cut::DataAt::Appended(offset)),
                None => array.at.map(cut::DataAt::Inline),
            };
            let read = at.and_then(|at| bytes_read.get(&at).copied());
            let last_is_full = match compressor {
                Compressor::Zlib | Compressor::Lz4 => {
                    verify_blocks(array, &header, *compressor, read)?
                }
                // Not read here (vtkio is built without LZMA).
                Compressor::Lzma => false,
            };
            if header.nb > 0 && header.np == 0 && last_is_full {
                if let Some(at) = array.at {
                    patches.push((at, header.with_full_last_block(*layout)));
                }
            }
        }
        if patches.is_empty() {
            return Ok(None);
        }
        let mut repaired = xml.to_vec();
        for (at, header) in patches {
            // Same length: the same number of header bytes, base64-encoded.
            if let Some(dst) = repaired.get_mut(at..at + header.len()) {
                dst.copy_from_slice(header.as_bytes());
            }
        }
        Ok(Some(repaired))
    }
}

/// One compressed array's text as vtkio reads it: trimmed, and for an
/// appended array everything from its offset on.
struct Array<'a> {
    name: &'a str,
    text: &'a [u8],
    /// Where `text` starts in the file, when it is the file's own bytes
    /// (one text event without references): only such text is repaired.
    at: Option<usize>,
    /// An appended array's offset.
    offset: Option<usize>,
}

impl<'a> From<&'a KeptRun> for Array<'a> {
    fn from(run: &'a KeptRun) -> Array<'a> {
        Array {
            name: &run.name,
            text: &run.text,
            at: run.at,
            offset: None,
        }
    }
}

/// A decoded block header, read as vtkio reads it.
struct BlockHeader {
    nb: usize,
    nu: usize,
    np: usize,
    /// Compressed size of each block.
    sizes: Vec<usize>,
    /// The header's decoded bytes and the base64 characters they take.
    bytes: Vec<u8>,
    chars: usize,
}

/// A binary header's number: its bytes (4 for `UInt32`, 8 for `UInt64`)
/// in the file's byte order.
fn header_number(bytes: &[u8], big_endian: bool) -> u64 {
    let fold = |v: u64, byte: &u8| (v << 8) | u64::from(*byte);
    if big_endian {
        bytes.iter().fold(0, fold)
    } else {
        bytes.iter().rev().fold(0, fold)
    }
}

/// Where an appended array's base64 stream, `text` from its offset on,
/// ends: after the characters of its `hb`-byte header and the `claimed`
/// bytes it gives, or after its padding's group where that comes first
/// (appended data hold one stream per array); a multiple of 4.
fn appended_stream_end(text: &[u8], hb: usize, claimed: u64) -> usize {
    let claimed_chars = usize::try_from(claimed)
        .ok()
        .and_then(|n| hb.checked_add(n))
        .map_or(usize::MAX, b64_len);
    let mut end = claimed_chars.min(text.len());
    if let Some(pad) = text[..end].iter().position(|&c| c == b'=') {
        end = end.min((pad / 4 + 1) * 4);
    }
    end / 4 * 4
}

fn b64_len(bytes: usize) -> usize {
    bytes.div_ceil(3).saturating_mul(4)
}

impl BlockHeader {
    /// `None` unless the header's numbers are as wide as vtkio's size
    /// arithmetic takes them (`UInt32`, `Int32`, `UInt64`, …: not a header
    /// type whose numbers vtkio reads at another width), it decodes, and it
    /// lies within the text (vtkio refuses what does not).
    fn read(text: &[u8], layout: HeaderLayout) -> Option<BlockHeader> {
        let HeaderLayout {
            width,
            header_bytes,
            big_endian,
        } = layout;
        if width != header_bytes {
            return None;
        }
        let decode = |chars: usize| -> Option<Vec<u8>> {
            let b64 = text.get(..chars)?;
            BASE64.decode(b64).ok()
        };
        let num = |bytes: &[u8], k: usize| -> Option<usize> {
            let b = bytes.get(k * width..(k + 1) * width)?;
            usize::try_from(header_number(b, big_endian)).ok()
        };
        let nb = num(&decode(b64_len(width))?, 0)?;
        let chars = b64_len(nb.checked_add(3)?.checked_mul(width)?);
        if chars > text.len() {
            return None;
        }
        let bytes = decode(chars)?;
        let sizes = (0..nb)
            .map(|i| num(&bytes, 3 + i))
            .collect::<Option<Vec<usize>>>()?;
        Some(BlockHeader {
            nb,
            nu: num(&bytes, 1)?,
            np: num(&bytes, 2)?,
            sizes,
            bytes,
            chars,
        })
    }

    /// The array's compressed blocks, base64-decoded from its `text` after
    /// the header, and where each starts (`nb + 1` offsets, the last their
    /// end); `None` if the text or its decoding is shorter than the sizes
    /// the header lists.
    fn blocks(&self, text: &[u8]) -> Option<(Vec<u8>, Vec<usize>)> {
        let total = self
            .sizes
            .iter()
            .try_fold(0usize, |a, &n| a.checked_add(n))?;
        let b64 = text.get(self.chars..self.chars.checked_add(b64_len(total))?)?;
        let data = BASE64.decode(b64).ok()?;
        let mut starts = Vec::with_capacity(self.nb + 1);
        starts.push(0usize);
        for &n in &self.sizes {
            starts.push(starts[starts.len() - 1] + n); // ≤ total, which did not overflow
        }
        (total <= data.len()).then_some((data, starts))
    }

    /// Size of block `i` before compression, as VTK reads it.
    fn block_size(&self, i: usize) -> usize {
        if i + 1 == self.nb && self.np != 0 {
            self.np
        } else {
            self.nu
        }
    }

    /// The header in base64 with `np` = `nu`: VTK's meaning of `np` = 0.
    fn with_full_last_block(&self, layout: HeaderLayout) -> String {
        // `read` took nu and np from these bytes: they hold 3·width.
        let mut bytes = self.bytes.clone();
        let w = layout.width;
        let nu = bytes[w..2 * w].to_vec();
        bytes[2 * w..3 * w].copy_from_slice(&nu);
        base64::engine::general_purpose::STANDARD.encode(bytes)
    }
}

/// Decode every block of an array (zlib: inflated into a scratch buffer;
/// LZ4: its sequences walked; nothing is kept) and refuse the file if one
/// is corrupt: for zlib not a zlib stream, a failed Adler-32 check, a
/// stream that ends early; for LZ4 what the reference decoder refuses
/// ([`lz4_block_size`]); for both a size other than the header's. Returns
/// whether the last block holds `nu` bytes, which with `np` = 0 either
/// writer's meaning allows (VTK's full block, or vtkio's empty one).
/// Blocks vtkio could not even slice are left to it.
///
/// With `read` (the bytes VTK reads of the array, where they are fewer than
/// it holds), the blocks that start at or past `read` are not checked:
/// VTK never decompresses them (`vtkXMLDataParser::ReadCompressedData`),
/// and read a file whose last block was corrupt (session 13), and vtkio is
/// handed the array cut to its first `read` bytes (`cut.rs`).
fn verify_blocks(
    array: &Array,
    header: &BlockHeader,
    codec: Compressor,
    read: Option<u64>,
) -> Result<bool, String> {
    // vtkio leaves blocks it cannot slice to its own checks, and so does
    // this.
    let Some((data, starts)) = header.blocks(array.text) else {
        return Ok(false);
    };
    // The blocks are independent: inflate them on rayon's threads, and
    // report the first corrupt one (the same one at any thread count).
    let inflated: Vec<Result<usize, String>> = (0..header.nb)
        .into_par_iter()
        .map_init(
            || (flate2::Decompress::new(true), vec![0u8; 1 << 15]),
            |(z, scratch), i| {
                let want = header.block_size(i);
                let start = (i as u64).checked_mul(header.nu as u64);
                if let (Some(read), Some(start)) = (read, start) {
                    if start >= read {
                        return Ok(want); // not read, by VTK or by vtkio
                    }
                }
                let block = &data[starts[i]..starts[i + 1]];
                let decoded = match codec {
                    Compressor::Lz4 => lz4_block_size(block, want, None),
                    _ => inflate(z, block, want, scratch, &mut |_| {}),
                };
                match decoded {
                    Ok(size) if size == want => Ok(size),
                    // vtkio's writer: an empty last block when np = 0.
                    Ok(0) if i + 1 == header.nb && header.np == 0 => Ok(0),
                    Ok(size) => Err(format!("it inflates to {size} bytes, not {want}")),
                    Err(why) => Err(why),
                }
            },
        )
        .collect();
    if let Some((i, Err(why))) = inflated.iter().enumerate().find(|(_, r)| r.is_err()) {
        return Err(format!(
            "the {}-compressed data of array \"{}\" are corrupt (block {} of {}: {why}); \
             VTK refuses such files too",
            if codec == Compressor::Lz4 {
                "LZ4"
            } else {
                "zlib"
            },
            array.name,
            i + 1,
            header.nb
        ));
    }
    Ok(inflated.last() == Some(&Ok(header.nu)))
}

/// The size an LZ4 block decodes to, walking its sequences as the
/// reference decoder (liblz4's `LZ4_decompress_safe`, which VTK calls)
/// checks them, without writing the output: every length within the input,
/// every match offset within what is decoded so far, no more than `max`
/// bytes, the last 5 bytes literals and no match starting in the last 12
/// (`LASTLITERALS`, `MFLIMIT`), the input consumed exactly. lz4_flex, which
/// vtkio uses, is more lenient: of 14 fuzzed `.vtu` files VTK refused for
/// their LZ4 data, lz4_flex read 6 as other points than the file's.
/// (LZ4 Block Format, <https://github.com/lz4/lz4/blob/dev/doc/lz4_Block_format.md>.)
/// With `out`, the decoded bytes are appended to it too.
fn lz4_block_size(src: &[u8], max: usize, mut out: Option<&mut Vec<u8>>) -> Result<usize, String> {
    const LASTLITERALS: usize = 5;
    const MFLIMIT: usize = 12;
    let bad = |what: &str| Err(format!("not a valid LZ4 block ({what})"));
    let mut ip = 0usize;
    let mut op = 0usize;
    // A length continued by 255-bytes.
    let more = |ip: &mut usize, mut n: usize| -> Option<usize> {
        loop {
            let b = *src.get(*ip)?;
            *ip += 1;
            n = n.checked_add(usize::from(b))?;
            if b != 255 {
                return Some(n);
            }
        }
    };
    loop {
        let Some(&token) = src.get(ip) else {
            return bad("it ends without a last literal run");
        };
        ip += 1;
        let mut literals = usize::from(token >> 4);
        if literals == 15 {
            let Some(n) = more(&mut ip, literals) else {
                return bad("a literal length runs past its end");
            };
            literals = n;
        }
        let (Some(lit_end), Some(out_end)) = (ip.checked_add(literals), op.checked_add(literals))
        else {
            return bad("a literal length overflows");
        };
        if lit_end > src.len() || out_end > max {
            return bad("a literal run runs past its end");
        }
        if let Some(out) = out.as_deref_mut() {
            out.extend_from_slice(&src[ip..lit_end]);
        }
        // The last sequence: literals only, ending the input exactly.
        if out_end > max.saturating_sub(MFLIMIT) || lit_end + 2 + 1 + LASTLITERALS > src.len() {
            if lit_end != src.len() {
                return bad("a match in its last bytes");
            }
            return Ok(out_end);
        }
        ip = lit_end;
        op = out_end;
        // In bounds: at least 2 + 1 + LASTLITERALS bytes follow (above).
        let offset = usize::from(u16::from_le_bytes([src[ip], src[ip + 1]]));
        ip += 2;
        if offset == 0 || offset > op {
            return bad("a match before its start");
        }
        let mut length = usize::from(token & 15);
        if length == 15 {
            let Some(n) = more(&mut ip, length) else {
                return bad("a match length runs past its end");
            };
            length = n;
        }
        match length.checked_add(4).and_then(|n| op.checked_add(n)) {
            Some(end) if end <= max.saturating_sub(LASTLITERALS) => op = end,
            _ => return bad("a match over its last 5 bytes"),
        }
        if let Some(out) = out.as_deref_mut() {
            // 0 < offset ≤ what is decoded so far; the copy may overlap
            // what it writes (a run), so byte by byte.
            let from = out.len() - offset;
            for k in 0..length + 4 {
                let byte = out[from + k];
                out.push(byte);
            }
        }
    }
}

/// Inflate one zlib stream to its end, checking its Adler-32 checksum, and
/// return its size; an error if it is corrupt, ends early, or holds more
/// than `max` bytes. What it inflates is handed to `sink`, a scratch's
/// length at a time. `z` is reset first: one decompressor serves many
/// blocks (allocating and clearing miniz_oxide's 43 KB state per block had
/// been a third of the load of a file of 262,144 small blocks; session 10).
fn inflate(
    z: &mut flate2::Decompress,
    block: &[u8],
    max: usize,
    scratch: &mut [u8],
    sink: &mut dyn FnMut(&[u8]),
) -> Result<usize, String> {
    use flate2::{FlushDecompress, Status};
    z.reset(true);
    loop {
        let (in_before, out_before) = (z.total_in(), z.total_out());
        let input = block.get(in_before as usize..).unwrap_or_default();
        let status = z
            .decompress(input, scratch, FlushDecompress::None)
            .map_err(|_| "not a valid zlib stream, or its checksum fails".to_string())?;
        if z.total_out() > max as u64 {
            return Err(format!("it inflates to more than {max} bytes"));
        }
        // At most the scratch's length: total_out grew by what it wrote.
        sink(&scratch[..(z.total_out() - out_before) as usize]);
        match status {
            Status::StreamEnd => return Ok(z.total_out() as usize),
            _ if z.total_in() == in_before && z.total_out() == out_before => {
                return Err(format!(
                    "the stream ends early, after {} bytes",
                    z.total_out()
                ))
            }
            _ => {}
        }
    }
}

/// Refuse one compressed array's block header (`[nb][nu][np][nc_1…nc_nb]`,
/// base64) if it claims more than `limit` bytes, with vtkio's arithmetic
/// (`decode_and_decompress`, `decompress`) done without wrapping. `head`
/// is the array's text.
fn check_block_header(
    head: &[u8],
    layout: HeaderLayout,
    limit: u64,
    file_len: usize,
) -> Result<(), String> {
    let HeaderLayout {
        width,
        header_bytes,
        big_endian,
    } = layout;
    let Some(first) = head.get(..b64_len(3 * width)) else {
        return Ok(());
    };
    let Ok(decoded) = BASE64.decode(first) else {
        return Ok(());
    };
    if decoded.len() < 3 * width {
        return Ok(());
    }
    let num = |k: usize| header_number(&decoded[k * width..(k + 1) * width], big_endian);
    let (nb, nu, np) = (num(0), num(1), num(2));
    if nb == 0 && nu != 0 {
        // How VTK writes an empty array: 0 blocks of its block size.
        // vtkio's nu·(nb − 1) wraps to nearly 2⁶⁴ on it and aborts.
        return Err(format!(
            "an empty compressed data array (0 blocks of {nu} bytes), which the \
             VTK XML reader used here (vtkio 0.7) cannot read; write the file \
             uncompressed or without empty arrays"
        ));
    }
    let claimed = if nb == 0 {
        Some(np)
    } else {
        nu.checked_mul(nb - 1).and_then(|v| v.checked_add(np))
    };
    // The block-size list that follows must be in the file too (vtkio
    // collects nb offsets, its size arithmetic wrapping in release builds).
    let header_fits = usize::try_from(nb)
        .ok()
        .and_then(|nb| nb.checked_add(3)?.checked_mul(header_bytes))
        .is_some_and(|bytes| b64_len(bytes) <= head.len());
    match claimed {
        Some(c) if c <= limit && header_fits => {}
        _ => {
            return Err(format!(
                "a compressed data array claims {nb} blocks of {nu} bytes (last {np}): \
                 more than a {file_len}-byte file can hold"
            ))
        }
    }
    if np > nu {
        // VTK decompresses every block into a buffer of the block size and
        // fails ("Zlib error"); vtkio reads the last block by its own size
        // (AFL++, session 8: a block size of 7 for a last block of 32).
        return Err(format!(
            "a compressed data array's last block ({np} bytes) is larger than its \
             block size ({nu}); VTK refuses such a header"
        ));
    }
    Ok(())
}

/// How vtkio 0.7 reads a compressed array's block header, from the root
/// element's `header_type` and `byte_order`: numbers of `width` bytes
/// (8 only for `UInt64`), `header_bytes` apart in its size arithmetic (the
/// size of the `header_type`'s scalar; an unknown name is `Float64`).
#[derive(Clone, Copy, PartialEq, Debug)]
struct HeaderLayout {
    width: usize,
    header_bytes: usize,
    big_endian: bool,
}

/// The compressors vtkio decompresses, by the root's `compressor` name.
#[derive(Clone, Copy, PartialEq, Debug)]
enum Compressor {
    Zlib,
    Lz4,
    Lzma,
}

/// What psi-render needs of a `.vtu` before vtkio reads it, read with vtkio's
/// tokenizer.
#[derive(Default)]
pub(crate) struct XmlArrays {
    /// Every `DataArray` of a `PointData` or `CellData` element: the
    /// index of its `Piece`, whether it is point data, its name and type.
    attribute_arrays: Vec<DeclaredArray>,
    /// `Piece` elements opened so far.
    pieces: usize,
    /// The arrays vtkio does not read, with their text.
    unread: Vec<UnreadArray>,
    /// The unread array whose start tag was read last, until its text is.
    pending_unread: Option<usize>,
    /// The uncompressed `format="binary"` data arrays vtkio reads, counted.
    counted: Vec<CountedArray>,
    /// Every array of a piece's point data, cell data, points and cells, in
    /// the file's order.
    piece_arrays: Vec<PieceArray>,
    /// Each `Piece`'s `NumberOfPoints` and `NumberOfCells`.
    piece_sizes: Vec<[Option<u64>; 2]>,
    /// Every `format="appended"` data array: its piece, holder, name, type
    /// and offset.
    appended_arrays: Vec<AppendedArray>,
    /// Where the `AppendedData` element's text starts.
    appended_at: Option<usize>,
    /// The root's `header_type` is `UInt64`, its `byte_order` `BigEndian`.
    header64: bool,
    big_endian_root: bool,
    /// The first thing about the file's arrays that VTK refuses and vtkio
    /// would read some way of its own.
    refusal: Option<String>,
    /// Every header layout the root's attributes allow.
    layouts: Vec<HeaderLayout>,
    /// Every compressor the root names.
    compressors: Vec<Compressor>,
    /// Trimmed text runs of `format="binary"` data arrays.
    inline: Vec<KeptRun>,
    /// `offset`s of `format="appended"` data arrays (0 when absent), with
    /// the arrays' names.
    offsets: Vec<(usize, String)>,
    /// Trimmed text runs of `AppendedData`, past the leading `_`.
    appended: Vec<KeptRun>,
    /// The arrays vtkio reads, and where their data are
    /// ([`XmlArrays::cut_excess`]).
    read_arrays: Vec<cut::ReadArray>,
    /// Where attribute values vtkio cannot read and VTK does not use are
    /// (`RangeMin`, `RangeMax`, the root's `version`), or the root lacks
    /// one vtkio wants (`version`, `byte_order`, `type`, an appended
    /// `encoding`), or its counts have white
    /// space around them, and what vtkio is handed in their place
    /// ([`XmlArrays::read_ranges`], [`XmlArrays::read_version`],
    /// [`XmlArrays::read_byte_order`], [`XmlArrays::read_counts`]).
    unread_values: Vec<cut::Edit>,
    /// Where a root without `type` is given one ([`XmlArrays::read_type`]).
    untyped_root: Option<usize>,
}

/// The arrays of a `Cells` element that vtkio 0.7 reads; it refuses a
/// `Cells` element holding any other.
const CELL_ARRAYS: [&str; 3] = ["connectivity", "offsets", "types"];

/// An array vtkio does not read and VTK does, with its text, to be
/// checked as VTK reads it ([`unread`]): every array of a `FieldData`
/// element (VTK writes a data set's time value there), and the `Array`
/// elements and `String` and `Bit` data arrays of point and cell data.
struct UnreadArray {
    piece: usize,
    holder: Holder,
    name: String,
    ty: String,
    format: String,
    /// `NumberOfComponents`.
    components: u64,
    /// `NumberOfTuples` (field data only: point and cell data have the
    /// piece's number of points or cells).
    tuples: Option<u64>,
    /// `offset` of an appended array.
    offset: Option<usize>,
    text: Vec<u8>,
}

/// An uncompressed inline binary array's base64 text, counted as it is
/// read rather than kept (it may be most of the file): its first
/// characters, which hold the header, and how many bytes it decodes to.
#[derive(Default)]
struct CountedArray {
    name: String,
    /// The first (up to 12) base64 characters.
    head: Vec<u8>,
    /// Base64 characters, and of them `=`.
    chars: u64,
    pads: u64,
    /// Its index in [`XmlArrays::read_arrays`].
    read: Option<usize>,
}

/// An array of a piece, as [`XmlArrays::check_pieces`] compares them.
struct PieceArray {
    piece: usize,
    holder: Holder,
    name: String,
    ty: String,
    components: Option<u64>,
    /// An `Array` element, not a `DataArray`.
    abstract_array: bool,
}

/// An appended data array, as the file declares it.
struct AppendedArray {
    piece: usize,
    holder: Holder,
    name: String,
    ty: String,
    offset: usize,
}

/// A data array of a piece's point or cell data, as the file declares it.
struct DeclaredArray {
    piece: usize,
    point: bool,
    name: String,
    ty: String,
}

/// A text run of an array or of the appended data, trimmed.
struct KeptRun {
    /// The array's `Name` (empty for the appended data).
    name: String,
    text: Vec<u8>,
    /// Where `text` starts in the file, if it is one text event whose
    /// bytes are the file's (no references).
    at: Option<usize>,
}

/// A text run being collected: text and CDATA joined across comments and
/// processing instructions, as vtkio's deserializer joins them.
#[derive(Default)]
struct Run {
    text: Vec<u8>,
    /// Chunks with something other than whitespace pushed so far.
    chunks: usize,
    /// Where the first such chunk's text starts in the file, if known.
    at: Option<usize>,
}

impl Run {
    /// Add a chunk; `at`: where it starts in the file, if its bytes are the
    /// file's.
    fn push(&mut self, chunk: &[u8], at: Option<usize>) {
        let (chunk, at) = if self.text.is_empty() {
            let trimmed = chunk.trim_ascii_start();
            (trimmed, at.map(|a| a + chunk.len() - trimmed.len()))
        } else {
            (chunk, at)
        };
        if chunk.is_empty() {
            return;
        }
        if chunk.trim_ascii().is_empty() {
            // Whitespace between chunks: part of the text, not a new chunk.
            self.text.extend_from_slice(chunk);
            return;
        }
        if self.chunks == 0 {
            self.at = at;
        }
        self.chunks += 1;
        self.text.extend_from_slice(chunk);
    }

    /// The trimmed text, and where it starts in the file if it is one chunk
    /// of the file's own bytes.
    fn finish(mut self, name: String) -> KeptRun {
        let len = self.text.trim_ascii_end().len();
        self.text.truncate(len);
        KeptRun {
            name,
            text: self.text,
            at: if self.chunks == 1 { self.at } else { None },
        }
    }
}

/// The type names VTK's XML readers know (`vtkXMLDataElement`): the ten
/// numeric ones first, then `String` and `Bit`.
const VTK_TYPES: [&str; 12] = [
    "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64", "Float32", "Float64",
    "String", "Bit",
];

/// An inline array's base64 text without its white space.
fn base64_chars(text: &[u8]) -> Vec<u8> {
    text.iter()
        .copied()
        .filter(|b| !b.is_ascii_whitespace())
        .collect()
}

/// The bytes of one value of a numeric VTK type, `None` for `String`,
/// `Bit` and names VTK does not know.
fn type_size(ty: &str) -> Option<usize> {
    match ty {
        "Int8" | "UInt8" => Some(1),
        "Int16" | "UInt16" => Some(2),
        "Int32" | "UInt32" | "Float32" => Some(4),
        "Int64" | "UInt64" | "Float64" => Some(8),
        _ => None,
    }
}

/// The elements whose data arrays [`XmlArrays`] counts.
#[derive(Clone, Copy, PartialEq)]
enum Holder {
    PointData,
    CellData,
    FieldData,
    Points,
    Cells,
    /// The root, `UnstructuredGrid` or a `Piece` (only [`as_vtk_reads`]
    /// tells them from the others).
    Grid,
    Other,
}

/// Which text of an element [`XmlArrays`] keeps.
#[derive(Clone, PartialEq)]
enum TextOf {
    /// A `format="binary"` array, with its name.
    InlineArray(String),
    /// Array `i` of [`XmlArrays::unread`].
    Unread(usize),
    /// Array `i` of [`XmlArrays::counted`].
    Counted(usize),
    AppendedData,
    Nothing,
}

impl XmlArrays {
    /// Read the file as vtkio's deserializer does; `None` if it has no root
    /// element. The text of compressed arrays is kept only when the root
    /// names a compressor vtkio decompresses (it reads any other name as
    /// none, and then allocates nothing a header claims).
    pub(crate) fn scan(xml: &[u8]) -> Option<XmlArrays> {
        use quick_xml::events::Event;
        let mut reader = quick_xml::Reader::from_reader(xml);
        // As vtkio's deserializer (`quick_xml::de::Deserializer::from_reader`).
        reader.config_mut().expand_empty_elements = true;
        let mut doc = XmlArrays::default();
        let mut root_seen = false;
        let mut open: Vec<TextOf> = Vec::new();
        // For every open element: which it is, and the names of the data
        // arrays it holds so far.
        let mut frames: Vec<(Holder, HashSet<String>)> = Vec::new();
        let mut run = Run::default();
        let mut syntax = super::xml_syntax::Document::new(xml);
        let bom = xml.starts_with(b"\xEF\xBB\xBF");
        // The array vtkio reads being read: its index in `read_arrays`, and
        // how many elements are open inside it and around.
        let mut reading: Option<(usize, usize)> = None;
        // The inline array whose content is being read.
        let mut inline: Option<InlineContent> = None;
        loop {
            let start = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
            // Borrowing from `xml`; the same tokenizer as the buffered
            // reading vtkio does, without a copy of every event.
            let event = reader.read_event();
            let end = usize::try_from(reader.buffer_position()).unwrap_or(usize::MAX);
            if let Ok(e) = &event {
                syntax.event(e, start, end, bom);
                if let Some(c) = inline.as_mut().filter(|c| c.depth == open.len()) {
                    if let Some(what) = c.event(e) {
                        doc.refusal = doc.refusal.take().or(Some(format!(
                            "{} has {what} inside its data, which VTK reads as the file's \
                             bytes, not as XML: VTK refuses the file or reads other values",
                            c.what
                        )));
                        inline = None;
                    } else if matches!(e, Event::End(_)) {
                        inline = None;
                    }
                }
            }
            // The deserializer joins text and CDATA across comments and
            // processing instructions; anything else ends a run.
            let in_run = matches!(
                event,
                Ok(Event::Text(_) | Event::CData(_) | Event::Comment(_) | Event::PI(_))
            );
            if !in_run && !run.text.is_empty() {
                doc.keep(open.last(), std::mem::take(&mut run));
            }
            let keeping = !matches!(open.last(), None | Some(TextOf::Nothing));
            if let (Some((i, depth)), Ok(e)) = (reading, &event) {
                if open.len() == depth {
                    doc.read_text(i, e, start, end);
                }
                if matches!(e, Event::End(_)) && open.len() == depth {
                    reading = None;
                }
            }
            match event {
                // The deserializer stops at the same error, which is the
                // file's refusal, as in `Document::first_error`
                // (it had been reported after any refusal before it).
                Err(e) => {
                    if syntax.error.is_none() {
                        syntax.error = Some(syntax.not_well_formed(e, start));
                    }
                    break;
                }
                Ok(Event::Eof) => break,
                Ok(Event::Start(e)) => {
                    let attrs = attribute_values(&e);
                    if let Some(what) = prefixed_name(&e) {
                        doc.refusal = doc.refusal.take().or(Some(format!(
                            "{what} has a namespace prefix: VTK reads names as written and \
                             does not take it for the name without it (it refuses the file or \
                             skips what it names, where vtkio would read it)"
                        )));
                    }
                    if !root_seen {
                        // vtkio's deserializer takes the root's attributes
                        // as `VTKFile`'s, whatever the root is named.
                        root_seen = true;
                        doc.encoding(&attrs);
                        doc.read_version(xml, &e, &attrs);
                        doc.read_byte_order(xml, &e, &attrs);
                        doc.read_header_type(xml, &e, &attrs);
                        doc.read_type(xml, &e, &attrs);
                        open.push(TextOf::Nothing);
                        frames.push((Holder::Other, HashSet::new()));
                    } else {
                        doc.read_counts(xml, &e, &attrs);
                        let local = e.local_name();
                        doc.read_data_set(local.as_ref());
                        if local.as_ref() == b"AppendedData" {
                            doc.read_appended_encoding(xml, &e, &attrs);
                        }
                        if local.as_ref() == b"Cells" {
                            doc.read_cells(xml, &e);
                        }
                        let parent = frames.last().map_or(Holder::Other, |(h, _)| *h);
                        if let Some(why) = not_an_array(parent, local.as_ref()) {
                            doc.refusal = doc.refusal.take().or(Some(why));
                        }
                        // The array vtkio reads this start tag opens.
                        let mut read = None;
                        if local.as_ref() == b"DataArray" {
                            let holder = frames.last().map_or(Holder::Other, |(h, _)| *h);
                            if doc.read_array(xml, &e, &attrs, holder) {
                                read = Some(doc.read_arrays.len() - 1);
                                reading = read.map(|i| (i, open.len() + 1));
                            }
                            doc.read_ranges(xml, &e, &attrs);
                            doc.data_array(&attrs, &mut frames, false);
                        } else if local.as_ref() == b"Array" {
                            // VTK's element for arrays that are not data
                            // arrays (strings); vtkio skips it.
                            doc.data_array(&attrs, &mut frames, true);
                        } else if local.as_ref() == b"Piece" {
                            doc.pieces += 1;
                            let size = |k| stream_count(values(&attrs, k).first()?, ID_MAX);
                            doc.piece_sizes
                                .push([size("NumberOfPoints"), size("NumberOfCells")]);
                        }
                        if local.as_ref() == b"AppendedData" {
                            doc.appended_at = Some(end);
                            // Finding 91: VTK skips ASCII white space to
                            // the `_` (`FindAppendedDataPosition`); vtkio
                            // trims any, U+00A0 too, and VTK then reads
                            // the character as the data's first (6 of 6
                            // files refused).
                            let after = xml.get(end..).unwrap_or_default();
                            let first = after
                                .iter()
                                .find(|b| !matches!(b, b' ' | b'\t' | b'\n' | b'\r'));
                            if first.is_some_and(|b| !b.is_ascii()) {
                                doc.refusal = doc.refusal.take().or(Some(
                                    "the appended data begins with a character that is not \
                                     ASCII before its '_': vtkio takes it for white space, \
                                     VTK for the data's first byte, and VTK refuses the file"
                                        .to_string(),
                                ));
                            }
                        }
                        let inline_data = match local.as_ref() {
                            b"AppendedData" => Some("the AppendedData element".to_string()),
                            b"DataArray" | b"Array"
                                if values(&attrs, "format").first() != Some(&"appended") =>
                            {
                                let name = values(&attrs, "Name").first().map_or("", |n| *n);
                                // Finding 90 (session 23): VTK finds an
                                // inline array's data after the first `>`
                                // from its start tag's `<`
                                // (`vtkXMLDataParser::SeekInlineDataPosition`),
                                // which may be in an attribute's value, as XML
                                // allows. VTK 9.7.2 refused 100 and crashed on
                                // 4 of the 104 such files (every inline array
                                // of 10 seeds given `x=">"` first or last) that
                                // psi-render read.
                                if memchr::memchr(b'>', &e).is_some() {
                                    doc.refusal = doc.refusal.take().or(Some(format!(
                                        "the array \"{name}\" has '>' in an attribute value: \
                                         VTK takes it for the end of the start tag and reads \
                                         the array's data from there (it refuses the file or \
                                         crashes)"
                                    )));
                                }
                                Some(format!("the array \"{name}\""))
                            }
                            _ => None,
                        };
                        if let Some(what) = inline_data {
                            inline = Some(InlineContent {
                                depth: open.len() + 1,
                                what,
                                markup: None,
                                data: false,
                                closed: false,
                            });
                        }
                        open.push(doc.open(local.as_ref(), &attrs));
                        if let (Some(&TextOf::Counted(c)), Some(r)) = (open.last(), read) {
                            doc.counted[c].read = Some(r);
                        }
                        let holder = match local.as_ref() {
                            b"PointData" => Holder::PointData,
                            b"CellData" => Holder::CellData,
                            b"FieldData" => Holder::FieldData,
                            b"Points" => Holder::Points,
                            b"Cells" => Holder::Cells,
                            _ => Holder::Other,
                        };
                        frames.push((holder, HashSet::new()));
                    }
                }
                Ok(Event::End(_)) => {
                    open.pop();
                    frames.pop();
                }
                Ok(Event::Text(t)) if keeping => {
                    let raw: &[u8] = &t;
                    // Text without references is its own unescaping (one
                    // SIMD search, not an unescape and a comparison over
                    // what may be most of the file).
                    let unescaped = memchr::memchr(b'&', raw).map(|_| t.unescape());
                    let (text, at) = match &unescaped {
                        None => (raw, end.checked_sub(raw.len())),
                        Some(Ok(text)) => (text.as_bytes(), None),
                        Some(Err(_)) => (raw, None),
                    };
                    match open.last() {
                        Some(&TextOf::Counted(i)) => doc.count(i, text),
                        _ => run.push(text, at),
                    }
                }
                Ok(Event::CData(c)) if keeping => match open.last() {
                    Some(&TextOf::Counted(i)) => doc.count(i, &c),
                    _ => run.push(&c, None),
                },
                Ok(_) => {}
            }
        }
        // (VTK reads nothing of a file that is not well-formed.)
        if doc.refusal.is_none() && syntax.error.is_none() {
            doc.refusal = doc
                .check_pieces()
                .or_else(|| doc.check_unread(xml))
                .or_else(|| doc.check_counted());
        }
        if let Some(error) = syntax.error {
            // Before any other refusal: VTK reads nothing of such a file.
            doc.refusal = Some(error);
        }
        root_seen.then_some(doc)
    }

    /// Whether a piece's point or cell data hold an `Array` element between
    /// two `DataArray`s, which vtkio refuses
    /// ([`without_array_elements`]).
    pub(crate) fn array_between_data_arrays(&self) -> bool {
        // Per point or cell data element (piece, holder), once a data array
        // is seen there: whether an `Array` came after it.
        let mut seen: Vec<((usize, Holder), bool)> = Vec::new();
        for a in &self.piece_arrays {
            if !matches!(a.holder, Holder::PointData | Holder::CellData) {
                continue;
            }
            let key = (a.piece, a.holder);
            match (seen.iter_mut().find(|(k, _)| *k == key), a.abstract_array) {
                (None, false) => seen.push((key, false)),
                (None, true) | (Some((_, false)), false) => {}
                (Some((_, array_after)), true) => *array_after = true,
                (Some((_, true)), false) => return true,
            }
        }
        false
    }

    /// Note a `DataArray` (or, `abstract_array`, an `Array`) start tag: its
    /// type, and where it is.
    fn data_array(
        &mut self,
        attrs: &[(String, String)],
        frames: &mut [(Holder, HashSet<String>)],
        abstract_array: bool,
    ) {
        let owned = |k| -> Vec<String> { values(attrs, k).iter().map(|v| v.to_string()).collect() };
        let (names, types) = (owned("Name"), owned("type"));
        let name = names.first().cloned().unwrap_or_default();
        let formats = values(attrs, "format");
        if let (Some((holder, _)), true) = (frames.last(), formats.contains(&"appended")) {
            let offset = values(attrs, "offset")
                .first()
                .and_then(|o| stream_count(o, ID_MAX))
                .and_then(|o| usize::try_from(o).ok());
            if let Some(offset) = offset {
                self.appended_arrays.push(AppendedArray {
                    piece: self.pieces.saturating_sub(1),
                    holder: *holder,
                    name: name.clone(),
                    ty: types.first().cloned().unwrap_or_default(),
                    offset,
                });
            }
        }
        let holder = frames.last().map_or(Holder::Other, |(h, _)| *h);
        let ty = types.first().cloned().unwrap_or_default();
        if matches!(
            holder,
            Holder::PointData | Holder::CellData | Holder::Points | Holder::Cells
        ) {
            let given = vtk_value(attrs, "NumberOfComponents");
            let components = array_components(given);
            // (A later piece's is read into the first piece's arrays: such a
            // piece declares other arrays, below.)
            if components.is_none() && given.is_some() && self.pieces <= 1 {
                self.refusal = self.refusal.take().or(Some(unread_components(&name)));
            }
            self.piece_arrays.push(PieceArray {
                piece: self.pieces.saturating_sub(1),
                holder,
                name: name.clone(),
                ty: ty.clone(),
                components,
                abstract_array,
            });
        }
        let unread = match holder {
            Holder::FieldData => true,
            Holder::PointData | Holder::CellData => {
                abstract_array || matches!(ty.as_str(), "String" | "Bit")
            }
            _ => false,
        };
        if unread {
            let (tuples, components) = if holder == Holder::FieldData {
                field_array_size(attrs)
            } else {
                (
                    None,
                    array_components(vtk_value(attrs, "NumberOfComponents")),
                )
            };
            match (tuples, components) {
                (_, Some(components))
                    if components > 0 && (tuples.is_some() || holder != Holder::FieldData) =>
                {
                    self.pending_unread = Some(self.unread.len());
                    self.unread.push(UnreadArray {
                        piece: self.pieces.saturating_sub(1),
                        holder,
                        name: name.clone(),
                        ty,
                        format: formats.first().map_or(String::new(), |f| f.to_string()),
                        components,
                        tuples: tuples.filter(|_| holder == Holder::FieldData),
                        offset: values(attrs, "offset")
                            .first()
                            .and_then(|o| stream_count(o, ID_MAX))
                            .and_then(|o| usize::try_from(o).ok()),
                        text: Vec::new(),
                    });
                }
                _ if holder == Holder::FieldData => {
                    self.refusal = self.refusal.take().or(Some(format!(
                        "the field-data array \"{name}\" has a negative NumberOfTuples, or a \
                         NumberOfComponents that is negative, out of range or white space \
                         (VTK crashes on most such files, reads nothing of them or takes \
                         minutes over them)"
                    )))
                }
                _ => self.refusal = self.refusal.take().or(Some(unread_components(&name))),
            }
        }
        if let Some((holder, _)) = frames.last() {
            // VTK reads a field array without a name, and reads a later
            // piece's arrays into the first piece's, by position (session
            // 24: 6 of 6 files of the attribute-deletion probe; those
            // later pieces are refused as declaring other arrays).
            let first_piece = self.pieces <= 1;
            if matches!(holder, Holder::PointData | Holder::CellData)
                && names.is_empty()
                && first_piece
            {
                self.refusal = self.refusal.take().or(Some(
                    "a point- or cell-data array has no Name (VTK refuses the file)".to_string(),
                ));
            }
            // Finding 86 (session 22): VTK 9.7.2 reads nothing of a file
            // one of whose point- or cell-data arrays (a `DataArray` or an
            // `Array`, in any encoding) has `Name=""`, and says nothing of
            // why (40 of 40 such files, every encoding); it reads an empty
            // field-data name (8 files), and a name of white space (12).
            if matches!(holder, Holder::PointData | Holder::CellData)
                && names == [""]
                && first_piece
            {
                self.refusal = self.refusal.take().or(Some(
                    "a point- or cell-data array has an empty Name (VTK refuses the file)"
                        .to_string(),
                ));
            }
            if matches!(holder, Holder::PointData | Holder::CellData) && !abstract_array {
                self.attribute_arrays.push(DeclaredArray {
                    piece: self.pieces.saturating_sub(1),
                    point: *holder == Holder::PointData,
                    name: name.clone(),
                    ty: types.first().cloned().unwrap_or_default(),
                });
            }
        }
        let ty = types.first().map_or("", String::as_str);
        let refusal = if !types.iter().any(|t| VTK_TYPES.contains(&t.as_str())) {
            // VTK 9.7.2 makes the points and the point- and cell-data
            // arrays from the first piece's declarations and reads later
            // pieces into them, so it reads a file with such a type in a
            // later piece (6 of 6 files, session 23), but refuses one in
            // the first piece or in any piece's `Cells`, which it makes
            // per piece (3 of 3).
            Some(
                if self.pieces > 1
                    && matches!(
                        holder,
                        Holder::PointData | Holder::CellData | Holder::Points
                    )
                {
                    format!(
                        "array \"{name}\" of piece {} has type \"{ty}\", which is not a VTK \
                         data type (VTK reads the piece's values as the first piece's type, \
                         vtkio 0.7 as Float64)",
                        self.pieces
                    )
                } else {
                    format!(
                        "array \"{name}\" has type \"{ty}\", which is not a VTK data type \
                         (VTK refuses the file; vtkio 0.7 would read it as Float64)"
                    )
                },
            )
        } else if !formats
            .iter()
            .any(|f| matches!(*f, "ascii" | "binary" | "appended"))
        {
            // (`values` gives an escaped value both as written and read.)
            // (Made `ascii` or `appended` before, as VTK reads it, where
            // the element has one format: `formats_as_vtk_reads`.)
            Some(format!(
                "array \"{name}\" has format {formats:?}, not ascii, binary or appended"
            ))
        } else if formats.contains(&"appended") && values(attrs, "offset").is_empty() {
            // vtkio takes offset 0: the first appended array's data. VTK
            // reads the element's own text as ASCII numbers (VTK 9.7.2,
            // session 12: it read "0 2 4 6 8" so, and refused base64 text
            // as too short), which no writer writes.
            Some(format!(
                "array \"{name}\" is appended but has no offset (VTK would read the \
                 element's own text as ASCII numbers, vtkio 0.7 the first appended array)"
            ))
        } else {
            None
        };
        if let Some((holder, held)) = frames.last_mut() {
            // (Later arrays of a name in `Cells`, point and cell data were
            // blanked before, as VTK skips them: `as_vtk_reads`.)
            let refusal = match holder {
                // VTK 9.7.2: "A piece is missing its Points element or
                // element does not have exactly 1 array" (session 14; a
                // second array valid, corrupt, `String` or of type `Foo`).
                Holder::Points if !held.is_empty() => Some(
                    "the Points element holds more than one data array (VTK refuses the \
                     file; vtkio 0.7 would read one of them)"
                        .to_string(),
                ),
                // VTK makes no coordinates or connectivity of a String or
                // Bit array (bits: 0 and 1); vtkio reads either as Float64.
                Holder::Points | Holder::Cells
                    if matches!(ty, "String" | "Bit")
                        && (*holder == Holder::Points || CELL_ARRAYS.contains(&name.as_str())) =>
                {
                    Some(format!(
                        "the {} array \"{name}\" has type {ty}, which VTK does not read \
                         as {} (vtkio 0.7 would read it as Float64)",
                        if *holder == Holder::Points {
                            "Points"
                        } else {
                            "Cells"
                        },
                        if *holder == Holder::Points {
                            "coordinates"
                        } else {
                            "connectivity"
                        },
                    ))
                }
                _ => None,
            };
            self.refusal = self.refusal.take().or(refusal);
            held.insert(name);
        }
        self.refusal = self.refusal.take().or(refusal);
    }

    /// Note a start tag below the root; what of its text to keep.
    fn open(&mut self, name: &[u8], attrs: &[(String, String)]) -> TextOf {
        if let Some(i) = self.pending_unread.take() {
            return TextOf::Unread(i);
        }
        if self.compressors.is_empty() {
            if name == b"DataArray" && values(attrs, "format").contains(&"binary") {
                self.counted.push(CountedArray {
                    name: values(attrs, "Name")
                        .first()
                        .map_or(String::new(), |n| n.to_string()),
                    ..CountedArray::default()
                });
                return TextOf::Counted(self.counted.len() - 1);
            }
            return TextOf::Nothing;
        }
        match name {
            b"DataArray" => {
                let array = values(attrs, "Name")
                    .first()
                    .copied()
                    .unwrap_or("")
                    .to_string();
                let format = values(attrs, "format");
                if format.contains(&"appended") {
                    let offsets = values(attrs, "offset");
                    if offsets.is_empty() {
                        self.offsets.push((0, array.clone()));
                    }
                    self.offsets.extend(
                        offsets
                            .iter()
                            .filter_map(|v| stream_count(v, u32::MAX.into()))
                            .map(|v| (v as usize, array.clone())),
                    );
                }
                if format.contains(&"binary") {
                    TextOf::InlineArray(array)
                } else {
                    TextOf::Nothing
                }
            }
            b"AppendedData" => TextOf::AppendedData,
            _ => TextOf::Nothing,
        }
    }

    fn keep(&mut self, of: Option<&TextOf>, run: Run) {
        match of {
            Some(TextOf::InlineArray(name)) => self.inline.push(run.finish(name.clone())),
            Some(&TextOf::Unread(i)) => {
                if let Some(array) = self.unread.get_mut(i) {
                    // Untrimmed: VTK reads `inf` as a float array's last
                    // value only where white space follows it.
                    array.text = run.text;
                }
            }
            Some(TextOf::AppendedData) => {
                let kept = run.finish(String::new());
                if let Some(blob) = kept.text.strip_prefix(b"_") {
                    self.appended.push(KeptRun {
                        name: String::new(),
                        text: blob.to_vec(),
                        at: kept.at.map(|a| a + 1),
                    });
                }
            }
            _ => {}
        }
    }

    /// The root's `compressor`, `header_type` and `byte_order`, as vtkio's
    /// `Compressor` (any other name is none), `ScalarType` (any other name
    /// is `Float64`) and `ByteOrder` read them; nothing if no compressor.
    fn encoding(&mut self, root: &[(String, String)]) {
        // As VTK reads it: references replaced, and an empty value none
        // (`XmlArrays::read_header_type`).
        let header_type = vtk_value(root, "header_type");
        self.header64 = header_type == Some("UInt64");
        // VTK reads 32- and 64-bit headers only ("Unsupported header_type",
        // and nothing of the file; a fuzzed `UInt48`, session 9).
        if let Some(other) = header_type.filter(|t| !matches!(*t, "" | "UInt32" | "UInt64")) {
            self.refusal = self.refusal.take().or(Some(format!(
                "header_type \"{other}\" is not UInt32 or UInt64 (VTK refuses the file)"
            )));
        }
        self.big_endian_root = values(root, "byte_order").first() == Some(&"BigEndian");
        for v in values(root, "compressor") {
            let c = match v {
                "vtkZLibDataCompressor" => Compressor::Zlib,
                "vtkLZ4DataCompressor" => Compressor::Lz4,
                "vtkLZMADataCompressor" => Compressor::Lzma,
                _ => continue,
            };
            if !self.compressors.contains(&c) {
                self.compressors.push(c);
            }
        }
        if self.compressors.is_empty() {
            return;
        }
        // vtkio is handed the header type VTK reads: an empty one as UInt32.
        let types = [header_type.map(|t| if t.is_empty() { "UInt32" } else { t })];
        let mut orders: Vec<bool> = values(root, "byte_order")
            .iter()
            .map(|o| *o == "BigEndian")
            .collect();
        if orders.is_empty() {
            orders.push(false);
        }
        for &t in &types {
            for &big_endian in &orders {
                let layout = HeaderLayout {
                    width: if t == Some("UInt64") { 8 } else { 4 },
                    header_bytes: match t {
                        None | Some("Int32" | "UInt32" | "Float32") => 4,
                        Some("Int8" | "UInt8") => 1,
                        Some("Int16" | "UInt16") => 2,
                        Some(_) => 8,
                    },
                    big_endian,
                };
                if !self.layouts.contains(&layout) {
                    self.layouts.push(layout);
                }
            }
        }
    }

    /// Refuse a file whose pieces do not declare the same arrays: in each
    /// of point data, cell data, points and cells, the same names, types
    /// and numbers of components, in the same order. VTK makes its output
    /// arrays from the first piece's declarations and reads every piece's
    /// data into them by position, so a later piece's `Int32` density was
    /// read as its bits' floats, a `Float64` one rounded to `Float32`, and a
    /// later piece's extra array made VTK 9.7.2 crash; vtkio reads each piece
    /// by its own (fuzz/vtk_mutants.py on multi-piece files, session 9: of
    /// 14,731 mutants, 11 read other values than VTK, 123 VTK refused and 48
    /// crashed it). No writer gives pieces different arrays.
    fn check_pieces(&self) -> Option<String> {
        let key = |a: &PieceArray| {
            (
                a.holder,
                a.name.clone(),
                a.ty.clone(),
                a.components,
                a.abstract_array,
            )
        };
        // One pass (a file may have many pieces).
        let mut by_piece: Vec<Vec<_>> = vec![Vec::new(); self.pieces.max(1)];
        for a in &self.piece_arrays {
            if let Some(arrays) = by_piece.get_mut(a.piece) {
                arrays.push(key(a));
            }
        }
        let first = &by_piece[0];
        for (piece, arrays) in by_piece.iter().enumerate().skip(1) {
            if arrays == first {
                continue;
            }
            let at = arrays
                .iter()
                .zip(first)
                .position(|(a, b)| a != b)
                .unwrap_or(arrays.len().min(first.len()));
            let count = |c: Option<u64>| c.map_or("no valid".to_string(), |c| c.to_string());
            let what = match (arrays.get(at), first.get(at)) {
                (Some(a), Some(b)) if a.1 == b.1 && a.2 != b.2 => {
                    format!(
                        "its \"{}\" is {} where the first piece's is {}",
                        a.1, a.2, b.2
                    )
                }
                (Some(a), Some(b)) if a.1 == b.1 && a.3 != b.3 => format!(
                    "its \"{}\" has {} components where the first piece's has {}",
                    a.1,
                    count(a.3),
                    count(b.3)
                ),
                (Some(a), Some(b)) if a.1 == b.1 => {
                    format!("its \"{}\" is another element or in another place", a.1)
                }
                (Some(a), Some(b)) => {
                    format!("\"{}\" where the first piece has \"{}\"", a.1, b.1)
                }
                (Some(a), None) => format!("\"{}\", which the first piece does not have", a.1),
                (None, _) => format!("{} arrays, the first piece {}", arrays.len(), first.len()),
            };
            return Some(format!(
                "piece {} declares other arrays than the first piece ({what}); VTK reads \
                 every piece into the first piece's arrays",
                piece + 1
            ));
        }
        None
    }

    /// Tally a text chunk of counted array `i`.
    fn count(&mut self, i: usize, text: &[u8]) {
        let Some(a) = self.counted.get_mut(i) else {
            return;
        };
        if a.head.len() < 12 {
            let chars = text.iter().filter(|b| !b.is_ascii_whitespace());
            a.head.extend(chars.take(12 - a.head.len()));
        }
        // White space is rare in base64 text (VTK writes an array's on one
        // line): counted with SIMD searches, the pass costs a few percent of
        // reading the file (the XML syntax check refuses form feeds).
        let spaces = memchr::memchr3_iter(b' ', b'\n', b'\r', text).count()
            + memchr::memchr_iter(b'\t', text).count();
        a.chars += (text.len() - spaces) as u64;
        a.pads += memchr::memchr_iter(b'=', text).count() as u64;
    }

    /// Refuse an uncompressed inline binary array whose header's byte
    /// count is not the number of bytes that follow it. vtkio 0.7 reads the
    /// bytes that follow whatever the header says; VTK reads as many as the
    /// header says, and refuses the file when they are not what the array
    /// needs ("The data array in the element may be too short", "the
    /// \"types\" array is not long enough"). Found with fuzz/vtk_mutants.py
    /// (session 9): 88 mutants with a smaller header number, read by
    /// psi-render, refused by VTK 9.7.2. Where both the header and the
    /// bytes give at least what VTK reads of the array, VTK reads it
    /// (session 12, finding 52), and so does psi-render.
    fn check_counted(&self) -> Option<String> {
        let hb: usize = if self.header64 { 8 } else { 4 };
        for a in &self.counted {
            // Text that is not whole base64 groups vtkio refuses.
            let header = a
                .head
                .get(..b64_len(hb))
                .and_then(|c| BASE64.decode(c).ok())
                .filter(|h| h.len() >= hb && a.chars % 4 == 0);
            let Some(header) = header else {
                continue;
            };
            let stored = header_number(&header[..hb], self.big_endian_root);
            let follow = (a.chars / 4 * 3).saturating_sub(a.pads + hb as u64);
            // Both at least what VTK reads: it reads that (and vtkio is
            // handed the array cut to it, `cut_excess`).
            let wanted = a
                .read
                .and_then(|i| self.read_arrays.get(i))
                .and_then(|r| self.wanted_bytes(r));
            if stored != follow && !wanted.is_some_and(|n| stored >= n && follow >= n) {
                return Some(format!(
                    "the binary array \"{}\" has a header giving {stored} bytes, where \
                     {follow} follow it: the header or the data are corrupt",
                    a.name
                ));
            }
        }
        None
    }

    /// Refuse an uncompressed appended array whose header's byte count is
    /// less than its type and length need. vtkio reads as many values as
    /// the piece needs from the array's offset on, whatever the header
    /// says, and so reads past a short array into the next one's header and
    /// data; VTK refuses the file ("The data array in the element may be
    /// too short"). Found with fuzz/vtk_mutants.py: an appended `Int8`
    /// density retyped `UInt16` read 10 bytes of a 5-byte array. A count
    /// giving more VTK reads the wanted values of (session 12, finding 52),
    /// and vtkio is handed the array cut to them ([`XmlArrays::cut_excess`]).
    /// Checked on the base64 text before that cut (raw appended data is
    /// re-encoded before), for the point, cell and `Points`/`Cells` arrays.
    pub(crate) fn check_appended(&self, xml: &[u8], vtk: &vtkio::model::Vtk) -> Result<(), String> {
        use vtkio::model::{DataSet, Piece, VertexNumbers};
        if !self.compressors.is_empty() || self.appended_arrays.is_empty() {
            return Ok(());
        }
        let DataSet::UnstructuredGrid { pieces, .. } = &vtk.data else {
            return Ok(());
        };
        let Some(blob) = self.appended_blob(xml) else {
            return Ok(()); // vtkio refuses it
        };
        let hb: usize = if self.header64 { 8 } else { 4 };
        // Each piece's point- and cell-data array lengths by name (the first
        // of a name), in maps: a file may have thousands of arrays.
        let lengths: Vec<[HashMap<&str, usize>; 2]> = pieces
            .iter()
            .map(|piece| {
                fn by_name(attrs: &[vtkio::model::Attribute]) -> HashMap<&str, usize> {
                    use vtkio::model::Attribute;
                    let mut m = HashMap::new();
                    for x in attrs {
                        if let Attribute::DataArray(d) = x {
                            m.entry(d.name.as_str()).or_insert(d.data.len());
                        }
                    }
                    m
                }
                match piece {
                    Piece::Inline(p) => [by_name(&p.data.point), by_name(&p.data.cell)],
                    _ => [HashMap::new(), HashMap::new()],
                }
            })
            .collect();
        for a in &self.appended_arrays {
            if a.offset >= blob.len() {
                return Err(format!(
                    "the appended array \"{}\" starts at offset {}, past the appended data's \
                     {} bytes (VTK refuses the file)",
                    a.name,
                    a.offset,
                    blob.len()
                ));
            }
            let Some(Piece::Inline(piece)) = pieces.get(a.piece) else {
                continue;
            };
            let Some(size) = type_size(&a.ty) else {
                continue;
            };
            let lengths = &lengths[a.piece];
            let in_attrs = |point: bool| lengths[usize::from(!point)].get(a.name.as_str()).copied();
            let count = match (a.holder, a.name.as_str(), &piece.cells.cell_verts) {
                // Field data, String and Bit arrays: `unread`.
                (Holder::PointData, ..) => in_attrs(true),
                (Holder::CellData, ..) => in_attrs(false),
                (Holder::Points, ..) => Some(piece.points.len()),
                (Holder::Cells, "types", _) => Some(piece.cells.types.len()),
                (Holder::Cells, "offsets", VertexNumbers::XML { offsets, .. }) => {
                    Some(offsets.len())
                }
                (Holder::Cells, "connectivity", VertexNumbers::XML { connectivity, .. }) => {
                    Some(connectivity.len())
                }
                _ => None,
            };
            let Some(count) = count else { continue };
            let chars = hb.div_ceil(3) * 4;
            let header = blob
                .get(a.offset..a.offset + chars)
                .and_then(|c| BASE64.decode(c).ok())
                .filter(|h| h.len() >= hb);
            let Some(header) = header else { continue };
            let stored = header_number(&header[..hb], self.big_endian_root);
            let needed = (count as u64).saturating_mul(size as u64);
            // More VTK reads the first of, and vtkio was handed the array
            // cut to those (`cut_excess`).
            if stored < needed {
                return Err(format!(
                    "the appended array \"{}\" stores {stored} bytes, where its type {} and \
                     its {count} values need {needed} (VTK refuses the file; vtkio 0.7 would \
                     read past it into the next array)",
                    a.name, a.ty
                ));
            }
        }
        Ok(())
    }

    /// Refuse a file with a point- or cell-data array vtkio 0.7 dropped:
    /// it drops every array it cannot decode without a word
    /// (`filter_map(.ok())`: data that are corrupt or of the wrong length),
    /// where VTK refuses the file ("Cannot read point data array"). Found
    /// by comparing with VTK 9.7.2: 64 fuzzed files read a mesh VTK does
    /// not. `String` and `Bit` arrays, which vtkio cannot read at all, may
    /// be missing; psi-render refuses them as its scalar. Where the array
    /// is ASCII, the word it holds that vtkio could not read, in the file
    /// it was `handed`, is named.
    pub(crate) fn check_dropped(
        &self,
        vtk: &vtkio::model::Vtk,
        handed: &[u8],
    ) -> Result<(), String> {
        use vtkio::model::{Attribute, DataSet, Piece};
        let DataSet::UnstructuredGrid { pieces, .. } = &vtk.data else {
            return Ok(()); // refused by name when the mesh is taken
        };
        fn names(attrs: &[vtkio::model::Attribute]) -> Vec<&str> {
            use vtkio::model::Attribute;
            attrs
                .iter()
                .flat_map(|a| match a {
                    Attribute::DataArray(d) => vec![d.name.as_str()],
                    Attribute::Field { data_array, .. } => {
                        data_array.iter().map(|f| f.name.as_str()).collect()
                    }
                })
                .collect()
        }
        let mut declared_by_piece: HashMap<usize, Vec<&DeclaredArray>> = HashMap::new();
        for a in &self.attribute_arrays {
            if !matches!(a.ty.as_str(), "String" | "Bit") {
                declared_by_piece.entry(a.piece).or_default().push(a);
            }
        }
        for (i, piece) in pieces.iter().enumerate() {
            let Piece::Inline(piece) = piece else {
                continue;
            };
            // vtkio returns an array of the wrong length as it is; VTK
            // refuses the file ("The data array in the element may be too
            // short", fuzz/vtk_mutants.py).
            let counts = [
                (&piece.data.point, piece.points.len() / 3, "point", "points"),
                (&piece.data.cell, piece.cells.types.len(), "cell", "cells"),
            ];
            for (attrs, n, kind, what) in counts {
                for a in attrs {
                    if let Attribute::DataArray(d) = a {
                        let want = n.saturating_mul(d.num_comp());
                        if d.data.len() != want {
                            return Err(format!(
                                "the {kind}-data array \"{}\" holds {} values for {n} {what} \
                                 of {} components (VTK refuses the file)",
                                d.name,
                                d.data.len(),
                                d.num_comp()
                            ));
                        }
                    }
                }
            }
            // Counted by (point data?, name): of two arrays of one name,
            // vtkio may have dropped one (fuzz/vtk_mutants.py). In maps, not
            // by a search per array: a file may declare thousands.
            let mut kept: HashMap<(bool, &str), usize> = HashMap::new();
            for (point, attrs) in [(true, &piece.data.point), (false, &piece.data.cell)] {
                for n in names(attrs) {
                    *kept.entry((point, n)).or_default() += 1;
                }
            }
            let declared = declared_by_piece.get(&i).map_or(&[][..], Vec::as_slice);
            let mut named: HashMap<(bool, &str), usize> = HashMap::new();
            for a in declared {
                *named.entry((a.point, a.name.as_str())).or_default() += 1;
            }
            for a in declared {
                let key = (a.point, a.name.as_str());
                if kept.get(&key).copied().unwrap_or(0) >= named[&key] {
                    continue;
                }
                let (kind, count) = if a.point {
                    ("point", "NumberOfPoints")
                } else {
                    ("cell", "NumberOfCells")
                };
                return Err(match cut::dropped_ascii_word(handed, i, a.point, &a.name) {
                    Some(word) => format!(
                        "the {kind}-data array \"{}\" could not be read: it holds {word}",
                        a.name
                    ),
                    None => format!(
                        "the {kind}-data array \"{}\" could not be read: its data are corrupt \
                         or do not match the piece's {count}",
                        a.name
                    ),
                });
            }
        }
        Ok(())
    }

    /// Refuse what VTK refuses and vtkio would read some way of its own: a
    /// data array of a type VTK does not know (vtkio 0.7 reads any name it
    /// does not know, a misspelling alike, as `Float64`, and would give
    /// numbers that are not in the file), a second data array in `Points`
    /// (VTK refuses it, vtkio reads one); and a scalar `name` that is not
    /// numeric.
    pub(crate) fn check_arrays(&self, name: &str) -> Result<(), String> {
        if let Some(refusal) = &self.refusal {
            return Err(refusal.clone());
        }
        // What a grid without cells is refused for, before its empty
        // compressed arrays are (VTK writes them as 0 blocks).
        if !self.piece_sizes.is_empty() && self.piece_sizes.iter().all(|s| s[1] == Some(0)) {
            return Err("the mesh has no cells".to_string());
        }
        // VTK reads a numeric `Array` element as a data array; vtkio skips
        // it, and the scalar would be "not found" (session 12,
        // `vtk_differential.py --refused`: a density written so).
        let as_data_array = |a: &&PieceArray| a.holder == Holder::PointData && a.name == name;
        let abstract_only = self
            .piece_arrays
            .iter()
            .filter(as_data_array)
            .all(|a| a.abstract_array);
        if let Some(a) = self.piece_arrays.iter().find(as_data_array) {
            if abstract_only {
                return Err(format!(
                    "the point array \"{name}\" is an <Array> element (of type {}), which \
                     VTK reads but psi-render's VTK XML reader (vtkio 0.7) does not; write it \
                     as a <DataArray>, as VTK writes numeric arrays",
                    a.ty
                ));
            }
        }
        // VTK reads a `Points` element's one array whichever element holds
        // it; vtkio only a `DataArray` ("missing field `DataArray`";
        // session 20, a fuzzed `Array` of points VTK read).
        let mut points: HashMap<usize, bool> = HashMap::new();
        for a in self
            .piece_arrays
            .iter()
            .filter(|a| a.holder == Holder::Points)
        {
            *points.entry(a.piece).or_insert(true) &= a.abstract_array;
        }
        if points.values().any(|&abstract_only| abstract_only) {
            return Err(
                "the points are an <Array> element, which VTK reads but psi-render's \
                        VTK XML reader (vtkio 0.7) does not; write them as a <DataArray>, as \
                        VTK writes points"
                    .to_string(),
            );
        }
        // VTK 9.7.2 refuses this pair of types, in every encoding, and no
        // other ("Cannot read cell data from Cells. Offset array type is
        // invalid"; session 20, all 64 pairs of integer types tried).
        // (Each piece's first of each, in one pass: a search for every
        // piece is quadratic in a file of 65,536 pieces.)
        let mut pairs: HashMap<usize, [Option<&str>; 2]> = HashMap::new();
        for a in self
            .read_arrays
            .iter()
            .filter(|a| a.holder == Holder::Cells)
        {
            let k = match a.name.as_str() {
                "connectivity" => 0,
                "offsets" => 1,
                _ => continue,
            };
            let pair = pairs.entry(a.piece).or_default();
            pair[k] = pair[k].or(Some(a.ty.as_str()));
        }
        if pairs
            .values()
            .any(|p| *p == [Some("UInt64"), Some("Int32")])
        {
            return Err(
                "the cells' connectivity is UInt64 and their offsets Int32, a pair of \
                        types VTK refuses (\"Offset array type is invalid\")"
                    .to_string(),
            );
        }
        let scalar = self
            .attribute_arrays
            .iter()
            .filter(|a| a.point && a.name == name);
        for a in scalar {
            if !VTK_TYPES[..10].contains(&a.ty.as_str()) {
                return Err(format!(
                    "point array \"{name}\" is a {} array; psi-render needs a numeric scalar",
                    a.ty
                ));
            }
        }
        Ok(())
    }
}

/// A start tag's attributes by local name (as the deserializer matches
/// them), each value both unescaped and as written when the two differ;
/// attributes quick-xml cannot read are skipped.
/// Why VTK refuses an element named `local` in `parent`: VTK 9.7.2 takes
/// every element of point, cell and field data for an array, and the one
/// element of `Points` for the points (finding 88, session 22: an
/// `<InformationKey>`, `<Foo/>` or `<dataarray>` put there made it refuse
/// the file, "Invalid Array", "Missing word type attribute", "A piece is
/// missing its Points element", where vtkio skips them; in `Cells`,
/// `Piece` and `UnstructuredGrid` VTK skips them too).
fn not_an_array(parent: Holder, local: &[u8]) -> Option<String> {
    let (Holder::PointData | Holder::CellData | Holder::FieldData | Holder::Points) = parent else {
        return None;
    };
    if matches!(local, b"DataArray" | b"Array") {
        return None;
    }
    let holder = match parent {
        Holder::PointData => "PointData",
        Holder::CellData => "CellData",
        Holder::FieldData => "FieldData",
        _ => "Points",
    };
    Some(format!(
        "<{holder}> holds a <{}> element, which VTK reads as an array and refuses the file \
         for (vtkio would skip it)",
        String::from_utf8_lossy(local)
    ))
}

/// The content of an inline array as VTK reads it: VTK 9.7.2 reads an
/// array's data from the file's bytes after its start tag (`vtkXMLDataParser`
/// seeks there), not from the XML parser's text, so markup or a reference
/// inside the data is read as data. Finding 87 (session 22): a comment, a
/// processing instruction or a CDATA section before an ASCII or base64
/// array's data, or a character reference in them, made VTK refuse the
/// file ("Cannot read point data array … may be too short", "Error reading
/// uncompressed binary data header") or read other values (`0.&#56;` as 0,
/// a comment inside base64 as 6 wrong densities), where psi-render read
/// them as XML; markup after the data VTK reads is harmless. The same holds
/// for the appended data, which VTK reads from the bytes after its `_`.
struct InlineContent {
    /// `open.len()` inside the array: its own content's depth.
    depth: usize,
    /// The array, or the appended data, in words.
    what: String,
    /// The first markup met in it: text after it is read by VTK as data
    /// after the markup's bytes (vtkio joins the text across a comment, a
    /// processing instruction or a CDATA section).
    markup: Option<&'static str>,
    /// Text met in it.
    data: bool,
    /// An element met after the text: what follows is not read.
    closed: bool,
}

impl InlineContent {
    /// Note an event of the array's own content; what VTK would read in
    /// the data, if anything. Text after an element that follows the data
    /// (VTK writes `InformationKey`s there) is read by neither: vtkio
    /// reads the text before it, VTK the bytes it wants.
    fn event(&mut self, e: &quick_xml::events::Event) -> Option<&'static str> {
        use quick_xml::events::Event;
        if self.closed {
            return None;
        }
        let blank = |b: &[u8]| b.iter().all(u8::is_ascii_whitespace);
        let markup = match e {
            Event::Text(t) if blank(t) => return None,
            Event::Text(t) => {
                self.data = true;
                return self.markup.or_else(|| {
                    memchr::memchr(b'&', t).map(|_| "a character or entity reference")
                });
            }
            Event::CData(c) if !blank(c) => return Some("a CDATA section"),
            Event::CData(_) => "a CDATA section",
            Event::Comment(_) => "a comment",
            Event::PI(_) => "a processing instruction",
            Event::Start(_) | Event::Empty(_) if self.data => {
                self.closed = true;
                return None;
            }
            Event::Start(_) | Event::Empty(_) => "an element",
            _ => return None,
        };
        self.markup.get_or_insert(markup);
        None
    }
}

/// The element of start tag `e`, or an attribute of it that VTK or vtkio
/// reads, whose name has a namespace prefix (`x:DataArray`, `x:Name`), in
/// words. quick-xml and vtkio take such a name for the name after the
/// prefix; VTK (expat without namespaces) keeps it as written, an element
/// or attribute it does not know (finding 88, session 22: a prefix put on
/// each element of 6 seeds made VTK refuse the file or read no cells, or
/// skip a point-data array, where psi-render read them all). A prefixed
/// attribute of another name (`xsi:schemaLocation`) both skip.
fn prefixed_name(e: &quick_xml::events::BytesStart) -> Option<String> {
    /// The attributes vtkio 0.7 reads (its `xml.rs`), and those of VTK's
    /// it does not.
    const READ: [&[u8]; 31] = [
        b"Extent",
        b"GhostLevel",
        b"Name",
        b"Normals",
        b"NumberOfCells",
        b"NumberOfComponents",
        b"NumberOfLines",
        b"NumberOfPoints",
        b"NumberOfPolys",
        b"NumberOfStrips",
        b"NumberOfVerts",
        b"Origin",
        b"RangeMax",
        b"RangeMin",
        b"Scalars",
        b"Source",
        b"Spacing",
        b"TCoords",
        b"Tensors",
        b"Vectors",
        b"WholeExtent",
        b"byte_order",
        b"compressor",
        b"encoding",
        b"format",
        b"header_type",
        b"info",
        b"offset",
        b"type",
        b"version",
        b"NumberOfTuples",
    ];
    let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
    if name.contains(':') {
        return Some(format!("the element <{name}>"));
    }
    e.attributes().with_checks(false).flatten().find_map(|a| {
        let key = a.key.as_ref();
        let local = a.key.local_name();
        (key.contains(&b':') && READ.contains(&local.as_ref()))
            .then(|| format!("the attribute {} of <{name}>", String::from_utf8_lossy(key)))
    })
}

fn attribute_values(e: &quick_xml::events::BytesStart) -> Vec<(String, String)> {
    let mut out = Vec::new();
    for a in e.attributes().with_checks(false).flatten() {
        let key = String::from_utf8_lossy(a.key.local_name().as_ref()).into_owned();
        let raw = String::from_utf8_lossy(&a.value).into_owned();
        if let Ok(v) = a.unescape_value() {
            if *v != *raw {
                out.push((key.clone(), v.into_owned()));
            }
        }
        out.push((key, raw));
    }
    out
}

fn values<'a>(attrs: &'a [(String, String)], name: &str) -> Vec<&'a str> {
    attrs
        .iter()
        .filter(|(k, _)| k == name)
        .map(|(_, v)| v.as_str())
        .collect()
}

/// The value of a start tag's attribute `name` as VTK reads it, its
/// references replaced (`&#51;6` is `36`), if the tag gives it once.
/// ([`attribute_values`] lists an attribute written with a reference twice:
/// as it reads, then as written.)
pub(super) fn vtk_value<'a>(attrs: &'a [(String, String)], name: &str) -> Option<&'a str> {
    match values(attrs, name).as_slice() {
        [v] => Some(v),
        [v, written] if written.contains('&') && v != written => Some(v),
        _ => None,
    }
}

/// A field-data array's tuples and components as VTK reads them
/// (`vtkXMLReader::ReadFieldData`, `vtkXMLReader::CreateArray`): a
/// `NumberOfTuples` missing or not a number is 0 tuples, and the array is
/// read empty; `NumberOfComponents` as [`array_components`] reads it. VTK
/// 9.7.2 read all such files of 4 seeds as a mesh with the field array of
/// that size (session 23; psi-render had refused them saying VTK reads
/// nothing of them); it crashed on or read nothing of
/// `NumberOfTuples="-1"` (4 of 4; it read the 2 whose array was a
/// `String` one): those are `None`, refused.
fn field_array_size(attrs: &[(String, String)]) -> (Option<u64>, Option<u64>) {
    let first = |k| values(attrs, k).first().copied();
    let tuples = match first("NumberOfTuples").map(stream_integer::<i64>) {
        None | Some(None) => Some(0),
        Some(Some(n)) => u64::try_from(n).ok(),
    };
    let components = array_components(first("NumberOfComponents"));
    (tuples, components)
}

/// The largest `vtkIdType` (a count of points, cells or tuples, and an
/// offset: `vtkTypeInt64`). (A number of components, an `int`, is read by
/// [`array_components`].)
pub(super) const ID_MAX: u64 = i64::MAX as u64;

/// A count or offset attribute as VTK reads it ([`stream_integer`]), when
/// that is a number from 0 to `max`: `8x`, `+8` and `8.5` are 8.
/// (Session 23: session 22's attribute probes had 231 files psi-render
/// refused with "an attribute VTK reads as an integer is not one" and 103
/// with "bad offset", which VTK read so.)
pub(crate) fn stream_count(v: &str, max: u64) -> Option<u64> {
    stream_integer::<i64>(v)
        .and_then(|n| u64::try_from(n).ok())
        .filter(|&n| n <= max)
}

/// Why an array whose `NumberOfComponents` [`array_components`] does not
/// read is refused. (Of the 117 such files of session 24's probes, VTK
/// 9.7.2 crashed on 28, took more than 10 s over 70 and refused 9; it read
/// 3 of white space, and 7 where the array was a later piece's, which it
/// reads into the first piece's arrays: those are refused as such.)
fn unread_components(name: &str) -> String {
    format!(
        "the array \"{name}\" has a NumberOfComponents that is negative, out of range or \
         white space (VTK crashes on, refuses or takes minutes over such files)"
    )
}

/// An array's `NumberOfComponents` as VTK reads it
/// (`vtkXMLReader::CreateArray`): none is 1, and so is an empty value (VTK
/// keeps no empty attribute, `vtkXMLDataElement::SetAttribute`), one the
/// stream reads no number from (`x`: the stream stores 0, and the array
/// keeps its 1) and 0 (`vtkAbstractArray` clamps it to 1). `None` for
/// the values VTK cannot read: negative (VTK crashed on a field array's
/// `-1`, 4 of 4, session 23), out of `int`'s range (the stream stores
/// `INT_MAX`, for which VTK names as many components: more than 10 s on
/// 62 files, session 24) and white space only (the stream stores nothing,
/// and VTK counts on an undefined value: of 16 files it read 3, refused 5
/// and took more than 10 s over 8).
pub(super) fn array_components(v: Option<&str>) -> Option<u64> {
    use super::legacy_layout::{is_space, stream_digits};
    let Some(v) = v.filter(|v| !v.is_empty()) else {
        return Some(1);
    };
    match stream_integer::<i32>(v) {
        Some(0) => Some(1),
        Some(n) => u64::try_from(n).ok(),
        // No digits (not too many), in more than white space.
        None if !stream_digits(v.as_bytes()).iter().any(u8::is_ascii_digit)
            && !v.bytes().all(is_space) =>
        {
            Some(1)
        }
        None => None,
    }
}

/// An integer attribute as VTK reads it (`vtkXMLDataElement::
/// GetScalarAttribute`, an `std::istringstream >>` of the type `T`): white
/// space skipped, a sign, and the digits up to the first other character
/// (`8x` is 8, `1.5` is 1, `0x10` is 0); `None` where the stream fails, on
/// no digit or a number out of `T`'s range (C++11 sets the fail bit).
fn stream_integer<T: TryFrom<i128>>(v: &str) -> Option<T> {
    use super::legacy_layout::stream_digits;
    // The sign and digits, read as the legacy walk reads a whole word.
    T::try_from(super::legacy_layout::integer(stream_digits(v.as_bytes()))?).ok()
}
