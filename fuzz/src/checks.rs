//! What every fuzz target asserts, as plain functions of the input bytes.
//!
//! Each function returns normally for every input that the code under test
//! handles correctly (accepting it or refusing it with an error), and panics
//! when it finds a contract broken: a panic, a wrong answer, a disagreement
//! between a SIMD kernel and the scalar path. libFuzzer turns a panic into a
//! crash report; the stable replay test (`tests/tests/fuzz_corpus.rs`) into a
//! test failure naming the file.
//!
//! This file is shared, verbatim, by the fuzz crate (`fuzz/src/lib.rs`) and
//! the replay test (by `#[path]`), so the two can never drift apart.

#![allow(clippy::unwrap_used, clippy::expect_used, dead_code)]

use psi_lookup::format::psit;
use psi_lookup::{Kernel, LightBatch, PsiTable, SegmentBatch};
use psi_render::camera::Camera;
use psi_render::mesh::{self, TetMesh};
use psi_render::tf::TransferFunction;
use psi_render::traverse::Scene;

/// Once per process: panics raised inside the third-party parsers that our
/// readers contain with `catch_unwind` are silenced: vtkio and quick-xml
/// (the XML parser it drives) under psi-render's mesh reader, and the `exr`
/// crate under psi-lookup's EXR reader (since session 5; fuzzing found a
/// `debug_assert` of its level filter failing on a forged tile header,
/// regression `table_bytes/exr-level-debug-assert-8937069c.exr`). Every
/// other panic, including one in a crate those call (zune-inflate, say) or a
/// capacity overflow, goes to the hook that was installed before
/// (libFuzzer's, which aborts, even if the panic would be caught; or the
/// test harness's). Set `PSI_FUZZ_STRICT=1` to treat the contained panics
/// as crashes too. Every panic that goes on is counted
/// ([`uncontained_panics`]): the harness's hook only prints, and psi-render's
/// reader would turn the panic into an error, so the replay test would not
/// see it (session 12: a capacity overflow fuzzing found in psi-render's
/// own code, the replay test passed on).
pub fn init() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        if std::env::var_os("PSI_FUZZ_STRICT").is_some() {
            return;
        }
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            // quick-xml is reached only through vtkio's XML reader (session
            // 2 found an assertion in its deserializer, 21:22, contained by
            // psi-render: regression vtu/quick-xml-assert-8f75ac49).
            let contained = info.location().is_some_and(|l| {
                let f = l.file();
                f.contains("/vtkio-") || f.contains("/quick-xml-") || f.contains("/exr-")
            });
            if !contained {
                UNCONTAINED.fetch_add(1, std::sync::atomic::Ordering::SeqCst);
                previous(info);
            }
        }));
    });
}

static UNCONTAINED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);

/// Panics so far that [`init`]'s hook did not silence, caught or not.
pub fn uncontained_panics() -> usize {
    UNCONTAINED.load(std::sync::atomic::Ordering::SeqCst)
}

/// How far a SIMD kernel's Ψ may be from the scalar path's. The documented
/// contract is 1e-6 (`crates/psi-lookup/tests/kernels.rs`). (Commit 5c01c9f
/// once computed the cell coordinate in a different rounding order and
/// broke it by 1.7e-6 at Ψ(1e4, 0); these checks found it, 12195bd fixed it.)
pub const KERNEL_TOLERANCE: f32 = 1e-6;

/// What a fuzz target asserts of one input.
pub type Check = fn(&[u8]);

/// Every fuzz target by name, for the harnesses that take the target as an
/// argument (`fuzz/afl`) and the stable replay test.
pub const TARGETS: [(&str, Check); 8] = [
    ("table_bytes", table_bytes),
    ("psit_header", psit_header),
    ("psit_fixed", psit_fixed),
    ("exr", exr),
    ("vtu", vtu),
    ("vtk", vtk),
    ("tf", tf),
    ("kernels", kernels),
];

/// Special f32 values every loaded table is probed with.
const PROBES: [f32; 16] = [
    0.0,
    -0.0,
    1e-45,
    1.17e-38,
    1e-7,
    0.25,
    1.0,
    2.5,
    17.0,
    1e4,
    1e30,
    f32::MAX,
    f32::INFINITY,
    f32::NEG_INFINITY,
    -1.0,
    f32::NAN,
];

/// `PsiTable::from_bytes` on arbitrary bytes (either format, told by content).
pub fn table_bytes(data: &[u8]) {
    match PsiTable::from_bytes(data) {
        Ok(table) => check_table(&table),
        Err(e) => check_message(&e),
    }
}

/// The longest refusal a reader may give, in characters: psi-render keeps
/// 400 of a message and the path ("<memory>") and what failed come
/// before them.
pub const MAX_MESSAGE_CHARS: usize = 600;

/// A refusal is one line, not empty, of at most [`MAX_MESSAGE_CHARS`]
/// characters (the command-line tools print it as their one line).
pub fn check_message(e: &dyn std::fmt::Display) {
    let message = e.to_string();
    assert!(!message.trim().is_empty(), "an empty message");
    assert!(
        !message.contains(['\n', '\r']),
        "a message of more than one line: {message:?}"
    );
    let chars = message.chars().count();
    assert!(
        chars <= MAX_MESSAGE_CHARS,
        "a message of {chars} characters: {}",
        message.chars().take(MAX_MESSAGE_CHARS).collect::<String>()
    );
}

