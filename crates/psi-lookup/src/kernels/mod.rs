//! Batch kernels: a scalar reference beside one backend per instruction set,
//! chosen once at run time.
//!
//! | backend  | file          | when                                             |
//! |----------|---------------|--------------------------------------------------|
//! | AVX-512  | `avx512.rs`   | x86-64 with AVX-512F (16 lanes)                  |
//! | AVX2+FMA | `avx2.rs`     | x86-64 with AVX2 and FMA (8 lanes)               |
//! | NEON     | `neon.rs`     | aarch64 (4 lanes)                                |
//! | scalar   | `scalar.rs`   | always; the reference the others are tested to   |
//!
//! Every backend computes the steps of [`scalar`] for the mappings with a
//! cheap power (P = 1, ½, ¼), to within about an ulp of the cell coordinate
//! (the AVX-512 backend reaches z^(−¼) by one Newton step on y⁻⁴ = z rather
//! than through a square root); tables with another P use the scalar kernel.
//! The environment variable `PSI_KERNEL` (`scalar`, `avx2`, `avx512`, `neon`)
//! forces a backend at first use, if the machine has it.

#[cfg(target_arch = "x86_64")]
use std::mem::MaybeUninit;
use std::sync::OnceLock;

use crate::batch::{LightBatch, SegmentBatch};
use crate::mapping::{AxisMapping, PowerKind};

#[cfg(target_arch = "x86_64")]
mod avx2;
#[cfg(target_arch = "x86_64")]
mod avx512;
#[cfg(target_arch = "aarch64")]
mod neon;
pub(crate) mod scalar;

/// A batch-kernel backend.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Kernel {
    /// The portable scalar reference.
    Scalar,
    /// x86-64 AVX2 with FMA, 8 lanes.
    Avx2,
    /// x86-64 AVX-512F, 16 lanes.
    Avx512,
    /// aarch64 NEON, 4 lanes.
    Neon,
}

impl Kernel {
    /// The backend's name as `PSI_KERNEL` spells it.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Kernel::Scalar => "scalar",
            Kernel::Avx2 => "avx2",
            Kernel::Avx512 => "avx512",
            Kernel::Neon => "neon",
        }
    }

    /// Whether this machine can run the backend.
    #[must_use]
    pub fn is_available(self) -> bool {
        match self {
            Kernel::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Kernel::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(target_arch = "aarch64")]
            Kernel::Neon => std::arch::is_aarch64_feature_detected!("neon"),
            #[allow(unreachable_patterns)]
            _ => false,
        }
    }

    /// Every backend this machine can run, fastest first, scalar last.
    #[must_use]
    pub fn available() -> Vec<Kernel> {
        [Kernel::Avx512, Kernel::Avx2, Kernel::Neon, Kernel::Scalar]
            .into_iter()
            .filter(|k| k.is_available())
            .collect()
    }

    /// The backend batch calls use: `PSI_KERNEL` if set and available, else
    /// the fastest available. Decided once per process.
    #[must_use]
    pub fn active() -> Kernel {
        static ACTIVE: OnceLock<Kernel> = OnceLock::new();
        *ACTIVE.get_or_init(|| {
            let forced = std::env::var("PSI_KERNEL").ok();
            let all = Kernel::available();
            forced
                .and_then(|name| all.iter().copied().find(|k| k.name() == name))
                .unwrap_or(all[0])
        })
    }
}

