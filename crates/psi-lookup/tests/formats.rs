//! The two table file formats: round trips, the byte layout of `.psit` v1 as
//! `docs/table-format.md` specifies it, every refusal with its exact
//! [`TableError`] variant, and bytes that must never panic the reader.

use std::panic::{catch_unwind, AssertUnwindSafe};

use psi_lookup::format::{self, psit, Format, EXR_MAGIC, FORMAT_VERSION};
use psi_lookup::mapping::MappingError;
use psi_lookup::{AxisMapping, Precision, PsiTable, TableError, TableMeta, MAX_ENTRIES, MAX_SIDE};

/// Fixed seed of the mutation loop, so a failure reproduces.
const SEED: u64 = 0x7ab1_e5ee_d000_2026;
/// Single-byte mutations tried per format.
const MUTATIONS: usize = 2_000;

/// SplitMix64: a tiny seeded generator.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
}

fn mapping(text: &str) -> AxisMapping {
    text.parse().unwrap()
}

/// Every kind the lookup specialises on (P = 1, ½, ¼, general), with and
/// without a scale.
const MAPPINGS: [&str; 6] = [
    "power:1",
    "power:0.5",
    "power:0.25",
    "power:0.37",
    "power:0.25,scale=2",
    "power:0.5,scale=0.125",
];

/// A table with entries in [0, 1] that are not representable in f16 (so the
/// f16 round trip has something to round), plus exact 0 and 1.
fn table(w: usize, h: usize, back: &str, front: &str, precision: Precision) -> PsiTable {
    let mut values: Vec<f32> = (0..w * h)
        .map(|k| {
            let (i, j) = ((k % w) as f32, (k / w) as f32);
            1.0 / (1.0 + 0.313 * i + 0.771 * j * j)
        })
        .collect();
    values[0] = 1.0;
    values[w * h - 1] = 0.0;
    let meta = TableMeta {
        width: w,
        height: h,
        mapping_back: mapping(back),
        mapping_front: mapping(front),
        precision,
        tolerance: 1e-13,
        max_error_estimate: 3.25e-15,
        generator: "formats test".into(),
    };
    PsiTable::new(meta, values).unwrap()
}

fn small(precision: Precision) -> PsiTable {
    table(5, 3, "power:0.25,scale=2", "power:0.5,scale=3", precision)
}

fn decode(bytes: &[u8]) -> Result<PsiTable, TableError> {
    PsiTable::from_bytes(bytes)
}

fn err(bytes: &[u8]) -> TableError {
    match decode(bytes) {
        Ok(t) => panic!("decoded a {}×{} table", t.width(), t.height()),
        Err(e) => e,
    }
}

// ---------------------------------------------------------------- .psit bytes

fn u32_at(b: &[u8], off: usize) -> u32 {
    u32::from_le_bytes(b[off..off + 4].try_into().unwrap())
}
fn u64_at(b: &[u8], off: usize) -> u64 {
    u64::from_le_bytes(b[off..off + 8].try_into().unwrap())
}
fn f64_at(b: &[u8], off: usize) -> f64 {
    f64::from_le_bytes(b[off..off + 8].try_into().unwrap())
}
fn set_u32(b: &mut [u8], off: usize, v: u32) {
    b[off..off + 4].copy_from_slice(&v.to_le_bytes());
}
fn set_u64(b: &mut [u8], off: usize, v: u64) {
    b[off..off + 8].copy_from_slice(&v.to_le_bytes());
}
fn set_f64(b: &mut [u8], off: usize, v: f64) {
    b[off..off + 8].copy_from_slice(&v.to_le_bytes());
}
/// Recompute the header CRC (bytes 124..128 = CRC-32 of bytes 0..124).
fn fix_header_crc(b: &mut [u8]) {
    let crc = crc32fast::hash(&b[..124]);
    set_u32(b, 124, crc);
}
/// Recompute the payload CRC (bytes 28..32), then the header CRC.
fn fix_crcs(b: &mut [u8]) {
    let crc = crc32fast::hash(&b[psit::HEADER_BYTES..]);
    set_u32(b, 28, crc);
    fix_header_crc(b);
}
/// `.psit` bytes with one header field changed and both CRCs valid, so that
/// the reader gets past the checksums to the check under test.
fn psit_with(table: &PsiTable, edit: impl FnOnce(&mut Vec<u8>)) -> Vec<u8> {
    let mut b = psit::encode(table);
    edit(&mut b);
    fix_crcs(&mut b);
    b
}

fn assert_same(a: &PsiTable, b: &PsiTable) {
    assert_eq!(a.meta(), b.meta());
    assert_eq!(a.values().len(), b.values().len());
    for (k, (x, y)) in a.values().iter().zip(b.values()).enumerate() {
        assert_eq!(x.to_bits(), y.to_bits(), "entry {k}: {x} vs {y}");
    }
}

/// What a file of this precision gives back for `t`: entries rounded.
fn rounded(t: &PsiTable) -> Vec<f32> {
    let p = t.meta().precision;
    t.values().iter().map(|&v| p.round(v)).collect()
}

// ------------------------------------------------------------------ round trips

#[test]
fn round_trips_both_formats_both_precisions_every_mapping() {
    let mut formats = vec![Format::Psit];
    if cfg!(feature = "exr") {
        formats.push(Format::Exr);
    }
    let shapes = [(2, 2), (5, 3), (3, 7), (16, 16), (33, 2)];
    for format in formats {
        for precision in [Precision::F32, Precision::F16] {
            for (k, &(w, h)) in shapes.iter().enumerate() {
                for (m, back) in MAPPINGS.iter().enumerate() {
                    let front = MAPPINGS[(m + k + 1) % MAPPINGS.len()];
                    let t = table(w, h, back, front, precision);
                    let bytes = format::encode(&t, format).unwrap();
                    assert_eq!(Format::sniff(&bytes), Some(format));
                    let back_again = format::decode(&bytes).unwrap();
                    let what = format!("{format:?} {precision} {w}×{h} {back} / {front}");
                    assert_eq!(back_again.meta(), t.meta(), "{what}");
                    let want = rounded(&t);
                    for (i, (x, y)) in want.iter().zip(back_again.values()).enumerate() {
                        assert_eq!(x.to_bits(), y.to_bits(), "{what}: entry {i}");
                    }
                    // Encoding is deterministic and a second trip is exact.
                    assert_eq!(format::encode(&back_again, format).unwrap(), bytes);
                }
            }
        }
    }
}

#[test]
fn f16_rounds_to_half_precision() {
    let t = small(Precision::F16);
    let d = decode(&psit::encode(&t)).unwrap();
    let mut changed = 0;
    for (&orig, &got) in t.values().iter().zip(d.values()) {
        assert_eq!(got, half::f16::from_f32(orig).to_f32());
        assert!((got - orig).abs() <= orig * 2f32.powi(-11));
        changed += usize::from(got != orig);
    }
    assert!(changed > 0, "the test table should have entries f16 rounds");
}

#[test]
fn generator_is_truncated_to_28_bytes_on_a_char_boundary() {
    let mut meta = small(Precision::F32).meta().clone();
    // 27 ASCII bytes and a 2-byte character: the character does not fit.
    meta.generator = format!("{}é", "g".repeat(27));
    let t = PsiTable::new(meta, small(Precision::F32).values().to_vec()).unwrap();
    let d = decode(&psit::encode(&t)).unwrap();
    assert_eq!(d.meta().generator, "g".repeat(27));
}

// ---------------------------------------------------------- sniff, extensions

#[test]
fn sniff_tells_formats_by_content() {
    let p = psit::encode(&small(Precision::F32));
    assert_eq!(Format::sniff(&p), Some(Format::Psit));
    assert_eq!(Format::sniff(&psit::MAGIC), Some(Format::Psit));
    assert_eq!(Format::sniff(&EXR_MAGIC), Some(Format::Exr));
    assert_eq!(Format::sniff(&[]), None);
    assert_eq!(Format::sniff(&psit::MAGIC[..7]), None);
    assert_eq!(Format::sniff(&EXR_MAGIC[..3]), None);
    // The PNG signature shares the first byte with .psit.
    assert_eq!(Format::sniff(b"\x89PNG\r\n\x1a\n"), None);
    assert_eq!(Format::sniff(b"junk junk junk"), None);
    assert_eq!(psit::MAGIC, *b"\x89PSI\r\n\x1a\n");
}

#[test]
fn extensions_choose_the_format() {
    use std::path::Path;
    assert_eq!(
        Format::from_extension(Path::new("a.psit")),
        Some(Format::Psit)
    );
    assert_eq!(
        Format::from_extension(Path::new("a.PSIT")),
        Some(Format::Psit)
    );
    assert_eq!(
        Format::from_extension(Path::new("d/a.Exr")),
        Some(Format::Exr)
    );
    assert_eq!(Format::from_extension(Path::new("a.txt")), None);
    assert_eq!(Format::from_extension(Path::new("psit")), None);
    assert_eq!(Format::from_extension(Path::new("a.psit.tmp")), None);
}

// ------------------------------------------------------------ .psit layout

/// Every field at the offset docs/table-format.md gives.
#[test]
fn psit_header_layout_is_as_documented() {
    let t = table(
        5,
        3,
        "power:0.25,scale=2",
        "power:0.5,scale=3",
        Precision::F32,
    );
    let b = psit::encode(&t);
    assert_eq!(psit::HEADER_BYTES, 128);
    assert_eq!(b.len(), 128 + 5 * 3 * 4);
    assert_eq!(b[0..8], [0x89, 0x50, 0x53, 0x49, 0x0d, 0x0a, 0x1a, 0x0a]);
    assert_eq!(u32_at(&b, 8), 1);
    assert_eq!(FORMAT_VERSION, 1);
    assert_eq!(u32_at(&b, 12), 128);
    assert_eq!(u32_at(&b, 16), 5);
    assert_eq!(u32_at(&b, 20), 3);
    assert_eq!(u32_at(&b, 24), 32);
    assert_eq!(u32_at(&b, 28), crc32fast::hash(&b[128..]));
    assert_eq!(u32_at(&b, 32), 1);
    assert_eq!(u32_at(&b, 36), 1);
    assert_eq!(f64_at(&b, 40), 0.25);
    assert_eq!(f64_at(&b, 48), 2.0);
    assert_eq!(f64_at(&b, 56), 0.5);
    assert_eq!(f64_at(&b, 64), 3.0);
    assert_eq!(f64_at(&b, 72), 1e-13);
    assert_eq!(f64_at(&b, 80), 3.25e-15);
    assert_eq!(u64_at(&b, 88), 5 * 3 * 4);
    assert_eq!(&b[96..96 + 12], b"formats test");
    assert!(b[96 + 12..124].iter().all(|&c| c == 0));
    assert_eq!(u32_at(&b, 124), crc32fast::hash(&b[..124]));
    // Payload: row j (front node j) after row j − 1, column i = back node i.
    for j in 0..3 {
        for i in 0..5 {
            let off = 128 + (j * 5 + i) * 4;
            let v = f32::from_le_bytes(b[off..off + 4].try_into().unwrap());
            assert_eq!(Some(v), t.node(i, j));
        }
    }
    let h = psit::encode(&table(5, 3, "power:1", "power:1", Precision::F16));
    assert_eq!(u32_at(&h, 24), 16);
    assert_eq!(u64_at(&h, 88), 5 * 3 * 2);
    assert_eq!(h.len(), 128 + 5 * 3 * 2);
}