/// `format::psit::parse_header` on arbitrary bytes; an accepted header must
/// describe a table within the limits.
pub fn psit_header(data: &[u8]) {
    let meta = match psit::parse_header(data) {
        Ok(meta) => meta,
        Err(e) => return check_message(&e),
    };
    assert!((2..=psi_lookup::MAX_SIDE).contains(&meta.width));
    assert!((2..=psi_lookup::MAX_SIDE).contains(&meta.height));
    assert!(meta.width * meta.height <= psi_lookup::MAX_ENTRIES);
    assert!(meta.tolerance.is_finite() && meta.tolerance >= 0.0);
    assert!(meta.max_error_estimate.is_finite() && meta.max_error_estimate >= 0.0);
    assert!(meta.generator.len() <= psit::GENERATOR_BYTES);
}

/// `.psit` decoding past the checksums: the first byte picks what to repair
/// (bit 0: dimensions and payload length made consistent and small, bit 1:
/// header fields magic/version/size, bit 2: both CRCs), the rest is the file.
/// Without repair the fuzzer could hardly ever pass the CRC checks and reach
/// the mapping, number and entry checks, or the lookups of a loaded table.
pub fn psit_fixed(data: &[u8]) {
    let Some((&mode, rest)) = data.split_first() else {
        return;
    };
    let mut b = rest.to_vec();
    if b.len() < psit::HEADER_BYTES {
        b.resize(psit::HEADER_BYTES, 0);
    }
    if mode & 1 != 0 {
        let w = 2 + u32::from(b[16]) % 15;
        let h = 2 + u32::from(b[20]) % 15;
        let bits: u32 = if b[24] & 1 == 0 { 32 } else { 16 };
        b[16..20].copy_from_slice(&w.to_le_bytes());
        b[20..24].copy_from_slice(&h.to_le_bytes());
        b[24..28].copy_from_slice(&bits.to_le_bytes());
        let payload = (w * h * bits / 8) as usize;
        b[88..96].copy_from_slice(&(payload as u64).to_le_bytes());
        b.resize(psit::HEADER_BYTES + payload, 0);
    }
    if mode & 2 != 0 {
        b[..8].copy_from_slice(&psit::MAGIC);
        b[8..12].copy_from_slice(&psit::VERSION.to_le_bytes());
        b[12..16].copy_from_slice(&(psit::HEADER_BYTES as u32).to_le_bytes());
    }
    if mode & 4 != 0 {
        let crc = crc32(&b[psit::HEADER_BYTES..]);
        b[28..32].copy_from_slice(&crc.to_le_bytes());
        let crc = crc32(&b[..124]);
        b[124..128].copy_from_slice(&crc.to_le_bytes());
    }
    psit_header(&b);
    table_bytes(&b);
}

/// CRC-32 (ISO-HDLC), bitwise: the fuzz crate needs no extra dependency.
fn crc32(bytes: &[u8]) -> u32 {
    let mut crc = !0u32;
    for &byte in bytes {
        crc ^= u32::from(byte);
        for _ in 0..8 {
            crc = if crc & 1 != 0 {
                (crc >> 1) ^ 0xEDB8_8320
            } else {
                crc >> 1
            };
        }
    }
    !crc
}

/// `format::exr::decode` on arbitrary bytes.
pub fn exr(data: &[u8]) {
    match psi_lookup::format::exr::decode(data) {
        Ok(table) => check_table(&table),
        Err(e) => check_message(&e),
    }
}

/// A loaded table keeps its promises: lookups are NaN exactly when an input
/// is NaN and otherwise stay within the stored entries' range; every kernel
/// agrees with the scalar path; the segment formula gives ζ ∈ [0, 1].
pub fn check_table(table: &PsiTable) {
    let values = table.values();
    assert_eq!(values.len(), table.width() * table.height());
    let lo = values.iter().copied().fold(f32::INFINITY, f32::min);
    let hi = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
    assert!((0.0..=1.0).contains(&lo) && (0.0..=1.0).contains(&hi));
    let mut a = Vec::new();
    let mut b = Vec::new();
    for &x in &PROBES {
        for &y in &PROBES {
            a.push(x);
            b.push(y);
        }
    }
    let mut scalar = vec![0.0; a.len()];
    for k in 0..a.len() {
        let v = table.psi(a[k], b[k]);
        scalar[k] = v;
        if a[k].is_nan() || b[k].is_nan() {
            assert!(v.is_nan(), "Ψ({}, {}) = {v}, expected NaN", a[k], b[k]);
        } else {
            assert!(
                v >= lo - 1e-6 && v <= hi + 1e-6,
                "Ψ({}, {}) = {v} outside the entries' range [{lo}, {hi}] ({:?})",
                a[k],
                b[k],
                table.meta()
            );
        }
    }
    let mut out = vec![0.0; a.len()];
    for kernel in Kernel::available() {
        table.psi_batch_with(kernel, &a, &b, &mut out);
        for k in 0..a.len() {
            assert!(
                same(
                    out[k],
                    scalar[k],
                    KERNEL_TOLERANCE + lookup_slack(table, a[k], b[k])
                ),
                "{kernel}: Ψ({}, {}) = {} but scalar {}",
                a[k],
                b[k],
                out[k],
                scalar[k]
            );
        }
    }
    // Segments over the probes, with the table's own kernels.
    let n = PROBES.len();
    let length: Vec<f32> = (0..n * n).map(|k| PROBES[k % n]).collect();
    let tau: Vec<f32> = (0..n * n).map(|k| PROBES[k / n].abs()).collect();
    let ones = vec![1.0f32; n * n];
    let segments = Batch {
        length: length.clone(),
        tau_back: tau.clone(),
        tau_front: tau.iter().rev().copied().collect(),
        color_back: [ones.clone(), vec![0.5; n * n], vec![0.0; n * n]],
        color_front: [vec![0.0; n * n], vec![0.25; n * n], ones.clone()],
    };
    compare_kernels(table, &segments);
}

