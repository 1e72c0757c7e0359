//! What the benchmarks of psi-lookup share: the segment data in its array
//! layouts, the VTK-style baseline loop and the streaming yardstick. Used by
//! `benches/lookup.rs` (criterion) and `examples/layouts.rs` (the layout
//! study of docs/performance.md).

#![allow(dead_code)] // each user takes part of it

use psi_lookup::{LightBatch, SegmentBatch};

pub struct Rng(pub u64);
impl Rng {
    pub fn unit(&mut self) -> f32 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        (self.0 >> 40) as f32 / (1u64 << 24) as f32
    }
}

/// Where the 13 arrays of a batch live.
#[derive(Clone, Copy, Debug)]
pub enum Layout {
    /// Separate `Vec`s, as the allocator places them: 16-byte aligned and,
    /// at 4,096 segments (16 KiB + a header apart) or 8M (page-aligned by
    /// `mmap`), nearly or exactly congruent modulo 4 KiB, so that element k
    /// of every array falls in the same L1 set.
    Vecs,
    /// One buffer; each array 64-byte aligned, successive arrays 256 bytes
    /// apart modulo 4 KiB.
    Aligned,
    /// As `Aligned`, but every array 16 bytes past a 64-byte boundary (each
    /// 64-byte vector load or store spans two cache lines).
    Misaligned,
    /// One buffer; each array 64-byte aligned and exactly n floats after
    /// the one before (for n a multiple of 1,024, all congruent modulo 4 KiB).
    Congruent,
}

/// Segments as a renderer makes them: lengths up to 0.1, τ log-uniform so
/// that τD spans 1e-4 … 1e3, colors in [0, 1].
pub struct Data {
    /// The 9 inputs then the 4 outputs, each its own `Vec` (`Layout::Vecs`),
    /// or one `Vec` holding all 13 (`Layout::Aligned`).
    pub buffers: Vec<Vec<f32>>,
    /// Start of array m: (buffer, offset).
    at: [(usize, usize); 13],
    n: usize,
}

impl Data {
    pub fn new(n: usize, layout: Layout) -> Data {
        let (mut buffers, at) = match layout {
            Layout::Vecs => {
                let mut v: Vec<Vec<f32>> = (0..9).map(|_| Vec::with_capacity(n)).collect();
                v.extend((0..4).map(|_| vec![0f32; n]));
                (v, std::array::from_fn(|m| (m, 0)))
            }
            Layout::Aligned | Layout::Misaligned | Layout::Congruent => {
                // Stride n + 64 floats: 256 bytes more than n, so (for n a
                // multiple of 1,024) each array sits 256 bytes further
                // along the 4 KiB cycle.
                let (stride, shift) = match layout {
                    Layout::Aligned => (n + 64, 0),
                    Layout::Misaligned => (n + 64, 4),
                    _ => (n, 0),
                };
                let buf = vec![0f32; 13 * stride + 32];
                let first = (64 - buf.as_ptr() as usize % 64) % 64 / 4 + shift;
                (vec![buf], std::array::from_fn(|m| (0, first + m * stride)))
            }
        };
        let mut rng = Rng(0x1234_5678_9abc_def1);
        let mut put = |m: usize, k: usize, v: f32| {
            let (b, o) = at[m];
            let buf = &mut buffers[b];
            if buf.len() == o + k {
                buf.push(v); // Layout::Vecs: the inputs grow as generated
            } else {
                buf[o + k] = v;
            }
        };
        for k in 0..n {
            let len = 0.001 + 0.099 * rng.unit();
            put(0, k, len);
            for m in 1..3 {
                put(m, k, 10f32.powf(rng.unit() * 7.0 - 3.0) / len * 0.1);
            }
            for m in 3..9 {
                put(m, k, rng.unit());
            }
        }
        Data { buffers, at, n }
    }