/// The CRC is CRC-32/ISO-HDLC (zlib.crc32, PNG): check value 0xCBF43926.
#[test]
fn crc_variant_is_iso_hdlc() {
    assert_eq!(crc32fast::hash(b"123456789"), 0xcbf4_3926);
}

// ------------------------------------------------------------ .psit refusals

#[test]
fn psit_wrong_magic_is_unknown_format() {
    let mut b = psit::encode(&small(Precision::F32));
    b[1] = b'Q';
    assert!(matches!(err(&b), TableError::UnknownFormat));
    assert!(matches!(err(&[]), TableError::UnknownFormat));
    assert!(matches!(err(&b"\x89PSI"[..]), TableError::UnknownFormat));
    assert!(matches!(err(&[0u8; 200]), TableError::UnknownFormat));
    // psit::decode on its own says the same.
    assert!(matches!(psit::decode(&b), Err(TableError::UnknownFormat)));
}

#[test]
fn psit_unsupported_version() {
    let t = small(Precision::F32);
    for v in [0, 2, u32::MAX] {
        let b = psit_with(&t, |b| set_u32(b, 8, v));
        assert!(
            matches!(err(&b), TableError::UnsupportedVersion(got) if got == v),
            "{v}"
        );
    }
}

#[test]
fn psit_truncated_header() {
    let b = psit::encode(&small(Precision::F32));
    for n in [8, 9, 100, 127] {
        match err(&b[..n]) {
            TableError::Truncated {
                needed: 128,
                actual,
                ..
            } => assert_eq!(actual, n as u64),
            e => panic!("{n} bytes: {e:?}"),
        }
    }
}

#[test]
fn psit_truncated_payload_and_trailing_bytes() {
    let b = psit::encode(&small(Precision::F32));
    let full = b.len() as u64;
    for n in [128, 129, b.len() - 1] {
        match err(&b[..n]) {
            TableError::Truncated { needed, actual, .. } => {
                assert_eq!((needed, actual), (full, n as u64));
            }
            e => panic!("{n} bytes: {e:?}"),
        }
    }
    let mut long = b.clone();
    long.extend_from_slice(&[0, 0, 0]);
    assert!(matches!(err(&long), TableError::TrailingBytes(3)));
}

#[test]
fn psit_bad_dimensions() {
    let t = small(Precision::F32);
    let side = MAX_SIDE as u32;
    let over = (MAX_ENTRIES / MAX_SIDE + 1) as u32;
    for (w, h) in [
        (0, 3),
        (5, 0),
        (1, 3),
        (5, 1),
        (0, 0),
        (side + 1, 3),
        (5, side + 1),
        (side, side),
        (side, over),
        (u32::MAX, u32::MAX),
    ] {
        let b = psit_with(&t, |b| {
            set_u32(b, 16, w);
            set_u32(b, 20, h);
        });
        match err(&b) {
            TableError::BadDimensions { width, height } => {
                assert_eq!((width, height), (u64::from(w), u64::from(h)));
            }
            e => panic!("{w}×{h}: {e:?}"),
        }
    }
    // The limits themselves are fine as far as the header goes (the payload
    // size then decides): MAX_SIDE × 2 with a matching payload size field.
    let b = psit_with(&t, |b| {
        set_u32(b, 16, side);
        set_u32(b, 20, 2);
        set_u64(b, 88, u64::from(side) * 2 * 4);
    });
    assert!(matches!(err(&b), TableError::Truncated { .. }));
}

#[test]
fn psit_bad_header_fields() {
    let t = small(Precision::F32);
    let field = |b: &[u8]| match err(b) {
        TableError::BadHeader { field, .. } => field,
        e => panic!("{e:?}"),
    };
    for bits in [0, 8, 24, 64, 33] {
        assert_eq!(
            field(&psit_with(&t, |b| set_u32(b, 24, bits))),
            "sample bits"
        );
    }
    // Sample bits 16 with the f32 payload size: the size field disagrees.
    assert_eq!(
        field(&psit_with(&t, |b| set_u32(b, 24, 16))),
        "payload size"
    );
    for size in [0, 5 * 3 * 4 - 1, 5 * 3 * 4 + 1, 5 * 3 * 2, u64::MAX] {
        assert_eq!(
            field(&psit_with(&t, |b| set_u64(b, 88, size))),
            "payload size"
        );
    }
    for hs in [0, 64, 127, 129, 256] {
        assert_eq!(field(&psit_with(&t, |b| set_u32(b, 12, hs))), "header size");
    }
    for v in [f64::NAN, -1e-13, f64::INFINITY] {
        assert_eq!(field(&psit_with(&t, |b| set_f64(b, 72, v))), "tolerance");
        assert_eq!(
            field(&psit_with(&t, |b| set_f64(b, 80, v))),
            "largest error estimate"
        );
    }
    assert_eq!(field(&psit_with(&t, |b| b[96] = 0xff)), "generator");
}

#[test]
fn psit_header_checksum_mismatch() {
    let t = small(Precision::F32);
    for off in [12, 16, 33, 50, 100, 123, 124, 127] {
        let mut b = psit::encode(&t);
        b[off] ^= 0x10;
        match err(&b) {
            TableError::ChecksumMismatch {
                what: "header",
                stored,
                computed,
            } => assert_ne!(stored, computed),
            e => panic!("byte {off}: {e:?}"),
        }
    }
}

#[test]
fn psit_payload_checksum_mismatch() {
    let t = small(Precision::F32);
    let n = psit::encode(&t).len();
    for off in [128, 129, 128 + (n - 128) / 2, n - 1] {
        let mut b = psit::encode(&t);
        b[off] ^= 0x01;
        assert!(
            matches!(
                err(&b),
                TableError::ChecksumMismatch {
                    what: "payload",
                    ..
                }
            ),
            "byte {off}"
        );
    }
    // A wrong payload CRC field with a valid header CRC.
    let mut b = psit::encode(&t);
    let stored = u32_at(&b, 28) ^ 1;
    set_u32(&mut b, 28, stored);
    fix_header_crc(&mut b);
    assert!(matches!(
        err(&b),
        TableError::ChecksumMismatch { what: "payload", stored: s, .. } if s == stored
    ));
}

#[test]
fn psit_bad_entries_with_valid_checksums() {
    let t = small(Precision::F32);
    // (column, row) = (3, 1): entry 1·5 + 3 = 8.
    let entry = 128 + 8 * 4;
    for v in [f32::NAN, 1.5, -0.25, f32::INFINITY, 1.000_001] {
        let b = psit_with(&t, |b| {
            b[entry..entry + 4].copy_from_slice(&v.to_le_bytes())
        });
        match err(&b) {
            TableError::BadEntry { column, row, value } => {
                assert_eq!((column, row), (3, 1));
                assert_eq!(value.to_bits(), v.to_bits());
            }
            e => panic!("{v}: {e:?}"),
        }
    }
    // In an f16 payload.
    let t = small(Precision::F16);
    let entry = 128 + 8 * 2;
    for v in [half::f16::NAN, half::f16::from_f32(1.5)] {
        let b = psit_with(&t, |b| {
            b[entry..entry + 2].copy_from_slice(&v.to_le_bytes())
        });
        assert!(
            matches!(
                err(&b),
                TableError::BadEntry {
                    column: 3,
                    row: 1,
                    ..
                }
            ),
            "{v}"
        );
    }
    // −0 is 0 and accepted.
    let t = small(Precision::F32);
    let b = psit_with(&t, |b| {
        b[entry..entry + 4].copy_from_slice(&(-0.0f32).to_le_bytes());
    });
    decode(&b).unwrap();
}

#[test]
fn psit_bad_mappings() {
    let t = small(Precision::F32);
    let mapping_err = |b: &[u8]| match err(b) {
        TableError::Mapping(m) => m,
        e => panic!("{e:?}"),
    };
    for (off, code) in [(32, 0), (32, 2), (36, 7), (36, u32::MAX)] {
        let b = psit_with(&t, |b| set_u32(b, off, code));
        assert_eq!(mapping_err(&b), MappingError::UnknownCode(code));
    }
    for (off, p) in [(40, 0.0), (40, 1.5), (56, -0.5), (56, 1.000_000_1)] {
        let b = psit_with(&t, |b| set_f64(b, off, p));
        assert_eq!(mapping_err(&b), MappingError::BadPower(p));
    }
    for off in [40, 56] {
        let b = psit_with(&t, |b| set_f64(b, off, f64::NAN));
        assert!(matches!(mapping_err(&b), MappingError::BadPower(p) if p.is_nan()));
    }
    for (off, s) in [(48, 0.0), (48, -1.0), (64, f64::INFINITY)] {
        let b = psit_with(&t, |b| set_f64(b, off, s));
        assert_eq!(mapping_err(&b), MappingError::BadScale(s));
    }
    // P = 1 exactly is the top of the range and fine.
    let b = psit_with(&t, |b| set_f64(b, 40, 1.0));
    assert_eq!(
        decode(&b).unwrap().meta().mapping_back,
        mapping("power:1,scale=2")
    );
}