/// How far apart two kernels' Ψ may be at (a, b) on this table beyond
/// `KERNEL_TOLERANCE`: each computes the cell coordinate t = γ·(n − 1)
/// from its own rounding of r = z^(−P) (the scalar path by `sqrt` and a
/// division, AVX-512 by `vrsqrt14ps` and a Newton step), and 1 − r cancels
/// at small γ, so the two t differ by up to about (n − 1)·2⁻²² (measured:
/// 3.5·(n − 1)·2⁻²⁴; the kernels doc in avx512.rs). That moves Ψ by |Δt|
/// times the change of the entries
/// across a cell, tiny on a Ψ table (the kernel tests hold 1e-6 on those)
/// but up to 1 on arbitrary entries in [0, 1]. Bounded here by (n − 1)·2⁻²⁰
/// times the largest change between neighbouring entries around the cell
/// (and the cells beside it, where a t near a node may land instead).
pub fn lookup_slack(table: &PsiTable, a: f32, b: f32) -> f32 {
    if a.is_nan() || b.is_nan() {
        return 0.0;
    }
    let (w, h) = (table.width(), table.height());
    let cell = |mapping: &psi_lookup::AxisMapping, x: f32, n: usize| {
        let t = mapping.gamma_f32(x.max(0.0)) * (n - 1) as f32;
        (t.max(0.0) as usize).min(n - 2)
    };
    let meta = table.meta();
    let (i, j) = (
        cell(&meta.mapping_back, a, w),
        cell(&meta.mapping_front, b, h),
    );
    let v = table.values();
    let (mut jump_x, mut jump_y) = (0.0f32, 0.0f32);
    for r in j.saturating_sub(1)..(j + 3).min(h) {
        for c in i.saturating_sub(1)..(i + 3).min(w) {
            let here = v[r * w + c];
            if c + 1 < w {
                jump_x = jump_x.max((v[r * w + c + 1] - here).abs());
            }
            if r + 1 < h {
                jump_y = jump_y.max((v[(r + 1) * w + c] - here).abs());
            }
        }
    }
    let ulps = 2f32.powi(-20);
    ulps * ((w - 1) as f32 * jump_x + (h - 1) as f32 * jump_y)
}

/// Equal, both NaN, or within `tol` (absolute).
fn same(x: f32, y: f32, tol: f32) -> bool {
    (x.is_nan() && y.is_nan()) || x == y || (x - y).abs() <= tol
}

/// An owned structure-of-arrays batch.
#[derive(Debug, Clone)]
pub struct Batch {
    pub length: Vec<f32>,
    pub tau_back: Vec<f32>,
    pub tau_front: Vec<f32>,
    pub color_back: [Vec<f32>; 3],
    pub color_front: [Vec<f32>; 3],
}

impl Batch {
    fn view(&self) -> SegmentBatch<'_> {
        SegmentBatch {
            length: &self.length,
            tau_back: &self.tau_back,
            tau_front: &self.tau_front,
            color_back: [
                &self.color_back[0],
                &self.color_back[1],
                &self.color_back[2],
            ],
            color_front: [
                &self.color_front[0],
                &self.color_front[1],
                &self.color_front[2],
            ],
        }
    }
}

