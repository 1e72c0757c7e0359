//! [`PsiTable`]: a loaded Ψ table and its lookups.

use std::path::Path;
use std::sync::OnceLock;

use crate::batch::{BatchError, LightBatch, SegmentBatch};
use crate::error::TableError;
use crate::format::TableMeta;
use crate::kernels::{self, scalar, Axis, Kernel, View};
use crate::segment::{Segment, SegmentLight};

/// A Ψ table in memory: `height` rows (front axis) of `width` entries (back
/// axis), f32, with the mappings of its axes.
///
/// Lookups take the back optical depth first, as in Moreland's Ψ(τ_bD, τ_fD).
/// (VTK's `vtkUnstructuredGridPartialPreIntegration::Psi` takes the front
/// first.) Every f32 input has a defined result: negative values and −0
/// count as 0, +∞ and huge finite values give the limit at the last node
/// (Ψ = 0), NaN gives NaN; no input reads outside the table.
///
/// ```
/// use psi_lookup::{exact, PsiTable};
/// let table = PsiTable::embedded();
/// let psi = table.psi(2.0, 0.5);
/// assert!((psi as f64 - exact::psi(2.0, 0.5)).abs() < 3e-6);
/// assert_eq!(table.psi(f32::INFINITY, 1.0), 0.0);
/// assert_eq!(table.psi(-10.0, 0.0), 1.0);
/// ```
#[derive(Debug, Clone)]
pub struct PsiTable {
    meta: TableMeta,
    values: Vec<f32>,
    /// Every cell's corners and differences along the back axis side by side,
    /// `quads[j·(width − 1) + i] = [v(i, j), v(i + 1, j) − v(i, j), v(i, j + 1),
    /// v(i + 1, j + 1) − v(i, j + 1)]` (the two f32 subtractions the bilinear
    /// step would make, done once here: the kernels' results are unchanged
    /// to the bit), so a SIMD lane fetches its cell with one 16-byte load: gathers are
    /// microcoded and slow on some CPUs (Zen 4: ~25 cycles per 8-element
    /// gather, measured in docs/performance.md). 16 bytes a cell: 4 MiB at 512².
    quads: Vec<[f32; 4]>,
    back: Axis,
    front: Axis,
}

/// The default table, compiled in (see `tables/manifest.toml`).
static EMBEDDED_BYTES: &[u8] = include_bytes!(concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../tables/default-512.psit"
));

impl PsiTable {
    /// Build a table from its metadata and entries (row-major, row = front
    /// index), checking the dimensions and that every entry is in [0, 1].
    pub fn new(meta: TableMeta, values: Vec<f32>) -> Result<PsiTable, TableError> {
        let (width, height) =
            crate::format::check_dimensions(meta.width as u64, meta.height as u64)?;
        if values.len() != width * height {
            return Err(TableError::header(
                "entries",
                format!("{} entries for a {width}×{height} table", values.len()),
            ));
        }
        if let Some(k) = values.iter().position(|v| !(0.0..=1.0).contains(v)) {
            return Err(TableError::BadEntry {
                column: k % width,
                row: k / width,
                value: values[k],
            });
        }
        let quads = (0..height - 1)
            .flat_map(|j| (0..width - 1).map(move |i| (i, j)))
            .map(|(i, j)| {
                let k = j * width + i;
                [
                    values[k],
                    values[k + 1] - values[k],
                    values[k + width],
                    values[k + width + 1] - values[k + width],
                ]
            })
            .collect();
        Ok(PsiTable {
            quads,
            back: Axis::new(meta.mapping_back, width),
            front: Axis::new(meta.mapping_front, height),
            meta,
            values,
        })
    }