/// The order docs/table-format.md gives: length, magic, version, header CRC,
/// header size, dimensions, sample bits, payload size, mappings, numbers;
/// then payload length, payload CRC, entries.
#[test]
fn psit_checks_run_in_the_documented_order() {
    let t = small(Precision::F32);
    // Version before the header CRC.
    let mut b = psit::encode(&t);
    set_u32(&mut b, 8, 9);
    assert!(matches!(err(&b), TableError::UnsupportedVersion(9)));
    // Header CRC before dimensions.
    let mut b = psit::encode(&t);
    set_u32(&mut b, 16, 0);
    assert!(matches!(
        err(&b),
        TableError::ChecksumMismatch { what: "header", .. }
    ));
    // Dimensions before sample bits.
    let b = psit_with(&t, |b| {
        set_u32(b, 16, 0);
        set_u32(b, 24, 8);
    });
    assert!(matches!(err(&b), TableError::BadDimensions { .. }));
    // Payload size before mappings.
    let b = psit_with(&t, |b| {
        set_u64(b, 88, 1);
        set_u32(b, 32, 5);
    });
    assert!(matches!(
        err(&b),
        TableError::BadHeader {
            field: "payload size",
            ..
        }
    ));
    // Mappings before the tolerance.
    let b = psit_with(&t, |b| {
        set_u32(b, 32, 5);
        set_f64(b, 72, f64::NAN);
    });
    assert!(matches!(err(&b), TableError::Mapping(_)));
    // A bad header wins over a short payload.
    let b = psit_with(&t, |b| set_u32(b, 24, 8));
    assert!(matches!(err(&b[..130]), TableError::BadHeader { .. }));
    // Payload length before the payload CRC.
    let mut b = psit::encode(&t);
    b[130] ^= 1;
    b.push(0);
    assert!(matches!(err(&b), TableError::TrailingBytes(1)));
    // Payload CRC before the entries.
    let mut b = psit::encode(&t);
    b[128..132].copy_from_slice(&f32::NAN.to_le_bytes());
    assert!(matches!(
        err(&b),
        TableError::ChecksumMismatch {
            what: "payload",
            ..
        }
    ));
}

// ------------------------------------------------------------ saving to files

/// A scratch directory under the system temp dir, removed on drop.
struct Scratch(std::path::PathBuf);
impl Scratch {
    fn new(tag: &str) -> Scratch {
        let dir =
            std::env::temp_dir().join(format!("psi-lookup-formats-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        Scratch(dir)
    }
    fn entries(&self) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }
}
impl Drop for Scratch {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

#[test]
fn save_and_load_files() {
    let dir = Scratch::new("save");
    let t = small(Precision::F32);
    let mut names = vec!["t.psit", "T.PSIT"];
    if cfg!(feature = "exr") {
        names.extend(["t.exr", "T.EXR"]);
    }
    for name in &names {
        let path = dir.0.join(name);
        t.save(&path).unwrap();
        assert_same(&PsiTable::load(&path).unwrap(), &t);
        // Saving again replaces the file.
        t.save(&path).unwrap();
    }
    let mut want: Vec<String> = names.iter().map(|s| s.to_string()).collect();
    want.sort();
    assert_eq!(dir.entries(), want);

    // Unknown extension: refused before anything is written.
    let e = t.save(dir.0.join("t.txt")).unwrap_err();
    assert!(
        matches!(
            e,
            TableError::BadHeader {
                field: "file name",
                ..
            }
        ),
        "{e:?}"
    );
    // Missing directory: an I/O error naming the path, no temp file.
    let missing = dir.0.join("no/such/dir/t.psit");
    match t.save(&missing).unwrap_err() {
        TableError::Io { path, .. } => assert_eq!(path, missing),
        e => panic!("{e:?}"),
    }
    match PsiTable::load(dir.0.join("absent.psit")).unwrap_err() {
        TableError::Io { source, .. } => {
            assert_eq!(source.kind(), std::io::ErrorKind::NotFound);
        }
        e => panic!("{e:?}"),
    }
    assert_eq!(dir.entries(), want);
}

#[test]
fn write_atomically_keeps_the_old_file_on_error() {
    let dir = Scratch::new("atomic");
    let path = dir.0.join("keep.psit");
    std::fs::write(&path, b"old").unwrap();
    let tmp = format::temporary_path(&path);
    assert_eq!(
        tmp.file_name().unwrap().to_string_lossy(),
        format!(".keep.psit.{}.tmp", std::process::id())
    );
    assert_eq!(tmp.parent(), path.parent());
    let r = format::write_atomically(&path, |w| {
        std::io::Write::write_all(w, b"partial new content")?;
        Err(std::io::Error::other("disk on fire"))
    });
    assert!(r.is_err());
    assert_eq!(std::fs::read(&path).unwrap(), b"old");
    assert_eq!(dir.entries(), ["keep.psit"]);
    format::write_atomically(&path, |w| std::io::Write::write_all(w, b"new")).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), b"new");
    assert_eq!(dir.entries(), ["keep.psit"]);
}

// ------------------------------------------------------------------- OpenEXR

#[cfg(feature = "exr")]
mod exr_format {
    use super::*;
    use exr::prelude::{
        AnyChannel, AnyChannels, AttributeValue, Encoding, FlatSamples, Image, LayerAttributes,
        SmallVec, Text, WritableImage,
    };
    use psi_lookup::format::exr as psi_exr;

    /// Offset of the first occurrence of `needle`.
    fn find(haystack: &[u8], needle: &[u8]) -> usize {
        haystack
            .windows(needle.len())
            .position(|w| w == needle)
            .unwrap_or_else(|| panic!("{:?} not found", String::from_utf8_lossy(needle)))
    }

    fn read_generic(bytes: &[u8]) -> exr::image::FlatImage {
        use exr::prelude::{ReadChannels, ReadLayers};
        exr::prelude::read()
            .no_deep_data()
            .largest_resolution_level()
            .all_channels()
            .all_layers()
            .all_attributes()
            .non_parallel()
            .from_buffered(std::io::Cursor::new(bytes))
            .unwrap()
    }

    /// Our EXR, read by the `exr` crate's generic reader.
    #[test]
    fn our_exr_reads_with_the_generic_reader() {
        for precision in [Precision::F32, Precision::F16] {
            let t = table(6, 4, "power:0.25,scale=2", "power:0.5,scale=3", precision);
            let bytes = psi_exr::encode(&t);
            let image = read_generic(&bytes);
            assert_eq!(image.layer_data.len(), 1);
            let layer = &image.layer_data[0];
            assert_eq!(layer.size.0, 6);
            assert_eq!(layer.size.1, 4);
            assert_eq!(
                layer.encoding.compression,
                exr::compression::Compression::Uncompressed
            );
            let channels = &layer.channel_data.list;
            assert_eq!(channels.len(), 1);
            assert_eq!(channels[0].name, Text::from(psi_exr::CHANNEL));
            let values: Vec<f32> = match (&channels[0].sample_data, precision) {
                (FlatSamples::F32(v), Precision::F32) => v.clone(),
                (FlatSamples::F16(v), Precision::F16) => v.iter().map(|s| s.to_f32()).collect(),
                (other, p) => panic!("{p}: unexpected samples {other:?}"),
            };
            // x = column = back node, y = row = front node.
            assert_eq!(values, rounded(&t));
            let other = &layer.attributes.other;
            let get = |n: &str| other.get(&Text::from(n)).cloned();
            assert_eq!(get("psi.format"), Some(AttributeValue::I32(1)));
            assert_eq!(
                get("psi.mapping.back"),
                Some(AttributeValue::Text(Text::from("power:0.25,scale=2")))
            );
            assert_eq!(
                get("psi.mapping.front"),
                Some(AttributeValue::Text(Text::from("power:0.5,scale=3")))
            );
            assert_eq!(get("psi.tolerance"), Some(AttributeValue::F64(1e-13)));
            assert_eq!(
                get("psi.maxErrorEstimate"),
                Some(AttributeValue::F64(3.25e-15))
            );
            assert_eq!(
                get("psi.generator"),
                Some(AttributeValue::Text(Text::from("formats test")))
            );
        }
    }

    /// Write an EXR with the `exr` crate (not our writer), with our
    /// attributes and the given channels and encoding.
    fn foreign_exr(
        t: &PsiTable,
        channels: &[&str],
        encoding: Encoding,
        skip_attr: Option<&str>,
    ) -> Vec<u8> {
        let m = t.meta();
        let list: SmallVec<[AnyChannel<FlatSamples>; 4]> = channels
            .iter()
            .map(|name| AnyChannel::new(*name, FlatSamples::F32(t.values().to_vec())))
            .collect();
        let mut attributes = LayerAttributes::default();
        for (name, value) in [
            ("psi.format", AttributeValue::I32(1)),
            (
                "psi.mapping.back",
                AttributeValue::Text(Text::from(m.mapping_back.to_string().as_str())),
            ),
            (
                "psi.mapping.front",
                AttributeValue::Text(Text::from(m.mapping_front.to_string().as_str())),
            ),
            ("psi.tolerance", AttributeValue::F64(m.tolerance)),
            (
                "psi.maxErrorEstimate",
                AttributeValue::F64(m.max_error_estimate),
            ),
            (
                "psi.generator",
                AttributeValue::Text(Text::from(m.generator.as_str())),
            ),
        ] {
            if skip_attr != Some(name) {
                attributes.other.insert(Text::from(name), value);
            }
        }
        let layer = exr::image::Layer::new(
            (m.width, m.height),
            attributes,
            encoding,
            AnyChannels::sort(list),
        );
        let mut out = std::io::Cursor::new(Vec::new());
        Image::from_layer(layer)
            .write()
            .non_parallel()
            .to_buffered(&mut out)
            .unwrap();
        out.into_inner()
    }

    /// Files other tools write (compressed, tiled) load too.
    #[test]
    fn foreign_exr_loads() {
        let t = table(9, 5, "power:0.37", "power:1", Precision::F32);
        for encoding in [
            Encoding::UNCOMPRESSED,
            Encoding::SMALL_LOSSLESS,
            Encoding::FAST_LOSSLESS,
        ] {
            let bytes = foreign_exr(&t, &["Y"], encoding, None);
            assert_same(&decode(&bytes).unwrap(), &t);
        }
        // Any single channel name is accepted.
        let bytes = foreign_exr(&t, &["psi"], Encoding::SMALL_LOSSLESS, None);
        assert_same(&decode(&bytes).unwrap(), &t);
    }