/// Every available kernel's `integrate_batch` against scalar `integrate`,
/// lane by lane: ζ within 1e-6, colors within 1e-5 relative to the sizes of
/// the input colors; NaN exactly where the scalar path gives NaN, whenever
/// the colors are moderate (|C| ≤ 1e30, so no product can overflow and
/// reassociation or FMA cannot turn ∞ − ∞ into a number).
pub fn compare_kernels(table: &PsiTable, s: &Batch) {
    let n = s.length.len();
    let reference: Vec<_> = (0..n)
        .map(|k| {
            table.integrate(&psi_lookup::Segment {
                length: s.length[k],
                tau_back: s.tau_back[k],
                tau_front: s.tau_front[k],
                color_back: [0, 1, 2].map(|c| s.color_back[c][k]),
                color_front: [0, 1, 2].map(|c| s.color_front[c][k]),
            })
        })
        .collect();
    let mut c = [vec![0.0f32; n], vec![0.0f32; n], vec![0.0f32; n]];
    let mut z = vec![0.0f32; n];
    for kernel in Kernel::available() {
        {
            let [c0, c1, c2] = &mut c;
            let mut out = LightBatch {
                color: [c0, c1, c2],
                transmittance: &mut z,
            };
            table
                .integrate_batch_with(kernel, &s.view(), &mut out)
                .unwrap();
        }
        for k in 0..n {
            let r = &reference[k];
            let lane = || {
                format!(
                    "{kernel} lane {k} of {n}: D={:e} τb={:e} τf={:e} Cb={:?} Cf={:?}: \
                     batch ({:?}, {:e}) scalar ({:?}, {:e})",
                    s.length[k],
                    s.tau_back[k],
                    s.tau_front[k],
                    [0, 1, 2].map(|c| s.color_back[c][k]),
                    [0, 1, 2].map(|c| s.color_front[c][k]),
                    [c[0][k], c[1][k], c[2][k]],
                    z[k],
                    r.color,
                    r.transmittance
                )
            };
            assert!(same(z[k], r.transmittance, 1e-6), "{}", lane());
            assert!(
                r.transmittance.is_nan() || (0.0..=1.0).contains(&r.transmittance),
                "ζ out of [0, 1]: {}",
                lane()
            );
            let colors: Vec<f32> = (0..3)
                .flat_map(|ch| [s.color_back[ch][k], s.color_front[ch][k]])
                .collect();
            let moderate = colors.iter().all(|v| v.abs() <= 1e30);
            if moderate {
                let sum: f32 = colors.iter().map(|v| v.abs()).sum();
                let (a, b) =
                    psi_lookup::segment::optical_depths(s.length[k], s.tau_back[k], s.tau_front[k]);
                let tol = 1e-5 * (1.0 + sum) + lookup_slack(table, a, b) * sum;
                for (got, want) in c.iter().zip(r.color) {
                    assert!(same(got[k], want, tol), "{}", lane());
                }
            } else {
                // Huge or non-finite colors: whether ∞·w is ∞ or NaN (w = 0)
                // depends on rounding, so only NaN in → NaN out is held:
                // a NaN in the lane's D, τ or this channel's colors.
                let lane_nan =
                    s.length[k].is_nan() || s.tau_back[k].is_nan() || s.tau_front[k].is_nan();
                for (ch, got) in c.iter().enumerate() {
                    if lane_nan || s.color_back[ch][k].is_nan() || s.color_front[ch][k].is_nan() {
                        assert!(got[k].is_nan() && r.color[ch].is_nan(), "{}", lane());
                    }
                }
            }
        }
    }
}

/// The batch kernels on arbitrary f32 bit patterns at arbitrary lengths.
/// Byte 0 picks the table (embedded, or one of three tiny tables with other
/// mappings, one of them with a P the SIMD kernels do not specialise); the
/// rest is cut into 9 lanes' worth of f32s: D, τ_b, τ_f, C_b, C_f.
pub fn kernels(data: &[u8]) {
    let Some((&pick, rest)) = data.split_first() else {
        return;
    };
    let table = small_table(pick);
    let floats: Vec<f32> = rest
        .chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect();
    let n = floats.len() / 9;
    let col = |k: usize| -> Vec<f32> { floats[k * n..(k + 1) * n].to_vec() };
    let batch = Batch {
        length: col(0),
        tau_back: col(1),
        tau_front: col(2),
        color_back: [col(3), col(4), col(5)],
        color_front: [col(6), col(7), col(8)],
    };
    compare_kernels(table, &batch);
    // Ψ on the same bit patterns, pairwise.
    let a = &floats[..floats.len() / 2];
    let b = &floats[floats.len() / 2..floats.len() / 2 * 2];
    let scalar: Vec<f32> = a.iter().zip(b).map(|(&x, &y)| table.psi(x, y)).collect();
    let mut out = vec![0.0; a.len()];
    for kernel in Kernel::available() {
        table.psi_batch_with(kernel, a, b, &mut out);
        for k in 0..a.len() {
            assert!(
                same(out[k], scalar[k], KERNEL_TOLERANCE),
                "{kernel}: Ψ({:e}, {:e}) = {} but scalar {}",
                a[k],
                b[k],
                out[k],
                scalar[k]
            );
            if a[k].is_nan() || b[k].is_nan() {
                assert!(scalar[k].is_nan());
            } else {
                assert!((0.0..=1.0).contains(&scalar[k]), "Ψ = {}", scalar[k]);
            }
        }
    }
}

/// The embedded table or a small exact one with another mapping.
fn small_table(pick: u8) -> &'static PsiTable {
    use std::sync::OnceLock;
    static TABLES: OnceLock<Vec<PsiTable>> = OnceLock::new();
    let tables = TABLES.get_or_init(|| {
        ["power:1", "power:0.5,scale=3", "power:0.3,scale=0.5"]
            .iter()
            .enumerate()
            .map(|(k, m)| {
                let mapping: psi_lookup::AxisMapping = m.parse().unwrap();
                let (w, h) = (5 + 4 * k, 7 + 3 * k);
                let mut values = Vec::with_capacity(w * h);
                for j in 0..h {
                    for i in 0..w {
                        let a = mapping.node_depth(i, w);
                        let b = mapping.node_depth(j, h);
                        values.push(psi_lookup::exact::psi(a, b) as f32);
                    }
                }
                let meta = psi_lookup::TableMeta {
                    width: w,
                    height: h,
                    mapping_back: mapping,
                    mapping_front: mapping,
                    precision: psi_lookup::Precision::F32,
                    tolerance: 0.0,
                    max_error_estimate: 0.0,
                    generator: "psi-fuzz".into(),
                };
                PsiTable::new(meta, values).unwrap()
            })
            .collect()
    });
    match pick % 4 {
        0 => PsiTable::embedded(),
        k => &tables[k as usize - 1],
    }
}