    pub fn run(&mut self, f: impl FnOnce(&SegmentBatch<'_>, &mut LightBatch<'_>)) {
        let n = self.n;
        let at = self.at;
        // Split the buffers into the 13 disjoint arrays, in order of start.
        let mut arrays: Vec<&mut [f32]> = Vec::with_capacity(13);
        match self.buffers.len() {
            1 => {
                let mut rest: &mut [f32] = &mut self.buffers[0];
                let mut pos = 0;
                for &(_, o) in &at {
                    let (_, tail) = std::mem::take(&mut rest).split_at_mut(o - pos);
                    let (array, tail) = tail.split_at_mut(n);
                    arrays.push(array);
                    rest = tail;
                    pos = o + n;
                }
            }
            _ => arrays.extend(self.buffers.iter_mut().map(|b| &mut b[..n])),
        }
        let [l, tb, tf, cb0, cb1, cb2, cf0, cf1, cf2, c0, c1, c2, t] = &mut arrays[..] else {
            unreachable!()
        };
        let batch = SegmentBatch {
            length: l,
            tau_back: tb,
            tau_front: tf,
            color_back: [cb0, cb1, cb2],
            color_front: [cf0, cf1, cf2],
        };
        let mut out = LightBatch {
            color: [c0, c1, c2],
            transmittance: t,
        };
        f(&batch, &mut out);
    }
}

/// VTK 9.7's approach: γ = x/(1+x), floor lookup in an n² table, f64 exp.
pub fn vtk_style(table: &[f32], n: usize, s: &SegmentBatch<'_>, out: &mut LightBatch<'_>) {
    let scale = (n - 1) as f32;
    for k in 0..s.len() {
        let a = s.tau_back[k] * s.length[k];
        let b = s.tau_front[k] * s.length[k];
        let gb = a / (1.0 + a);
        let gf = b / (1.0 + b);
        let i = ((gb * scale) as usize).min(n - 1);
        let j = ((gf * scale) as usize).min(n - 1);
        let psi = table[j * n + i];
        let zeta = (-0.5 * (f64::from(a) + f64::from(b))).exp() as f32;
        for c in 0..3 {
            out.color[c][k] = s.color_back[c][k] * (psi - zeta) + s.color_front[c][k] * (1.0 - psi);
        }
        out.transmittance[k] = zeta;
    }
}

/// A trivial pass that reads the 9 inputs and writes 4 outputs: slices
/// re-borrowed at one length so that the compiler drops the bounds checks
/// and vectorises it (AVX-512 with the bench's target features), making it
/// a bandwidth yardstick rather than a loop-overhead one.
pub fn stream(s: &SegmentBatch<'_>, out: &mut LightBatch<'_>) {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: AVX-512F was just detected.
        return unsafe { stream_avx512(s, out) };
    }
    stream_body(s, out)
}

/// [`stream_body`] compiled for AVX-512, the widest stores this machine has.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
unsafe fn stream_avx512(s: &SegmentBatch<'_>, out: &mut LightBatch<'_>) {
    stream_body(s, out)
}

#[inline(always)]
fn stream_body(s: &SegmentBatch<'_>, out: &mut LightBatch<'_>) {
    let n = s.len();
    let (l, tb, tf) = (&s.length[..n], &s.tau_back[..n], &s.tau_front[..n]);
    let cb = s.color_back.map(|c| &c[..n]);
    let cf = s.color_front.map(|c| &c[..n]);
    let [o0, o1, o2] = &mut out.color;
    let (o0, o1, o2) = (&mut o0[..n], &mut o1[..n], &mut o2[..n]);
    let t = &mut out.transmittance[..n];
    for k in 0..n {
        let x = l[k] + tb[k] + tf[k];
        o0[k] = cb[0][k] + cf[0][k] + x;
        o1[k] = cb[1][k] + cf[1][k] + x;
        o2[k] = cb[2][k] + cf[2][k] + x;
        t[k] = x;
    }
}