    #[test]
    fn exr_two_channels_are_refused() {
        let t = small(Precision::F32);
        let bytes = foreign_exr(&t, &["Y", "Z"], Encoding::UNCOMPRESSED, None);
        assert!(matches!(
            err(&bytes),
            TableError::BadHeader {
                field: "channels",
                ..
            }
        ));
    }

    #[test]
    fn exr_missing_attributes() {
        let t = small(Precision::F32);
        // Renamed in our own bytes: same length, so the file stays valid.
        let mut b = psi_exr::encode(&t);
        let at = find(&b, b"psi.format\0");
        b[at + 9] = b'X';
        assert!(matches!(
            err(&b),
            TableError::BadHeader {
                field: "psi.format",
                ..
            }
        ));
        // Written by the exr crate without it, or without another attribute.
        for name in [
            "psi.format",
            "psi.mapping.back",
            "psi.mapping.front",
            "psi.tolerance",
            "psi.maxErrorEstimate",
        ] {
            let b = foreign_exr(&t, &["Y"], Encoding::UNCOMPRESSED, Some(name));
            match err(&b) {
                TableError::BadHeader { field, .. } => assert_eq!(field, name),
                e => panic!("{name}: {e:?}"),
            }
        }
        // The generator is optional.
        let b = foreign_exr(&t, &["Y"], Encoding::UNCOMPRESSED, Some("psi.generator"));
        assert_eq!(decode(&b).unwrap().meta().generator, "");
    }

    #[test]
    fn exr_bad_attribute_values() {
        let t = table(4, 4, "power:1", "power:1", Precision::F32);
        // psi.format = 2.
        let mut b = psi_exr::encode(&t);
        let at = find(&b, b"psi.format\0int\0") + 15 + 4;
        b[at..at + 4].copy_from_slice(&2i32.to_le_bytes());
        assert!(matches!(err(&b), TableError::UnsupportedVersion(2)));
        // psi.mapping.back = power:2 (same length as power:1).
        let mut b = psi_exr::encode(&t);
        let at = find(&b, b"psi.mapping.back\0string\0") + 24 + 4;
        assert_eq!(&b[at..at + 7], b"power:1");
        b[at + 6] = b'2';
        assert!(matches!(
            err(&b),
            TableError::Mapping(MappingError::BadPower(p)) if p == 2.0
        ));
        // An unknown family.
        b[at..at + 7].copy_from_slice(b"gamma:1");
        assert!(matches!(
            err(&b),
            TableError::Mapping(MappingError::UnknownFamily(f)) if f == "gamma"
        ));
        // A negative tolerance.
        let mut b = psi_exr::encode(&t);
        let at = find(&b, b"psi.tolerance\0double\0") + 21 + 4;
        b[at..at + 8].copy_from_slice(&(-1.0f64).to_le_bytes());
        assert!(matches!(
            err(&b),
            TableError::BadHeader {
                field: "psi.tolerance",
                ..
            }
        ));
        // An entry of 1.5 in the pixels.
        let mut b = psi_exr::encode(&t);
        let n = b.len();
        b[n - 4..].copy_from_slice(&1.5f32.to_le_bytes());
        assert!(matches!(
            err(&b),
            TableError::BadEntry {
                column: 3,
                row: 3,
                ..
            }
        ));
    }

    #[test]
    fn exr_huge_data_window_is_refused_before_allocating() {
        let t = small(Precision::F32);
        let mut b = psi_exr::encode(&t);
        let at = find(&b, b"dataWindow\0box2i\0") + 17;
        assert_eq!(&b[at..at + 4], &16i32.to_le_bytes());
        let bx = at + 4;
        b[bx + 8..bx + 12].copy_from_slice(&99_999i32.to_le_bytes());
        b[bx + 12..bx + 16].copy_from_slice(&99_999i32.to_le_bytes());
        match err(&b) {
            TableError::BadDimensions { width, height } => {
                assert_eq!((width, height), (100_000, 100_000));
            }
            e => panic!("{e:?}"),
        }
        // Within each side's limit but over MAX_ENTRIES.
        let mut b = psi_exr::encode(&t);
        b[bx + 8..bx + 12].copy_from_slice(&8191i32.to_le_bytes());
        b[bx + 12..bx + 16].copy_from_slice(&8191i32.to_le_bytes());
        assert!(matches!(
            err(&b),
            TableError::BadDimensions {
                width: 8192,
                height: 8192
            }
        ));
        // One pixel wide.
        let mut b = psi_exr::encode(&t);
        b[bx + 8..bx + 12].copy_from_slice(&0i32.to_le_bytes());
        assert!(matches!(
            err(&b),
            TableError::BadDimensions { width: 1, .. }
        ));
        // Overflowing and inverted windows: refused, never a panic.
        for (x0, x1) in [
            (i32::MIN, i32::MAX),
            (10, 0),
            (-5, i32::MAX),
            (i32::MAX, i32::MIN),
        ] {
            let mut b = psi_exr::encode(&t);
            b[bx..bx + 4].copy_from_slice(&x0.to_le_bytes());
            b[bx + 8..bx + 12].copy_from_slice(&x1.to_le_bytes());
            survives(&b).unwrap_or_else(|m| panic!("window x {x0}..{x1}: panicked: {m}"));
            assert!(decode(&b).is_err(), "window x {x0}..{x1}");
        }
    }

    #[test]
    fn exr_truncated() {
        let t = table(32, 32, "power:0.25", "power:0.5", Precision::F32);
        let b = psi_exr::encode(&t);
        // Shorter than the pixels alone: refused from the length.
        assert!(matches!(
            err(&b[..b.len() / 2]),
            TableError::Truncated { .. }
        ));
        // Header cut: the exr crate says so.
        let header_end = find(&b, b"screenWindowWidth");
        assert!(matches!(err(&b[..header_end]), TableError::Exr(_)));
        // Last scanline cut short.
        assert!(matches!(
            err(&b[..b.len() - 1]),
            TableError::Exr(_) | TableError::Truncated { .. }
        ));
        assert!(matches!(err(&EXR_MAGIC), TableError::Exr(_)));
    }

    /// Every block of the image stored exactly once: the `exr` crate puts a
    /// chunk where its leader says and leaves rows no chunk covers at 0, so
    /// a file naming one row twice loaded with a row of zeros. Found by
    /// comparing with OpenEXR 3.5.3 (fuzz/exr_differential.py), which
    /// refuses such files; both fuzzed files are regression cases.
    #[test]
    fn exr_chunks_must_store_every_block_once() {
        let t = table(8, 8, "power:0.25", "power:0.5", Precision::F32);
        let b = psi_exr::encode(&t);
        // The header ends with screenWindowWidth (float) and a 0 byte; the
        // offset table of 8 rows follows; each chunk starts with its y.
        let table_at = find(&b, b"screenWindowWidth\0float\0") + 18 + 6 + 4 + 4 + 1;
        let leader = |row: usize| u64_at(&b, table_at + 8 * row) as usize;
        assert_eq!(u32_at(&b, leader(3)), 3);
        assert_same(&decode(&b).unwrap(), &t);
        for (y, needle) in [
            (2, "chunk 3's leader names [2] where [3] belongs"),
            (100, "chunk 3's leader names [100] where [3] belongs"),
        ] {
            let mut forged = b.clone();
            set_u32(&mut forged, leader(3), y);
            match err(&forged) {
                TableError::Exr(m) => assert!(m.contains(needle), "{y}: {m}"),
                e => panic!("{y}: {e}"),
            }
        }
        // Two rows' leaders swapped: each row stored once, in the other's
        // place (the `exr` crate loaded the rows swapped); an uncompressed
        // row of 31 bytes for 32.
        let mut swapped = b.clone();
        set_u32(&mut swapped, leader(2), 3);
        set_u32(&mut swapped, leader(3), 2);
        let mut short = b.clone();
        set_u32(&mut short, leader(3) + 4, 31);
        for (forged, needle) in [
            (swapped, "chunk 2's leader names [3] where [2] belongs"),
            (
                short,
                "chunk 3 holds 31 bytes, where its pixels take 32 uncompressed",
            ),
        ] {
            match err(&forged) {
                TableError::Exr(m) => assert!(m.contains(needle), "{m}"),
                e => panic!("{e}"),
            }
        }
        // Mutants of OpenEXR-written tables (fuzz/exr_mutants.py) that
        // psi-lookup read and OpenEXR refuses.
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/exr");
        for (name, needle) in [
            (
                "mutant-rle-to-none-leaders-swapped-2x2-m4",
                "chunk 0's leader names [1] where [0]",
            ),
            // Its version field is 0x102: bit 8 set, the tile flag (bit 9)
            // cleared; with bit 8 cleared too, below.
            (
                "mutant-tile-flag-cleared-3x64-m8",
                "version field 0x00000102",
            ),
            (
                "mutant-int-of-5-bytes-2x2-m7",
                "psi.format of type int has 5 bytes",
            ),
            // The chunk's byte count one more than its zlib stream
            // (session 9; its entries were read right).
            // Bit 8 of the version field, which OpenEXR does not know.
            (
                "mutant-version-flag-bit-8-33x17-m5",
                "version field 0x00000302",
            ),
            (
                "mutant-zip-stream-ends-before-chunk-33x17-m8",
                "chunk 0's zlib data end after 1015 of the chunk's 1016 bytes",
            ),
        ] {
            let e = err(&std::fs::read(dir.join(name)).unwrap()).to_string();
            assert!(e.contains(needle), "{name}: {e}");
        }
        let mut flag = std::fs::read(dir.join("mutant-tile-flag-cleared-3x64-m8")).unwrap();
        assert_eq!(flag[4..8], [2, 1, 0, 0]);
        flag[5] = 0;
        let e = err(&flag).to_string();
        assert!(e.contains("single-part tile flag"), "{e}");
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/exr");
        // A PIZ chunk whose bytes the fuzzer changed: the `exr` crate's
        // lenient reading decoded 3,874 of 4,096 entries other than the
        // seed's (all in [0, 1]); its pedantic reading refuses it, as
        // OpenEXR does.
        let piz = std::fs::read(dir.join("exrfail-piz-corrupt-2e13b433")).unwrap();
        match err(&piz) {
            TableError::Exr(m) => assert!(m.contains("PIZ"), "{m}"),
            e => panic!("{e}"),
        }
        let twice = std::fs::read(dir.join("exrfail-row-named-twice-8ccf9ee1")).unwrap();
        match err(&twice) {
            TableError::Exr(m) => assert!(
                m.contains("chunk 0's leader names [1] where [0] belongs"),
                "{m}"
            ),
            e => panic!("{e}"),
        }
        // This one's display window is reversed too, which is refused first
        // (OpenEXR: "Invalid display window"); the `exr` crate swapped its
        // corners. With the window repaired, its chunks are refused.
        let mut reversed = std::fs::read(dir.join("exrfail-row-named-twice-c0653cd0")).unwrap();
        assert!(matches!(
            err(&reversed),
            TableError::BadHeader {
                field: "displayWindow",
                ..
            }
        ));
        let window = find(&reversed, b"displayWindow\0box2i\0") + 14 + 6 + 4;
        for k in 0..4 {
            set_u32(&mut reversed, window + 4 * k, [0, 0, 1, 1][k]);
        }
        match err(&reversed) {
            TableError::Exr(m) => assert!(
                m.contains("chunk 1's leader names [0] where [1] belongs"),
                "{m}"
            ),
            e => panic!("{e}"),
        }
    }