/// psi-render's `.vtu` reader; an accepted mesh is rendered at 6×5.
pub fn vtu(data: &[u8]) {
    match mesh::from_bytes(data, false, "density") {
        Ok(m) => check_mesh(&m),
        Err(e) => check_message(&e),
    }
}

/// psi-render's legacy `.vtk` reader; an accepted mesh is rendered at 6×5.
pub fn vtk(data: &[u8]) {
    match mesh::from_bytes(data, true, "density") {
        Ok(m) => check_mesh(&m),
        Err(e) => check_message(&e),
    }
}

/// An accepted mesh satisfies what `TetMesh::new` promises, builds a scene
/// (or is refused as non-manifold) and renders to finite, non-negative
/// pixels from outside, in a close-up and from inside its first cell.
pub fn check_mesh(m: &TetMesh) {
    assert_eq!(m.points.len(), m.scalars.len());
    assert!(!m.tets.is_empty());
    assert!(m
        .tets
        .iter()
        .flatten()
        .all(|&v| (v as usize) < m.points.len()));
    if m.tets.len() > 5000 {
        return;
    }
    let Ok(scene) = Scene::new(m) else {
        return;
    };
    let (lo, hi) = m.bounds();
    let center = [0, 1, 2].map(|k| 0.5 * (lo[k] + hi[k]));
    let diag = (0..3).map(|k| (hi[k] - lo[k]).powi(2)).sum::<f64>().sqrt();
    let outside = [
        center[0] + 0.3 * diag,
        center[1] + 0.2 * diag,
        center[2] + 2.0 * diag,
    ];
    // Inside the first cell, looking across the mesh: the eye-in-a-cell
    // start and the faces behind or beside the eye.
    let first = m.tets[0].map(|v| m.points[v as usize]);
    let inside = [0, 1, 2].map(|k| first.iter().map(|p| p[k]).sum::<f64>() / 4.0);
    let across = [0, 1, 2].map(|k| 2.0 * center[k] - inside[k] + 0.1 * diag);
    let (slo, shi) = m.scalar_range();
    let tf = TransferFunction::new(vec![
        psi_render::tf::ControlPoint {
            scalar: slo,
            color: [0.0, 0.2, 1.0],
            attenuation: 0.0,
        },
        psi_render::tf::ControlPoint {
            scalar: if shi > slo { shi } else { slo + 1.0 },
            color: [1.0, 0.5, 0.0],
            attenuation: 4.0 / diag.max(1e-30),
        },
    ]);
    let Ok(tf) = tf else {
        return;
    };
    // The oracles that hold the image to the mesh's field need cells that
    // do not overlap; the O(n log n + pairs) test is for small meshes.
    let disjoint = m.tets.len() <= 1000 && !cells_overlap(m);
    // The whole mesh in view; a 3° close-up, most faces off screen; and the
    // view from inside.
    for (eye, target, fov) in [
        (outside, center, 30.0),
        (outside, center, 3.0),
        (inside, across, 60.0),
    ] {
        let Ok(camera) = Camera::new(eye, target, [0.0, 1.0, 0.0], fov) else {
            continue;
        };
        if let Ok((image, _)) =
            psi_render::integrate::render(&scene, &tf, &camera, 6, 5, PsiTable::embedded())
        {
            for p in &image.pixels {
                assert!(
                    p.iter().all(|c| c.is_finite() && *c >= 0.0),
                    "pixel {p:?} of a valid mesh"
                );
            }
            if fov == 30.0 {
                check_scale_invariance(m, &tf, (eye, target), &image);
            }
            if disjoint && fov != 3.0 {
                check_split_invariance(m, &tf, &camera, &image);
            }
            if disjoint {
                check_against_clipping(m, &tf, &camera, &image, 1.0 / 255.0);
            }
        }
    }
    // A function of four points inside the scalars' range, so that pieces
    // are cut where their scalar crosses one (where the points are too close
    // for f32 to tell apart, the function is refused and this skipped).
    if !disjoint || shi <= slo {
        return;
    }
    let r = shi - slo;
    let a = 4.0 / diag.max(1e-30);
    let cut = [(0.0, 0.0), (0.25, 2.0 * a), (0.6, 0.25 * a), (1.0, a)];
    let colors = [
        [0.0, 0.2, 1.0],
        [1.0, 1.0, 0.3],
        [0.1, 0.9, 0.2],
        [1.0, 0.2, 0.6],
    ];
    let points =
        cut.iter()
            .zip(colors)
            .map(|(&(w, attenuation), color)| psi_render::tf::ControlPoint {
                scalar: if w == 1.0 { shi } else { slo + w * r },
                color,
                attenuation,
            });
    let Ok(tf) = TransferFunction::new(points.collect()) else {
        return;
    };
    if let Ok(camera) = Camera::new(outside, center, [0.0, 1.0, 0.0], 30.0) {
        if let Ok((image, _)) =
            psi_render::integrate::render(&scene, &tf, &camera, 6, 5, PsiTable::embedded())
        {
            check_against_clipping(m, &tf, &camera, &image, 1.0 / 255.0);
        }
    }
}