impl std::fmt::Display for Kernel {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Segments a block of the x86 SIMD kernels holds. Each block is done in two
/// passes — cells, fractions and ζ first, into a [`Scratch`] in L1; then the
/// corner loads and Eq. 1.5 — so that each loop body is short and the
/// out-of-order core overlaps several iterations (one fused loop was
/// latency-bound at ~250 µops an iteration; docs/performance.md).
#[cfg(target_arch = "x86_64")]
pub(crate) const BLOCK: usize = 256;

/// Per-lane results of the first pass of a block (4 KiB), left uninitialised:
/// zeroing it cost about 35 ns a call (two `memset`s of 4 KiB in a streamed
/// batch), a quarter of the time of a 32-segment batch. Every lane the second
/// pass reads was written by the first pass of the same block, which stores
/// whole vectors at every offset the second pass visits.
#[cfg(target_arch = "x86_64")]
pub(crate) struct Scratch {
    /// Byte offset of the cell's quad in `View::quads`, 16·(j·(width − 1) + i).
    pub(crate) cell: [MaybeUninit<u32>; BLOCK],
    /// Fraction along the back axis; NaN marks a NaN input.
    pub(crate) fx: [MaybeUninit<f32>; BLOCK],
    /// Fraction along the front axis.
    pub(crate) fy: [MaybeUninit<f32>; BLOCK],
    /// ζ (AVX-512's `integrate_batch`, which writes the output in pass 2).
    pub(crate) zeta: [MaybeUninit<f32>; BLOCK],
}

#[cfg(target_arch = "x86_64")]
impl Scratch {
    pub(crate) fn new() -> Scratch {
        Scratch {
            cell: [MaybeUninit::uninit(); BLOCK],
            fx: [MaybeUninit::uninit(); BLOCK],
            fy: [MaybeUninit::uninit(); BLOCK],
            zeta: [MaybeUninit::uninit(); BLOCK],
        }
    }
}

/// One axis of a table as the kernels use it.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axis {
    pub(crate) mapping: AxisMapping,
    /// n − 1 as f32: γ = 1 lands on the last node.
    pub(crate) last: f32,
    /// n − 1 cells.
    pub(crate) cells: usize,
    /// 1/S.
    pub(crate) inv_scale: f32,
    pub(crate) kind: PowerKind,
}

impl Axis {
    pub(crate) fn new(mapping: AxisMapping, n: usize) -> Axis {
        Axis {
            mapping,
            last: (n - 1) as f32,
            cells: n - 1,
            inv_scale: (1.0 / mapping.scale()) as f32,
            kind: mapping.kind(),
        }
    }
}

/// A borrowed table: entries row-major (`height` rows of `width`), both axes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct View<'a> {
    pub(crate) values: &'a [f32],
    /// The corners of every cell, `(width − 1)` a row (see `PsiTable`).
    pub(crate) quads: &'a [[f32; 4]],
    pub(crate) width: usize,
    pub(crate) back: Axis,
    pub(crate) front: Axis,
}

impl View<'_> {
    /// Whether the SIMD backends implement both axes' mappings.
    fn simd_ok(&self) -> bool {
        self.back.kind != PowerKind::General && self.front.kind != PowerKind::General
    }
}

/// Ψ for each pair with `kernel`; lengths checked by the caller.
pub(crate) fn psi_batch(kernel: Kernel, view: &View<'_>, a: &[f32], b: &[f32], out: &mut [f32]) {
    debug_assert!(a.len() == out.len() && b.len() == out.len());
    match kernel {
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 if view.simd_ok() && kernel.is_available() => {
            // SAFETY: AVX-512F was detected just above (is_available).
            unsafe { avx512::psi_batch(view, a, b, out) }
        }
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 if view.simd_ok() && kernel.is_available() => {
            // SAFETY: AVX2 and FMA were detected just above (is_available).
            unsafe { avx2::psi_batch(view, a, b, out) }
        }
        #[cfg(target_arch = "aarch64")]
        Kernel::Neon if view.simd_ok() && kernel.is_available() => {
            // SAFETY: NEON was detected just above (is_available).
            unsafe { neon::psi_batch(view, a, b, out) }
        }
        _ => scalar::psi_batch(view, a, b, out),
    }
}

/// Every segment of a batch with `kernel`; lengths checked by the caller.
pub(crate) fn integrate_batch(
    kernel: Kernel,
    view: &View<'_>,
    s: &SegmentBatch<'_>,
    out: &mut LightBatch<'_>,
) {
    match kernel {
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx512 if view.simd_ok() && kernel.is_available() => {
            // SAFETY: AVX-512F was detected just above (is_available).
            unsafe { avx512::integrate_batch(view, s, out) }
        }
        #[cfg(target_arch = "x86_64")]
        Kernel::Avx2 if view.simd_ok() && kernel.is_available() => {
            // SAFETY: AVX2 and FMA were detected just above (is_available).
            unsafe { avx2::integrate_batch(view, s, out) }
        }
        #[cfg(target_arch = "aarch64")]
        Kernel::Neon if view.simd_ok() && kernel.is_available() => {
            // SAFETY: NEON was detected just above (is_available).
            unsafe { neon::integrate_batch(view, s, out) }
        }
        _ => scalar::integrate_batch(view, s, out),
    }
}