    /// A header attribute: its name, type name and value.
    type Attribute = (Vec<u8>, Vec<u8>, Vec<u8>);

    /// The attributes of the header from byte `at` (`name\0type\0size
    /// value`), and where the header's closing 0 byte is.
    fn attributes(b: &[u8], mut at: usize) -> (Vec<Attribute>, usize) {
        let mut out = Vec::new();
        while b[at] != 0 {
            let name_end = at + b[at..].iter().position(|&c| c == 0).unwrap();
            let kind_end = name_end + 1 + b[name_end + 1..].iter().position(|&c| c == 0).unwrap();
            let size = u32_at(b, kind_end + 1) as usize;
            let value = kind_end + 5;
            out.push((
                b[at..name_end].to_vec(),
                b[name_end + 1..kind_end].to_vec(),
                b[value..value + size].to_vec(),
            ));
            at = value + size;
        }
        (out, at)
    }

    /// Where a single-part file's offset table starts.
    fn offset_table_at(b: &[u8]) -> usize {
        attributes(b, 8).1 + 1
    }

    /// Offset table entry `k` of a single-part file set to `to`.
    fn with_entry(b: &[u8], k: usize, to: u64) -> Vec<u8> {
        let at = offset_table_at(b) + 8 * k;
        let mut b = b.to_vec();
        set_u64(&mut b, at, to);
        b
    }

    /// OpenEXR 3.5.3 rebuilds an offset table with an entry outside the
    /// chunks by walking them from the first (OpenEXRCore
    /// `reconstruct_chunk_table`), and reads the file; psi-lookup did not
    /// (a fuzzed file whose chunk 31 had the offset 2.3·10¹⁸, which
    /// OpenEXR read as a clean table: `fuzz/regressions/exr/
    /// exrreads-offset-outside-9cec1b15`). It now rebuilds the table as
    /// OpenEXR does, and refuses a file whose chunks the walk does not all
    /// find, as OpenEXR refuses it.
    #[test]
    fn offset_tables_outside_the_chunks_are_rebuilt_as_openexr_rebuilds_them() {
        let t = table(8, 8, "power:0.25", "power:0.5", Precision::F32);
        let b = psi_exr::encode(&t);
        let at = offset_table_at(&b);
        assert_eq!(
            at,
            find(&b, b"screenWindowWidth\0float\0") + 18 + 6 + 4 + 4 + 1
        );
        for to in [u64::MAX, b.len() as u64, 0, at as u64] {
            assert_same(&decode(&with_entry(&b, 3, to)).unwrap(), &t);
        }
        // The fuzzed file (32×32 HALF, ZIPS): as it would be with entry 31
        // at the end of chunk 30, where the walk finds chunk 31.
        let dir =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions/exr");
        let fuzzed = std::fs::read(dir.join("exrreads-offset-outside-9cec1b15")).unwrap();
        let fuzzed_at = offset_table_at(&fuzzed);
        assert_eq!(u64_at(&fuzzed, fuzzed_at + 8 * 31), 0x2000_0000_0000_0a90);
        let chunk_30 = u64_at(&fuzzed, fuzzed_at + 8 * 30) as usize;
        let end_30 = chunk_30 + 8 + u32_at(&fuzzed, chunk_30 + 4) as usize;
        let repaired = decode(&with_entry(&fuzzed, 31, end_30 as u64)).unwrap();
        assert_same(&decode(&fuzzed).unwrap(), &repaired);
        assert_eq!((repaired.width(), repaired.height()), (32, 32));
        // A table of zeros (a writer stopped before it wrote the table).
        let mut zeros = b.clone();
        zeros[at..at + 64].fill(0);
        assert_same(&decode(&zeros).unwrap(), &t);
        // Chunk 3's leader names row 100: the walk finds no chunk 3.
        let mut lost = with_entry(&b, 3, 0);
        set_u32(&mut lost, u64_at(&b, at + 24) as usize, 100);
        let e = err(&lost).to_string();
        assert!(e.contains("walking the chunks from the first"), "{e}");
        assert!(e.contains("does not find chunk 3"), "{e}");
        // Chunk 3's byte count reaching the end of the file: the walk steps
        // past the rest, and entries behind it are not followed.
        let mut long = with_entry(&b, 5, u64::MAX);
        let chunk = u64_at(&b, at + 24) as usize;
        set_u32(&mut long, chunk + 4, (b.len() - chunk - 8) as u32);
        let e = err(&long).to_string();
        assert!(e.contains("does not find chunk 4"), "{e}");
        // A jump ahead is followed: entry 2 at chunk 5 leaves 2 to 4 unfound.
        let ahead = with_entry(&with_entry(&b, 2, u64_at(&b, at + 40)), 6, 0);
        let e = err(&ahead).to_string();
        assert!(e.contains("does not find chunk 2"), "{e}");
        // Tables OpenEXR wrote: tiles in random order, whose leaders name
        // the block, and two chunks of 16 rows in decreasing y (chunk 1
        // first in the file). OpenEXR reads the same mutants the same way
        // (fuzz/exr_differential.py: 3 SAME, and the fourth refused).
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/exr");
        for (name, k) in [
            ("seed-scan-32-half-zip-decreasing-y.exr", 0),
            ("seed-tile-32-half-one-piz-random-y.exr", 1),
            ("seed-tile-32-half-one-piz-random-y.exr", 3),
        ] {
            let whole = std::fs::read(dir.join(name)).unwrap();
            let loaded = decode(&whole).unwrap();
            assert_same(&decode(&with_entry(&whole, k, u64::MAX)).unwrap(), &loaded);
        }
        // With entry 1 lost instead, the walk follows entry 0 to the last
        // chunk in the file, which is not the first in decreasing order, and
        // finds neither.
        let whole = std::fs::read(dir.join("seed-scan-32-half-zip-decreasing-y.exr")).unwrap();
        let e = err(&with_entry(&whole, 1, u64::MAX)).to_string();
        assert!(e.contains("does not find chunk 0"), "{e}");
        // A mip-map's smaller level: not read, but OpenEXR refuses the file
        // if the walk does not find it; here it does.
        let mips = tiled(
            &t,
            4,
            exr::prelude::Levels::Mip {
                rounding_mode: exr::math::RoundingMode::Down,
                level_data: (0..4)
                    .map(|k| {
                        FlatSamples::F32(
                            t.values()
                                .iter()
                                .step_by(1 << k)
                                .take((8 >> k) * (8 >> k))
                                .copied()
                                .collect(),
                        )
                    })
                    .collect(),
            },
        );
        assert_eq!(decode(&mips).unwrap().values(), t.values());
        // Tiles 0–3 are level 0, 4 level 1 (4×4), 5 level 2, 6 level 3.
        for k in [2, 4, 6] {
            let rebuilt = decode(&with_entry(&mips, k, u64::MAX)).unwrap();
            assert_eq!(rebuilt.values(), t.values(), "{k}");
        }
        let mut lost = with_entry(&mips, 5, 0);
        let chunk = u64_at(&mips, offset_table_at(&mips) + 40) as usize;
        set_u32(&mut lost, chunk + 8, 7); // level (7, 2): none
        let e = err(&lost).to_string();
        assert!(e.contains("does not find chunk 5"), "{e}");
    }

    /// The attributes a part of a multi-part file gives besides a
    /// single-part file's, for an 8 × 8 scanline table: `name`, `type`,
    /// `chunkCount`.
    fn part_attributes() -> Vec<Attribute> {
        let text = |s: &str| s.as_bytes().to_vec();
        vec![
            (text("name"), text("string"), text("psi")),
            (text("type"), text("string"), text("scanlineimage")),
            (text("chunkCount"), text("int"), 8i32.to_le_bytes().to_vec()),
        ]
    }

    /// An uncompressed 8-line single-part file `b` made a multi-part file of
    /// one part with the attributes `part` besides its own, each chunk's
    /// leader naming part `number`.
    fn one_part_multipart(b: &[u8], number: i32, part: Vec<Attribute>) -> Vec<u8> {
        let (mut attrs, end) = attributes(b, 8);
        let at = end + 1;
        attrs.extend(part);
        attrs.sort();
        let mut out = b[..4].to_vec();
        out.extend_from_slice(&(2u32 | 0x1000).to_le_bytes());
        for (name, kind, value) in &attrs {
            for field in [name, kind] {
                out.extend_from_slice(field);
                out.push(0);
            }
            out.extend_from_slice(&(value.len() as u32).to_le_bytes());
            out.extend_from_slice(value);
        }
        out.extend_from_slice(&[0, 0]);
        let mut chunks = Vec::new();
        let first = out.len() + 64;
        for y in 0..8 {
            let chunk = u64_at(b, at + 8 * y) as usize;
            let size = u32_at(b, chunk + 4) as usize;
            out.extend_from_slice(&((first + chunks.len()) as u64).to_le_bytes());
            chunks.extend_from_slice(&number.to_le_bytes());
            chunks.extend_from_slice(&b[chunk..chunk + 8 + size]);
        }
        out.extend_from_slice(&chunks);
        out
    }