/// The mesh, eye and target times 2^±20, and the attenuation divided to
/// match, render the same image: psi-render works in units of a power of
/// two near the mesh's size, in which both are the same numbers (session
/// 29; before, a mesh 1e20 or 1e-20 across rendered empty). Within 1e-6,
/// not bit for bit, for attenuations that reach f32's subnormals.
fn check_scale_invariance(
    m: &TetMesh,
    tf: &TransferFunction,
    view: ([f64; 3], [f64; 3]),
    image: &psi_render::integrate::Image,
) {
    let (lo, hi) = m.bounds();
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::max);
    let s = if size < 1.0 {
        1048576.0
    } else {
        1.0 / 1048576.0
    };
    let points = m.points.iter().map(|p| p.map(|x| x * s)).collect();
    let Ok(scaled) = TetMesh::new(points, m.tets.clone(), m.scalars.clone(), "density") else {
        return;
    };
    let Ok(scene) = Scene::new(&scaled) else {
        return;
    };
    let points = tf.points().iter().map(|p| psi_render::tf::ControlPoint {
        attenuation: p.attenuation / s,
        ..*p
    });
    let Ok(tf) = TransferFunction::new(points.collect()) else {
        return;
    };
    let (eye, target) = (view.0.map(|x| x * s), view.1.map(|x| x * s));
    let Ok(camera) = Camera::new(eye, target, [0.0, 1.0, 0.0], 30.0) else {
        return;
    };
    if let Ok((other, _)) =
        psi_render::integrate::render(&scene, &tf, &camera, 6, 5, PsiTable::embedded())
    {
        let d = other.max_abs_diff(image).unwrap_or(f32::INFINITY);
        assert!(d <= 1e-6, "scaled by {s:e}: {d:e} off");
    }
}

/// The mesh with every cell cut into four at its centroid renders the same
/// image within 1/255 (`generate::split_at_centroids`: the same linear
/// field on more, smaller cells; the property, which
/// `crates/psi-render/tests/split.rs` checks on generated meshes, held here
/// to every mesh the fuzzers build). What differs is the walk: new faces
/// and edges inside every cell, a new vertex where the view from inside
/// starts (the centroid of the first cell), and more pieces composited. So
/// does the mesh with its points [`unmerged`]: the same cells, walked by
/// re-entering at boundary faces instead of across shared ones.
fn check_split_invariance(
    m: &TetMesh,
    tf: &TransferFunction,
    camera: &Camera,
    image: &psi_render::integrate::Image,
) {
    let split = psi_render::generate::split_at_centroids(m, |_| true).ok();
    for (what, mesh) in [("split at centroids", split), ("unmerged", unmerged(m))] {
        let Some(scene) = mesh.and_then(|mesh| Scene::new(&mesh).ok()) else {
            continue;
        };
        if let Ok((other, _)) =
            psi_render::integrate::render(&scene, tf, camera, 6, 5, PsiTable::embedded())
        {
            let d = other.max_abs_diff(image).unwrap_or(f32::INFINITY);
            assert!(d <= 1.0 / 255.0, "{what}: {:.2}/255 off", d * 255.0);
        }
    }
}

/// `m` with no point shared: every cell gets its own copies of its four
/// points, listed in an order of its own (one of five by its index), as
/// VTK filters that work cell by cell leave a mesh. No face is shared, so
/// the walk goes from cell to cell by re-entering at the next boundary
/// face, whose plane is computed from other points in another order.
pub fn unmerged(m: &TetMesh) -> Option<TetMesh> {
    let (mut points, mut scalars, mut tets) = (Vec::new(), Vec::new(), Vec::new());
    for (c, t) in m.tets.iter().enumerate() {
        let order = [
            [0, 1, 2, 3],
            [2, 0, 3, 1],
            [3, 2, 1, 0],
            [1, 3, 0, 2],
            [0, 2, 1, 3],
        ][c % 5];
        let b = u32::try_from(points.len()).ok()?;
        for k in order {
            points.push(m.points[t[k] as usize]);
            scalars.push(m.scalars[t[k] as usize]);
        }
        tets.push([b, b + 1, b + 2, b + 3]);
    }
    TetMesh::new(points, tets, scalars, &m.scalar_name).ok()
}

/// f64 3-vectors of the oracles below, their own (not psi-render's).
type V = [f64; 3];