    /// The default table from `tables/`, compiled into the crate: 512×512 f32,
    /// max |Ψ − exact| ≤ 3e-6 over all of [0, ∞)² (see `docs/accuracy.md`).
    /// Decoded and checked once, on first use, thread-safely.
    #[must_use]
    pub fn embedded() -> &'static PsiTable {
        static TABLE: OnceLock<PsiTable> = OnceLock::new();
        TABLE.get_or_init(|| match crate::format::decode(EMBEDDED_BYTES) {
            Ok(t) => t,
            // The bytes are fixed at compile time and checked by the test
            // suite; this cannot happen in a build that passed its tests.
            Err(e) => panic!("the embedded Ψ table is corrupt: {e}"),
        })
    }

    /// Load a `.psit` or OpenEXR table; the format is told by content.
    pub fn load(path: impl AsRef<Path>) -> Result<PsiTable, TableError> {
        let path = path.as_ref();
        let bytes = std::fs::read(path).map_err(|e| TableError::io(path, e))?;
        Self::from_bytes(&bytes)
    }

    /// Decode a `.psit` or OpenEXR table from bytes; the format is told by
    /// content. Refuses bad data with a typed error, never panics.
    pub fn from_bytes(bytes: &[u8]) -> Result<PsiTable, TableError> {
        crate::format::decode(bytes)
    }

    /// Save to `path` in the format its extension names (`.psit` or `.exr`),
    /// atomically: no partial file is ever left at `path`.
    pub fn save(&self, path: impl AsRef<Path>) -> Result<(), TableError> {
        crate::format::save(self, path.as_ref())
    }

    /// The table's metadata.
    #[must_use]
    pub fn meta(&self) -> &TableMeta {
        &self.meta
    }

    /// Columns (back axis nodes).
    #[must_use]
    pub fn width(&self) -> usize {
        self.meta.width
    }

    /// Rows (front axis nodes).
    #[must_use]
    pub fn height(&self) -> usize {
        self.meta.height
    }

    /// All entries, row-major: entry (column i, row j) at `j·width + i`.
    #[must_use]
    pub fn values(&self) -> &[f32] {
        &self.values
    }

    /// The stored entry at column `i` (back node), row `j` (front node).
    #[must_use]
    pub fn node(&self, i: usize, j: usize) -> Option<f32> {
        if i < self.width() && j < self.height() {
            Some(self.values[j * self.width() + i])
        } else {
            None
        }
    }

    pub(crate) fn view(&self) -> View<'_> {
        View {
            values: &self.values,
            quads: &self.quads,
            width: self.meta.width,
            back: self.back,
            front: self.front,
        }
    }

    /// Bilinear Ψ(τ_bD, τ_fD), back first. See the type docs for the
    /// treatment of special values.
    #[inline]
    #[must_use]
    pub fn psi(&self, tau_back_d: f32, tau_front_d: f32) -> f32 {
        scalar::psi_one(&self.view(), tau_back_d, tau_front_d)
    }

    /// Ψ for many pairs with the fastest kernel ([`Kernel::active`]).
    ///
    /// # Panics
    ///
    /// If the three slices differ in length.
    pub fn psi_batch(&self, tau_back_d: &[f32], tau_front_d: &[f32], out: &mut [f32]) {
        self.psi_batch_with(Kernel::active(), tau_back_d, tau_front_d, out);
    }

    /// [`psi_batch`](Self::psi_batch) with a chosen kernel (one the machine
    /// lacks falls back to scalar): for tests and benchmarks.
    ///
    /// # Panics
    ///
    /// If the three slices differ in length.
    pub fn psi_batch_with(
        &self,
        kernel: Kernel,
        tau_back_d: &[f32],
        tau_front_d: &[f32],
        out: &mut [f32],
    ) {
        assert!(
            tau_back_d.len() == out.len() && tau_front_d.len() == out.len(),
            "psi_batch: slice lengths differ ({}, {}, out {})",
            tau_back_d.len(),
            tau_front_d.len(),
            out.len()
        );
        kernels::psi_batch(kernel, &self.view(), tau_back_d, tau_front_d, out);
    }

    /// The light of one segment (Moreland's Eq. 1.5): emitted color
    /// `C_b(Ψ − ζ) + C_f(1 − Ψ)` and transmittance ζ.
    ///
    /// ```
    /// use psi_lookup::{PsiTable, Segment};
    /// let table = PsiTable::embedded();
    /// let light = table.integrate(&Segment {
    ///     length: 2.0,
    ///     tau_back: 1.0,
    ///     tau_front: 1.0,
    ///     color_back: [1.0, 0.0, 0.0],
    ///     color_front: [1.0, 0.0, 0.0],
    /// });
    /// // Constant color: the emitted light is C·(1 − ζ).
    /// let zeta = (-2.0f32).exp();
    /// assert!((light.transmittance - zeta).abs() < 1e-6);
    /// assert!((light.color[0] - (1.0 - zeta)).abs() < 1e-5);
    /// ```
    #[inline]
    #[must_use]
    pub fn integrate(&self, segment: &Segment) -> SegmentLight {
        let (color, transmittance) = scalar::integrate_one(
            &self.view(),
            segment.length,
            segment.tau_back,
            segment.tau_front,
            segment.color_back,
            segment.color_front,
        );
        SegmentLight {
            color,
            transmittance,
        }
    }

    /// [`integrate`](Self::integrate) for every segment of a batch, with the
    /// fastest kernel. Errors if any slice's length differs from
    /// `segments.length`'s.
    ///
    /// Speed depends on where the arrays live as well as on the kernel:
    /// 64-byte-aligned arrays that are not all congruent modulo 4 KiB (e.g.
    /// cut from one buffer at strides that are not a multiple of 4 KiB) run
    /// about 10 % faster in cache than separately allocated `Vec`s
    /// (docs/performance.md). With AVX-512, batches of 2²⁰ segments or more
    /// prefetch their inputs and write their outputs with non-temporal
    /// stores, which bypass the caches: at that size the outputs would not
    /// have stayed in cache anyway.
    pub fn integrate_batch(
        &self,
        segments: &SegmentBatch<'_>,
        out: &mut LightBatch<'_>,
    ) -> Result<(), BatchError> {
        self.integrate_batch_with(Kernel::active(), segments, out)
    }

    /// [`integrate_batch`](Self::integrate_batch) with a chosen kernel (one
    /// the machine lacks falls back to scalar): for tests and benchmarks.
    pub fn integrate_batch_with(
        &self,
        kernel: Kernel,
        segments: &SegmentBatch<'_>,
        out: &mut LightBatch<'_>,
    ) -> Result<(), BatchError> {
        segments.check(out)?;
        kernels::integrate_batch(kernel, &self.view(), segments, out);
        Ok(())
    }
}