    /// A multi-part file with one part is a table, as OpenEXR reads it: its
    /// headers end with an empty one and each chunk's leader names part 0
    /// first. psi-lookup read the offset table a byte early and refused
    /// every such file ("chunk 0's offset … is outside the chunks").
    #[test]
    fn a_multi_part_file_of_one_part_loads() {
        let t = table(8, 8, "power:0.25", "power:0.5", Precision::F32);
        let b = psi_exr::encode(&t);
        let multi = |number: i32| one_part_multipart(&b, number, part_attributes());
        assert_same(&decode(&multi(0)).unwrap(), &t);
        let e = err(&multi(1)).to_string();
        assert!(
            e.contains("chunk 0's leader names [1, 0] where [0, 0] belongs"),
            "{e}"
        );
        // The first part of two-part files OpenEXR wrote, scanline and
        // tiled (fuzz/make_seeds.py): the same entries as the single-part
        // files of the same table.
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/exr");
        let read = |name: &str| decode(&std::fs::read(dir.join(name)).unwrap()).unwrap();
        for (one_part, single) in [
            (
                "seed-one-part-multipart-32-half-zip.exr",
                "seed-scan-32-half-zip.exr",
            ),
            (
                "seed-one-part-multipart-tile-32-half-piz.exr",
                "seed-tile-32-half-one-piz.exr",
            ),
        ] {
            assert_eq!(read(one_part).values(), read(single).values(), "{one_part}");
        }
    }

    /// A part of a multi-part file without `name` or `type`, or with either
    /// not a string, is refused, as OpenEXR 3.5.3 refuses it ("Invalid or
    /// missing attribute"); the `exr` crate read it. Without `chunkCount`,
    /// or with an empty name, OpenEXR reads it, and so does psi-lookup.
    #[test]
    fn a_part_without_name_or_type_is_refused() {
        let t = table(8, 8, "power:0.25", "power:0.5", Precision::F32);
        let b = psi_exr::encode(&t);
        let without = |field: &str| -> Vec<u8> {
            let part = part_attributes().into_iter();
            one_part_multipart(&b, 0, part.filter(|a| a.0 != field.as_bytes()).collect())
        };
        let retyped = |field: &str| -> Vec<u8> {
            let part = part_attributes().into_iter().map(|(name, kind, value)| {
                if name == field.as_bytes() {
                    (name, b"int".to_vec(), 3i32.to_le_bytes().to_vec())
                } else {
                    (name, kind, value)
                }
            });
            one_part_multipart(&b, 0, part.collect())
        };
        for field in ["name", "type"] {
            for file in [without(field), retyped(field)] {
                match err(&file) {
                    TableError::BadHeader { field: f, detail } => {
                        assert_eq!(f, field);
                        assert!(detail.contains("missing or not a string"), "{detail}");
                    }
                    e => panic!("{field}: {e}"),
                }
            }
        }
        assert_same(&decode(&without("chunkCount")).unwrap(), &t);
        let empty = part_attributes().into_iter().map(|(name, kind, value)| {
            let value = if name == b"name" { Vec::new() } else { value };
            (name, kind, value)
        });
        assert_same(
            &decode(&one_part_multipart(&b, 0, empty.collect())).unwrap(),
            &t,
        );
    }

    /// A window whose corners are reversed is refused, as OpenEXR refuses
    /// it; the `exr` crate would swap them.
    #[test]
    fn exr_reversed_windows_are_refused() {
        let b = psi_exr::encode(&small(Precision::F32));
        for name in ["dataWindow", "displayWindow"] {
            let at = find(&b, format!("{name}\0box2i\0").as_bytes()) + name.len() + 1 + 6 + 4;
            let mut reversed = b.clone();
            // (0, 0)–(4, 2) becomes (4, 2)–(0, 0).
            reversed[at..at + 8].copy_from_slice(&b[at + 8..at + 16]);
            reversed[at + 8..at + 16].copy_from_slice(&b[at..at + 8]);
            match err(&reversed) {
                TableError::BadHeader { field, detail } => {
                    assert_eq!(field, name);
                    assert!(detail.contains("(4, 2)–(0, 0)"), "{detail}");
                }
                e => panic!("{name}: {e}"),
            }
        }
    }

    /// Bits, most significant first, as PIZ packs its Huffman data.
    fn pack(fields: &[(u32, usize)]) -> Vec<u8> {
        let (mut out, mut acc, mut n) = (Vec::new(), 0u64, 0);
        for &(v, k) in fields {
            acc = (acc << k) | u64::from(v);
            n += k;
            while n >= 8 {
                n -= 8;
                out.push((acc >> n) as u8);
            }
            acc &= (1 << n) - 1;
        }
        if n > 0 {
            out.push((acc << (8 - n)) as u8);
        }
        out
    }

    #[test]
    fn piz_codes_that_would_make_the_decoder_search_are_refused_before_decoding() {
        // fuzz/scale.py, session 11 (finding 49): the exr crate finds a
        // Huffman code longer than 14 bits by comparing it with every such
        // code under its first 14 bits. A table may put all 65,537 there;
        // a crafted 254 KB file took 25.8 s, a 64 MiB one would take hours.
        let t = table(64, 32, "power:0.25", "power:0.5", Precision::F32);
        let b = psi_exr::encode(&t);
        let end = find(&b, b"screenWindowWidth\0float\0") + 18 + 6 + 4 + 4;
        let mut head = b[..=end].to_vec();
        let compression = find(&head, b"compression\0compression\0") + 24 + 4;
        head[compression] = 4; // PIZ

        // One chunk of 32 lines: an empty bitmap, then the code `lengths`
        // of symbols 0, 1, …, and `data` bytes of data.
        let file = |lengths: &[u32], data: usize| -> Vec<u8> {
            let fields: Vec<(u32, usize)> = lengths.iter().map(|&l| (l, 6)).collect();
            let table = pack(&fields);
            let mut huffman = Vec::new();
            let last = lengths.len() as u32 - 1;
            for v in [0, last, table.len() as u32, 8 * data as u32, 0] {
                huffman.extend_from_slice(&v.to_le_bytes());
            }
            huffman.extend_from_slice(&table);
            huffman.resize(huffman.len() + data, 0);
            let mut payload = vec![0, 0, 0, 0, 0];
            payload.extend_from_slice(&(huffman.len() as i32).to_le_bytes());
            payload.extend_from_slice(&huffman);
            let mut out = head.clone();
            out.extend_from_slice(&(head.len() as u64 + 8).to_le_bytes());
            out.extend_from_slice(&0i32.to_le_bytes());
            out.extend_from_slice(&(payload.len() as i32).to_le_bytes());
            out.extend_from_slice(&payload);
            out
        };
        // `codes` codes of `length` bits, made a complete code by one code
        // of each length from 14 to 1 after them (2⁻¹⁴ + … + 2⁻¹ = 1 − 2⁻¹⁴).
        let complete = |codes: usize, length: u32| -> Vec<u32> {
            let mut lengths = vec![length; codes];
            if codes << (26 - length) != 1 << 26 {
                lengths.extend((1..=14).rev());
            }
            lengths
        };
        // 4,096 codes of 26 bits, all under prefix 0 (canonical codes give
        // the longest codes 0, 1, …): 32,000 bits could take 2,133 searches
        // of 4,096 comparisons, for 4,096 values.
        let started = std::time::Instant::now();
        match err(&file(&complete(4096, 26), 4000)) {
            TableError::Exr(m) => assert!(
                m.contains("chunk 0's PIZ Huffman code could take 8736768 comparisons to decode its 4096 values, more than 64 a value"),
                "{m}"
            ),
            e => panic!("{e}"),
        }
        assert!(started.elapsed().as_secs_f64() < 1.0);
        // The same number of 12-bit codes (a lookup each): not this refusal.
        if let Err(e) = decode(&file(&complete(4096, 12), 4000)) {
            assert!(!e.to_string().contains("PIZ Huffman"), "{e}");
        }
        // Code lengths that are no complete code: refused before decoding.
        // Too many (4,097 codes of 12 bits: canonical codes collide) and too
        // few (4,095), and one length given where the code was full (the
        // session 11 table OpenEXR refuses, one 6-bit field fuzzed from 0 to
        // 12 in its second chunk; session 13).
        for (lengths, space) in [
            (vec![12; 4097], (4097u128) << 46),
            (vec![12; 4095], (4095u128) << 46),
            (
                complete(4096, 26).into_iter().chain([26]).collect(),
                (1 << 58) + (1 << 32),
            ),
        ] {
            match err(&file(&lengths, 4000)) {
                TableError::Exr(m) => assert!(
                    m.contains(&format!(
                        "chunk 0's PIZ Huffman code lengths are not those of a complete prefix \
                         code (they fill {space} of its 288230376151711744 58-bit codes"
                    )),
                    "{m}"
                ),
                e => panic!("{e}"),
            }
        }
        let fuzzed = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../fuzz/corpus/exr/234a12425f0f01ec612e92e90a325ccb8a002938");
        match err(&std::fs::read(fuzzed).unwrap()) {
            TableError::Exr(m) => assert!(
                m.contains(&format!(
                    "chunk 1's PIZ Huffman code lengths are not those of a complete prefix code \
                     (they fill {} of",
                    (1u128 << 58) + (1 << 46)
                )),
                "{m}"
            ),
            e => panic!("{e}"),
        }
        // Every PIZ table OpenEXR wrote among the fuzz seeds still loads.
        let seeds = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/exr");
        let mut read = 0;
        for entry in std::fs::read_dir(seeds).unwrap() {
            let path = entry.unwrap().path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if name.starts_with("seed-") && name.contains("-piz") && !name.contains("map-") {
                decode(&std::fs::read(&path).unwrap()).unwrap_or_else(|e| panic!("{name}: {e}"));
                read += 1;
            }
        }
        assert!(read >= 6, "{read}");
    }