fn sub(a: V, b: V) -> V {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: V, b: V) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: V, b: V) -> V {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

/// Every pixel of `image` against the same ray integrated without the walk:
/// each cell clipped against the ray in f64 on its own (its four planes,
/// relative to the eye; no adjacency, boundary faces, tiles, f32 or eye
/// placement), the pieces sorted by distance and composited front to back
/// with the segment formula and the closed-form Ψ (`exact::psi`). The cells
/// must not overlap. Each piece is cut where its scalar crosses one of
/// `tf`'s control points (in f64, where psi-render cuts in f32), so that τ
/// and C are linear along every part. Within
/// `tolerance` (the fuzz targets: 1/255), for meshes no farther from the
/// origin than 1e6 of their size (beyond, the f32 walk relative to the eye
/// is documented to lose accuracy, `docs/psi-render.md`). psi-render stops
/// a ray once its transmittance is below `OPAQUE`, at the end of a round
/// of cells: its pixel may lie anywhere from the light in front of that
/// point to all of it.
pub fn check_against_clipping(
    m: &TetMesh,
    tf: &TransferFunction,
    camera: &Camera,
    image: &psi_render::integrate::Image,
    tolerance: f64,
) {
    let (lo, hi) = m.bounds();
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::max);
    let far = (0..3)
        .map(|k| lo[k].abs().max(hi[k].abs()))
        .fold(0.0, f64::max);
    if far > 1e6 * size {
        return;
    }
    let o = camera.position;
    // (τ, r, g, b) at scalar s: linear between control points, the end
    // points' values beyond them (a single point's everywhere).
    let points = tf.points();
    let eval = |s: f64| -> [f64; 4] {
        let i = points.partition_point(|p| p.scalar <= s);
        let (p0, p1) = match points.len() {
            1 => (&points[0], &points[0]),
            n => (&points[i.clamp(1, n - 1) - 1], &points[i.clamp(1, n - 1)]),
        };
        let w = if points.len() == 1 {
            0.0
        } else {
            ((s - p0.scalar) / (p1.scalar - p0.scalar)).clamp(0.0, 1.0)
        };
        let lerp = |x: f64, y: f64| x + w * (y - x);
        [
            lerp(p0.attenuation, p1.attenuation),
            lerp(p0.color[0], p1.color[0]),
            lerp(p0.color[1], p1.color[1]),
            lerp(p0.color[2], p1.color[2]),
        ]
    };
    // Per cell: its outward planes n·x = k relative to the eye, and each
    // plane's value at its opposite point, for barycentric coordinates. A
    // face's plane is computed from its points in sorted order, so the two
    // cells that share it get bitwise-opposite planes and agree on which
    // of them holds a ray that lies in it.
    let cells: Vec<[(V, f64, f64, f64); 4]> = m
        .tets
        .iter()
        .map(|t| {
            let q = |v: u32| sub(m.points[v as usize], o);
            std::array::from_fn(|f| {
                let mut face = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]][f].map(|v| t[v]);
                face.sort_unstable();
                let [a, b, c] = face.map(q);
                let opposite = q(t[f]);
                let mut n = cross(sub(b, a), sub(c, a));
                if dot(n, sub(opposite, a)) > 0.0 {
                    n = n.map(|x| -x);
                }
                let k = dot(n, a);
                (n, k, dot(n, opposite) - k, m.scalars[t[f] as usize])
            })
        })
        .collect();
    let scalar = |c: &[(V, f64, f64, f64); 4], x: V| -> f64 {
        c.iter()
            .map(|&(n, k, h, s)| (dot(n, x) - k) / h * s)
            .sum::<f64>()
    };
    let (w, h) = (image.width, image.height);
    for j in 0..h {
        for i in 0..w {
            let d = camera.ray_dir(i, j, w, h);
            let mut pieces = Vec::new();
            for c in &cells {
                let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
                for &(n, k, _, _) in c {
                    let nd = dot(n, d);
                    if nd > 0.0 {
                        t1 = t1.min(k / nd);
                    } else if nd < 0.0 {
                        t0 = t0.max(k / nd);
                    } else if k < 0.0 || (k == 0.0 && n.map(|x| x > 0.0) <= n.map(|x| x < 0.0)) {
                        // Parallel to the plane and outside it, or in it
                        // and the cell whose normal is not the first
                        // positive (the other one holds the ray).
                        t1 = -1.0;
                    }
                }
                if t0 < t1 {
                    let at = |t: f64| d.map(|x| x * t);
                    pieces.push((t0, t1, scalar(c, at(t0)), scalar(c, at(t1))));
                }
            }
            pieces.sort_by(|a, b| a.0.total_cmp(&b.0));
            let (mut color, mut trans, mut opaque) = ([0.0f64; 3], 1.0f64, None);
            // Each piece cut where its scalar crosses a control point: τ and
            // C are linear in t between the cuts.
            let mut parts = Vec::new();
            for (t0, t1, s0, s1) in pieces {
                let mut cuts: Vec<(f64, f64)> = points
                    .iter()
                    .filter(|p| (s0.min(s1) < p.scalar) && (p.scalar < s0.max(s1)))
                    .map(|p| (t0 + (t1 - t0) * ((p.scalar - s0) / (s1 - s0)), p.scalar))
                    .collect();
                cuts.sort_by(|a, b| a.0.total_cmp(&b.0));
                let mut from = (t0, s0);
                for cut in cuts {
                    parts.push((from.0, cut.0, from.1, cut.1));
                    from = cut;
                }
                parts.push((from.0, t1, from.1, s1));
            }
            for (t0, t1, s_front, s_back) in parts {
                let (front, back) = (eval(s_front), eval(s_back));
                let length = t1 - t0;
                let (a, b) = (back[0] * length, front[0] * length);
                let psi = psi_lookup::exact::psi(a, b);
                let zeta = (-(0.5 * a + 0.5 * b)).exp();
                for k in 0..3 {
                    color[k] += trans * (back[k + 1] * (psi - zeta) + front[k + 1] * (1.0 - psi));
                }
                trans *= zeta;
                if trans < f64::from(psi_render::integrate::OPAQUE) && opaque.is_none() {
                    opaque = Some(color);
                }
            }
            // psi-render stops between the light up to the first part that
            // leaves less than OPAQUE through and all of it.
            let least = opaque.unwrap_or(color);
            let p = image.pixels[j * w + i];
            let off = (0..3)
                .map(|k| {
                    let x = f64::from(p[k]);
                    (least[k] - x).max(x - color[k]).max(0.0)
                })
                .fold(0.0, f64::max);
            assert!(
                off <= tolerance,
                "pixel ({i}, {j}): {p:?} rendered, {least:?} to {color:?} by clipping each cell \
                 ({off:.3e} off)"
            );
        }
    }
}