    #[test]
    fn exr_headers_of_more_than_1024_attributes_or_16_mib_are_refused_before_reading() {
        // fuzz/scale.py, session 10: the `exr` crate took 2.4 GB for a
        // header of 2²⁰ one-byte strings, 113 bytes per byte of file.
        let t = table(8, 8, "power:0.25", "power:0.5", Precision::F32);
        let b = psi_exr::encode(&t);
        let end = find(&b, b"screenWindowWidth\0float\0") + 18 + 6 + 4 + 4;
        // `extra` string attributes of `len` bytes each.
        let with_long = |extra: usize, len: usize| {
            let attrs: Vec<u8> = (0..extra)
                .flat_map(|i| {
                    let mut a = format!("x{i}\0string\0").into_bytes();
                    a.extend_from_slice(&(len as i32).to_le_bytes());
                    a.resize(a.len() + len, b'v');
                    a
                })
                .collect();
            let mut out = b[..end].to_vec();
            out.extend_from_slice(&attrs);
            out.extend_from_slice(&b[end..]);
            // The offset table (8 rows) follows the header's closing 0.
            for row in 0..8 {
                let at = end + attrs.len() + 1 + 8 * row;
                let moved = u64_at(&out, at) + attrs.len() as u64;
                set_u64(&mut out, at, moved);
            }
            out
        };
        let with = |extra| with_long(extra, 1);
        // The writer's own (exr_attributes_are_sorted_and_bytes_stable
        // names them).
        let own = 14;
        assert_same(
            &decode(&with(psi_lookup::format::exr::MAX_ATTRIBUTES - own)).unwrap(),
            &t,
        );
        for extra in [psi_lookup::format::exr::MAX_ATTRIBUTES - own + 1, 1 << 16] {
            match err(&with(extra)) {
                TableError::BadHeader { field, detail } => {
                    assert_eq!(field, "attributes");
                    assert_eq!(detail, "more than 1024 header attributes");
                }
                e => panic!("{extra}: {e}"),
            }
        }
        // And at most 16 MiB of headers (a `stringvector` takes about 22
        // times its bytes in the crate).
        let cap = psi_lookup::format::exr::MAX_HEADER_BYTES;
        assert_same(&decode(&with_long(2, cap / 4)).unwrap(), &t);
        match err(&with_long(1, cap)) {
            TableError::BadHeader { field, detail } => {
                assert_eq!(field, "attributes");
                assert_eq!(detail, "headers of more than 16777216 bytes");
            }
            e => panic!("{e}"),
        }
    }

    /// The EXR writer is deterministic (attributes sorted by name).
    #[test]
    fn exr_attributes_are_sorted_and_bytes_stable() {
        let t = small(Precision::F16);
        let b = psi_exr::encode(&t);
        assert_eq!(b[..4], EXR_MAGIC);
        assert_eq!(b[4..8], [2, 0, 0, 0]);
        let names = [
            "channels",
            "compression",
            "dataWindow",
            "displayWindow",
            "lineOrder",
            "pixelAspectRatio",
            "psi.format",
            "psi.generator",
            "psi.mapping.back",
            "psi.mapping.front",
            "psi.maxErrorEstimate",
            "psi.tolerance",
            "screenWindowCenter",
            "screenWindowWidth",
        ];
        let at: Vec<usize> = names
            .iter()
            .map(|n| find(&b, format!("{n}\0").as_bytes()))
            .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{at:?}");
        assert_eq!(psi_exr::encode(&t), b);
    }

    /// Found by fuzzing (targets `table_bytes`, `exr`): a tiled file whose
    /// chunk names another level than the one read failed a `debug_assert`
    /// in the `exr` crate's sample reader (which the reader's
    /// `catch_unwind` made an error); it is refused before decoding now,
    /// by the check that every block is stored once (its offset table also
    /// has entries outside the chunks, and walking them, as OpenEXR does,
    /// finds this chunk where block 3 belongs). Forged tile sizes and
    /// DWA section sizes, which the crate would allocate, are refused from
    /// the header.
    #[test]
    fn exr_decoder_faults_are_errors() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/regressions");
        let level =
            std::fs::read(dir.join("table_bytes/exr-level-debug-assert-8937069c.exr")).unwrap();
        match err(&level) {
            TableError::Exr(m) => {
                assert!(
                    m.contains("as OpenEXR rebuilds such a table, does not find chunk 3"),
                    "{m}"
                )
            }
            e => panic!("{e}"),
        }
        // Tiles of 16 × 268,435,472 samples in a 1.8 kB file: the crate would reserve
        // 1.6 GB for a chunk. Refused from the header.
        let tiles = std::fs::read(dir.join("exr/oom-tile-size-df00041a")).unwrap();
        assert!(
            matches!(err(&tiles), TableError::BadHeader { field: "tiles", .. }),
            "{:?}",
            err(&tiles)
        );
        // Finding 78 (session 19, `exr_mutants`): an 8 kB file whose header,
        // as the crate parses it, runs into the offset table; with the table
        // rebuilt its 16 × 8 layer became 823,659,009 × 3,145,216, and the
        // crate's request for 5.2 PB aborted the process.
        let into_table =
            std::fs::read(dir.join("exr/oom-header-into-offset-table-72d643e7")).unwrap();
        match err(&into_table) {
            TableError::BadHeader { field, detail } => {
                assert_eq!(field, "attributes");
                assert!(detail.contains("runs into the offset table"), "{detail}");
            }
            e => panic!("{e}"),
        }
        for name in [
            "table_bytes/dwa-ac-size-alloc-4e053137.exr",
            "exr/dwa-ac-size-capacity-overflow-838b9634",
        ] {
            let bytes = std::fs::read(dir.join(name)).unwrap();
            assert!(
                matches!(
                    err(&bytes),
                    TableError::BadHeader {
                        field: "compression",
                        ..
                    }
                ),
                "{name}"
            );
        }
    }

    /// The `exr` crate says what in a chunk fails to decompress, not which
    /// chunk; psi-lookup's message names it, scanline and tiled.
    #[test]
    fn a_chunk_that_does_not_decode_is_named() {
        use exr::prelude::{Blocks, Compression, Levels, LineOrder, Vec2};
        // Constant rows, which RLE stores in fewer bytes than they take.
        let mut t = table(8, 8, "power:0.25", "power:0.5", Precision::F32);
        let values: Vec<f32> = (0..64).map(|k| [1.0, 0.5, 0.25, 0.0][k / 16]).collect();
        t = PsiTable::new(t.meta().clone(), values).unwrap();
        let samples = Levels::Singular(FlatSamples::F32(t.values().to_vec()));
        // (The block layout, the leader's bytes before its byte count, a
        // block's raw bytes, the chunk to break.)
        for (blocks, leader, raw, k) in [
            (Blocks::ScanLines, 4, 8 * 4, 5),
            (Blocks::Tiles(Vec2(4, 4)), 16, 16 * 4, 2),
        ] {
            let encoding = Encoding {
                compression: Compression::RLE,
                blocks,
                line_order: LineOrder::Increasing,
            };
            let b = written(&t, encoding, samples.clone());
            assert_eq!(decode(&b).unwrap().values(), t.values());
            let chunk = u64_at(&b, offset_table_at(&b) + 8 * k) as usize;
            let size = u32_at(&b, chunk + leader) as usize;
            assert!(size < raw, "{size}: stored raw");
            // Each pair of 0x7f bytes is 128 copies of a byte: more than the
            // block holds.
            let mut bad = b.clone();
            let data = chunk + leader + 4;
            bad[data..data + size].fill(0x7f);
            let e = err(&bad).to_string();
            assert!(
                e.contains(&format!("chunk {k}'s pixels do not decode: invalid: ")),
                "{e}"
            );
        }
    }

    /// An attribute given twice: OpenEXR 3.5.3 read the first copy of a
    /// string (`psi.mapping.back`) and of `channels`, and the last of
    /// `compression`, `lineOrder` and a double; the `exr` crate the last of
    /// each. Refused (a fuzzed file gave `channels` twice, HALF then FLOAT,
    /// which OpenEXR refused and psi-lookup read; session 16).
    #[test]
    fn an_attribute_given_twice_is_refused() {
        let t = table(8, 8, "power:0.25", "power:0.5", Precision::F32);
        let b = psi_exr::encode(&t);
        let (attrs, end) = attributes(&b, 8);
        for name in [
            "psi.mapping.back",
            "compression",
            "channels",
            "psi.tolerance",
        ] {
            let (n, kind, value) = attrs.iter().find(|a| a.0 == name.as_bytes()).unwrap();
            let mut copy = n.clone();
            copy.push(0);
            copy.extend_from_slice(kind);
            copy.push(0);
            copy.extend_from_slice(&(value.len() as i32).to_le_bytes());
            copy.extend_from_slice(value);
            let mut twice = b[..end].to_vec();
            twice.extend_from_slice(&copy);
            twice.extend_from_slice(&b[end..]);
            match err(&twice) {
                TableError::BadHeader {
                    field: "attributes",
                    detail,
                } => assert!(
                    detail.contains(&format!("attribute {name} given twice")),
                    "{detail}"
                ),
                e => panic!("{name}: {e}"),
            }
        }
    }

    /// HTJ2K (OpenEXR 3.4, codes 10 and 11), which the `exr` crate names
    /// and does not decode, is refused from the header (31 fuzzed files of
    /// the corpus failed at their first chunk instead).
    #[test]
    fn htj2k_is_refused_from_the_header() {
        let t = table(8, 8, "power:0.25", "power:0.5", Precision::F32);
        let b = psi_exr::encode(&t);
        let at = find(&b, b"compression\0compression\0") + 24 + 4;
        for code in [10, 11] {
            let mut htj2k = b.clone();
            htj2k[at] = code;
            match err(&htj2k) {
                TableError::BadHeader {
                    field: "compression",
                    detail,
                } => assert!(detail.contains("ht j2k") && detail.contains("not supported")),
                e => panic!("{code}: {e}"),
            }
        }
    }

    /// A complete mip-mapped (and rip-mapped) tiled table, written by the
    /// `exr` crate: psi-lookup reads its largest level, every block of
    /// which must be stored once, and checks the offsets of all levels.
    #[test]
    fn complete_mipmaps_load_their_largest_level() {
        use exr::prelude::{Levels, RipMaps, Vec2};
        let t = table(32, 32, "power:0.25", "power:0.5", Precision::F32);
        // Level k of a side of 32 has 32 >> k samples a side (rounding down).
        let level = |w: usize, h: usize| -> FlatSamples {
            FlatSamples::F32((0..w * h).map(|i| (i % 7) as f32 / 7.0).collect())
        };
        let largest = FlatSamples::F32(t.values().to_vec());
        let mips: Vec<FlatSamples> = std::iter::once(largest.clone())
            .chain((1..=5).map(|k| level(32 >> k, 32 >> k)))
            .collect();
        let rips = RipMaps {
            map_data: (0..=5)
                .flat_map(|y| (0..=5).map(move |x| (x, y)))
                .map(|(x, y)| {
                    if (x, y) == (0, 0) {
                        largest.clone()
                    } else {
                        level(32 >> x, 32 >> y)
                    }
                })
                .collect(),
            level_count: Vec2(6, 6),
        };
        for levels in [
            Levels::Mip {
                rounding_mode: exr::math::RoundingMode::Down,
                level_data: mips,
            },
            Levels::Rip {
                rounding_mode: exr::math::RoundingMode::Down,
                level_data: rips,
            },
        ] {
            let back = decode(&tiled(&t, 16, levels)).unwrap();
            assert_eq!(back.values(), t.values());
        }
    }

    /// `t` as a tiled file of `tile`×`tile` tiles with `levels` (the `exr`
    /// crate's writer, ZIP), with the Ψ attributes.
    fn tiled(t: &PsiTable, tile: usize, levels: exr::prelude::Levels<FlatSamples>) -> Vec<u8> {
        use exr::prelude::{Blocks, Compression, LineOrder, Vec2};
        let encoding = Encoding {
            compression: Compression::ZIP16,
            blocks: Blocks::Tiles(Vec2(tile, tile)),
            line_order: LineOrder::Increasing,
        };
        written(t, encoding, levels)
    }

    /// `t` as the `exr` crate writes it with `encoding`, `levels` its samples.
    fn written(
        t: &PsiTable,
        encoding: Encoding,
        levels: exr::prelude::Levels<FlatSamples>,
    ) -> Vec<u8> {
        use exr::prelude::Layer;
        let mut layer = Layer::new(
            (t.width(), t.height()),
            LayerAttributes::default(),
            encoding,
            AnyChannels::sort(SmallVec::from_vec(vec![AnyChannel::new("Y", levels)])),
        );
        let other = &mut layer.attributes.other;
        other.insert(Text::from("psi.format"), AttributeValue::I32(1));
        for (k, v) in [
            ("psi.mapping.back", t.meta().mapping_back.to_string()),
            ("psi.mapping.front", t.meta().mapping_front.to_string()),
        ] {
            other.insert(Text::from(k), AttributeValue::Text(Text::from(v.as_str())));
        }
        other.insert(
            Text::from("psi.tolerance"),
            AttributeValue::F64(t.meta().tolerance),
        );
        other.insert(
            Text::from("psi.maxErrorEstimate"),
            AttributeValue::F64(t.meta().max_error_estimate),
        );
        let mut bytes = Vec::new();
        Image::from_layer(layer)
            .write()
            .to_buffered(std::io::Cursor::new(&mut bytes))
            .unwrap();
        bytes
    }

    /// A header whose tiles need more offsets than the file could hold is
    /// refused before the blocks are counted (1×1 tiles on 256×256: 65,536
    /// chunks, 512 KiB of offsets).
    #[test]
    fn exr_offset_tables_longer_than_the_file_are_refused() {
        let t = table(256, 256, "power:0.25", "power:0.5", Precision::F32);
        let whole = tiled(
            &t,
            1,
            exr::prelude::Levels::Singular(FlatSamples::F32(t.values().to_vec())),
        );
        assert_eq!(decode(&whole).unwrap().values(), t.values());
        let cut = &whole[..100_000];
        match err(cut) {
            TableError::Truncated { what, needed, .. } => {
                assert_eq!((what, needed), ("the OpenEXR offset table", 65_536 * 8));
            }
            e => panic!("{e}"),
        }
    }

    /// Tables that OpenEXR 3.5.3 itself wrote (fuzz/make_seeds.py: a 32×32
    /// table, scanline and tiled, HALF and FLOAT, in every compression):
    /// the lossless ones load with the same entries, the lossy ones are
    /// refused from the header, and ZSTD, which the `exr` crate cannot read,
    /// gives an error.
    #[test]
    fn openexr_written_tables_load_losslessly_or_are_refused() {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/corpus/exr");
        let mut names: Vec<String> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.starts_with("seed-scan-32-") || n.starts_with("seed-tile-32-"))
            .collect();
        names.sort();
        let mut loaded: Vec<(String, PsiTable)> = Vec::new();
        let mut refused = Vec::new();
        for name in &names {
            let bytes = std::fs::read(dir.join(name)).unwrap();
            let half = name.contains("-half-");
            let lossy = name.contains("-dwa")
                || (half && name.contains("-b44"))
                || (!half && name.contains("-pxr24"));
            match decode(&bytes) {
                Ok(t) => {
                    assert!(!lossy && !name.contains("-uint-"), "{name} loaded");
                    assert_eq!((t.width(), t.height()), (32, 32), "{name}");
                    loaded.push((name.clone(), t));
                }
                Err(TableError::BadHeader {
                    field: "compression",
                    ..
                }) if lossy => {
                    refused.push(name.clone());
                }
                Err(TableError::BadHeader {
                    field: "channels", ..
                }) if name.contains("-uint-") => {}
                Err(TableError::Exr(m)) if name.contains("-zstd") => {
                    assert!(m.contains("compression"), "{name}: {m}");
                }
                // OpenEXR's Python binding writes the largest level of a
                // mip- or rip-map only; the other offsets are 0, and
                // OpenEXR refuses these files for it, as psi-lookup does.
                Err(TableError::Exr(m)) if name.contains("map-") => {
                    assert!(m.contains("offset table"), "{name}: {m}");
                }
                Err(e) => panic!("{name}: {e}"),
            }
        }
        // Loaded: scanline HALF with none of the lossy ones (zip, zips, rle,
        // piz, pxr24, and zip with decreasing y, a moved data window, a long
        // attribute name), scanline FLOAT (zip, zips, rle, piz, b44, b44a),
        // one-level tiled zip and piz, HALF and FLOAT (4), and tiled piz in
        // random order. Refused: DWAA and DWAB on both, B44 and B44A on
        // HALF, PXR24 on FLOAT, and the six tiled DWAA files (and, above,
        // the eight incomplete mip- and rip-maps; complete ones load:
        // `complete_mipmaps_load_their_largest_level`).
        let names_of = |v: &[String]| v.join(" ");
        let loaded_names: Vec<String> = loaded.iter().map(|(n, _)| n.clone()).collect();
        assert_eq!(
            (loaded.len(), refused.len()),
            (19, 13),
            "loaded {}; refused {}",
            names_of(&loaded_names),
            names_of(&refused)
        );
        let float = &loaded
            .iter()
            .find(|(n, _)| n == "seed-scan-32-float-zip.exr")
            .unwrap()
            .1;
        for (name, t) in &loaded {
            for (k, (&v, &f)) in t.values().iter().zip(float.values()).enumerate() {
                // HALF files hold the FLOAT table's entries rounded to half.
                let want = if name.contains("-half-") {
                    half::f16::from_f32(f).to_f32()
                } else {
                    f
                };
                assert_eq!(v.to_bits(), want.to_bits(), "{name}, entry {k}");
            }
        }
    }
}

// --------------------------------------------------------- never panic

fn tiny_files() -> Vec<(&'static str, Vec<u8>)> {
    let t = table(4, 3, "power:0.25,scale=2", "power:0.5", Precision::F32);
    let h = table(3, 2, "power:1", "power:0.37", Precision::F16);
    let mut files = vec![
        ("psit f32", psit::encode(&t)),
        ("psit f16", psit::encode(&h)),
    ];
    if cfg!(feature = "exr") {
        files.push(("exr f32", format::encode(&t, Format::Exr).unwrap()));
        files.push(("exr f16", format::encode(&h, Format::Exr).unwrap()));
    }
    files
}

/// Decode without letting a panic escape; `Err(message)` if it panicked.
fn survives(bytes: &[u8]) -> Result<(), String> {
    catch_unwind(AssertUnwindSafe(|| {
        let _ = PsiTable::from_bytes(bytes);
    }))
    .map_err(|p| {
        p.downcast_ref::<String>()
            .cloned()
            .or_else(|| p.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

#[test]
fn every_prefix_is_refused_without_panic() {
    let mut panics = Vec::new();
    for (name, file) in tiny_files() {
        decode(&file).unwrap();
        for n in 0..file.len() {
            match catch_unwind(AssertUnwindSafe(|| PsiTable::from_bytes(&file[..n]))) {
                Ok(Ok(_)) => panic!("{name}: a {n}-byte prefix of {} decoded", file.len()),
                Ok(Err(_)) => {}
                Err(_) => panics.push(format!("{name}: prefix of {n} bytes")),
            }
        }
    }
    assert!(panics.is_empty(), "panicked on: {panics:#?}");
}

#[test]
fn single_byte_mutations_never_panic() {
    let mut rng = Rng(SEED);
    let mut panics = Vec::new();
    for (name, file) in tiny_files() {
        let mut refused = 0;
        for _ in 0..MUTATIONS {
            let mut b = file.clone();
            let at = rng.below(b.len());
            // Never a no-op: XOR with 1..=255.
            let x = 1 + rng.below(255) as u8;
            b[at] ^= x;
            if let Err(msg) = survives(&b) {
                panics.push(format!("{name}: byte {at} ^= {x:#04x}: {msg}"));
            }
            refused += usize::from(PsiTable::from_bytes(&b).is_err());
        }
        // Both CRCs cover every .psit byte: no mutation gets through.
        if name.starts_with("psit") {
            assert_eq!(refused, MUTATIONS, "{name}");
        }
    }
    assert!(panics.is_empty(), "panicked on: {panics:#?}");
}

#[test]
fn junk_never_panics() {
    let mut rng = Rng(SEED ^ 1);
    let mut panics = Vec::new();
    for len in [0, 1, 4, 7, 8, 64, 127, 128, 129, 300, 4096] {
        for prefix in [&b""[..], &psit::MAGIC[..], &EXR_MAGIC[..]] {
            for _ in 0..8 {
                let mut b = prefix.to_vec();
                b.extend((0..len).map(|_| rng.next() as u8));
                if let Err(msg) = survives(&b) {
                    panics.push(format!("{} junk bytes after {prefix:02x?}: {msg}", len));
                }
                assert!(decode(&b).is_err());
            }
        }
    }
    assert!(panics.is_empty(), "panicked on: {panics:#?}");
}