/// Whether two cells of `m` overlap, beyond 1e-9 of the mesh's size: no
/// face normal of either and no cross product of their edges is a
/// separating axis (the separating axis theorem for convex polyhedra; cells
/// that share a face, an edge or a point touch on such an axis). Where
/// cells overlap the image is whatever the walk makes of them (a soup of
/// overlapping cells, or cells that share no face because their points are
/// duplicated), and neither the split nor the clipping oracle applies.
/// psi-render refuses the overlaps it can see from a face (`Scene::new`: a
/// face shared by three cells, or two cells on the same side of their
/// face).
pub fn cells_overlap(m: &TetMesh) -> bool {
    let (lo, hi) = m.bounds();
    let size = (0..3).map(|k| hi[k] - lo[k]).fold(0.0f64, f64::max);
    let cells: Vec<[V; 4]> = m
        .tets
        .iter()
        .map(|t| t.map(|v| sub(m.points[v as usize], lo)))
        .collect();
    let edges =
        |c: &[V; 4]| [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)].map(|(i, j)| sub(c[j], c[i]));
    let normals = |c: &[V; 4]| {
        [(0, 1, 2), (0, 1, 3), (0, 2, 3), (1, 2, 3)]
            .map(|(i, j, k)| cross(sub(c[j], c[i]), sub(c[k], c[i])))
    };
    let separates = |a: &[V; 4], b: &[V; 4], axis: V| {
        let len = dot(axis, axis).sqrt();
        if len.is_nan() || len <= 0.0 {
            return false;
        }
        let eps = 1e-9 * size * len;
        let (mut alo, mut ahi, mut blo, mut bhi) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for k in 0..4 {
            let (x, y) = (dot(axis, a[k]), dot(axis, b[k]));
            (alo, ahi, blo, bhi) = (alo.min(x), ahi.max(x), blo.min(y), bhi.max(y));
        }
        ahi <= blo + eps || bhi <= alo + eps
    };
    // Sweep along x: only pairs whose bounding boxes meet are tested.
    let boxes: Vec<(V, V)> = cells
        .iter()
        .map(|c| {
            let lo = std::array::from_fn(|k| c.iter().map(|p| p[k]).fold(f64::MAX, f64::min));
            let hi = std::array::from_fn(|k| c.iter().map(|p| p[k]).fold(f64::MIN, f64::max));
            (lo, hi)
        })
        .collect();
    let mut order: Vec<usize> = (0..cells.len()).collect();
    order.sort_by(|&i, &j| boxes[i].0[0].total_cmp(&boxes[j].0[0]));
    let eps = 1e-9 * size;
    for (n, &i) in order.iter().enumerate() {
        for &j in &order[n + 1..] {
            if boxes[j].0[0] >= boxes[i].1[0] - eps {
                break;
            }
            if (1..3).any(|k| {
                boxes[j].0[k] >= boxes[i].1[k] - eps || boxes[i].0[k] >= boxes[j].1[k] - eps
            }) {
                continue;
            }
            let (a, b) = (&cells[i], &cells[j]);
            let axes = normals(a).into_iter().chain(normals(b)).chain(
                edges(a)
                    .into_iter()
                    .flat_map(|e| edges(b).map(move |f| cross(e, f))),
            );
            if !axes.into_iter().any(|axis| separates(a, b, axis)) {
                return true;
            }
        }
    }
    false
}

/// psi-render's transfer-function parser; an accepted function evaluates to
/// finite, non-negative (τ, r, g, b) everywhere, within its control points'
/// range.
pub fn tf(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    let tf = match TransferFunction::parse(text) {
        Ok(tf) => tf,
        Err(e) => return check_message(&e),
    };
    let pts = tf.points();
    let max: [f64; 4] = [0, 1, 2, 3].map(|c| {
        pts.iter()
            .map(|p| {
                if c == 0 {
                    p.attenuation
                } else {
                    p.color[c - 1]
                }
            })
            .fold(0.0, f64::max)
    });
    let xs = tf.scalars().to_vec();
    let mut probes = vec![f32::NEG_INFINITY, f32::INFINITY, f32::MIN, f32::MAX, 0.0];
    for w in xs.windows(2) {
        probes.extend([
            w[0],
            w[1],
            0.5 * w[0] + 0.5 * w[1],
            w[0] + 0.25 * (w[1] - w[0]),
        ]);
    }
    probes.extend(xs.iter().copied());
    for s in probes {
        let v = tf.eval(s);
        for c in 0..4 {
            assert!(
                v[c].is_finite() && v[c] >= -1e-6 * max[c] as f32 - 1e-30,
                "eval({s}) = {v:?}"
            );
            assert!(
                v[c] <= (max[c] * (1.0 + 1e-5)) as f32 + 1e-30,
                "eval({s}) = {v:?} exceeds the largest control value {max:?}"
            );
        }
    }
}
