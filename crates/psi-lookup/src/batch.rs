//! Structure-of-arrays batches for [`crate::PsiTable::integrate_batch`].

use crate::{PsiTable, Segment, SegmentLight};

/// Many segments as parallel slices (structure of arrays), all of one length.
/// Field meanings as in [`crate::Segment`].
#[derive(Debug, Clone, Copy)]
pub struct SegmentBatch<'a> {
    /// Length D of each segment.
    pub length: &'a [f32],
    /// τ_b of each segment.
    pub tau_back: &'a [f32],
    /// τ_f of each segment.
    pub tau_front: &'a [f32],
    /// C_b, one slice per channel.
    pub color_back: [&'a [f32]; 3],
    /// C_f, one slice per channel.
    pub color_front: [&'a [f32]; 3],
}

/// Where [`crate::PsiTable::integrate_batch`] writes: one slice per color
/// channel and one for ζ, each as long as the batch.
#[derive(Debug)]
pub struct LightBatch<'a> {
    /// Emitted color, one slice per channel.
    pub color: [&'a mut [f32]; 3],
    /// ζ of each segment.
    pub transmittance: &'a mut [f32],
}

/// The slices of a batch call do not all have the same length.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum BatchError {
    /// A slice's length differs from the first input slice's.
    #[error("batch slice `{field}` has length {actual}, expected {expected}")]
    LengthMismatch {
        /// The field that differs, e.g. `color_back[1]`.
        field: &'static str,
        /// The length of `length` (or of the first argument).
        expected: usize,
        /// The field's length.
        actual: usize,
    },
}

impl SegmentBatch<'_> {
    /// The number of segments (the length of `length`).
    #[must_use]
    pub fn len(&self) -> usize {
        self.length.len()
    }

    /// Whether the batch holds no segment.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.length.is_empty()
    }

    pub(crate) fn check(&self, out: &LightBatch<'_>) -> Result<usize, BatchError> {
        let n = self.length.len();
        let fields: [(&'static str, usize); 12] = [
            ("tau_back", self.tau_back.len()),
            ("tau_front", self.tau_front.len()),
            ("color_back[0]", self.color_back[0].len()),
            ("color_back[1]", self.color_back[1].len()),
            ("color_back[2]", self.color_back[2].len()),
            ("color_front[0]", self.color_front[0].len()),
            ("color_front[1]", self.color_front[1].len()),
            ("color_front[2]", self.color_front[2].len()),
            ("out.color[0]", out.color[0].len()),
            ("out.color[1]", out.color[1].len()),
            ("out.color[2]", out.color[2].len()),
            ("out.transmittance", out.transmittance.len()),
        ];
        for (field, actual) in fields {
            if actual != n {
                return Err(BatchError::LengthMismatch {
                    field,
                    expected: n,
                    actual,
                });
            }
        }
        Ok(n)
    }
}

/// Arrays in a [`SegmentArrays`]: the 9 inputs, then the 4 outputs.
const ARRAYS: usize = 13;

/// Owned storage for a batch of segments and their light, laid out the way
/// the batch kernels run fastest.
///
/// All 13 arrays (9 inputs, 4 outputs) are cut from one allocation, each
/// 64-byte aligned and 256 bytes further along the 4 KiB cycle than the one
/// before, so that element k of different arrays never shares an L1 set and
/// no vector load straddles two cache lines. Separately allocated `Vec`s are
/// placed by the allocator nearly or exactly congruent modulo 4 KiB, where
/// [`PsiTable::integrate_batch`](crate::PsiTable::integrate_batch) measured
/// up to 1.4× slower in cache (docs/performance.md, `integrate_batch` versus
/// `integrate_batch_aligned`). The light is that of the last
/// [`integrate`](Self::integrate).
///
/// ```
/// use psi_lookup::{PsiTable, Segment, SegmentArrays};
///
/// let mut arrays = SegmentArrays::with_capacity(4096);
/// for k in 0..1000 {
///     arrays.push(&Segment {
///         length: 0.01,
///         tau_back: k as f32,
///         tau_front: 1.0,
///         color_back: [1.0, 0.5, 0.0],
///         color_front: [0.0, 0.5, 1.0],
///     });
/// }
/// arrays.integrate(PsiTable::embedded());
/// let light = arrays.light(999).unwrap();
/// assert!(light.transmittance > 0.0 && light.transmittance < 1.0);
/// assert_eq!(arrays.transmittance().len(), 1000);
/// ```
#[derive(Debug, Default)]
pub struct SegmentArrays {
    buf: Vec<f32>,
    /// Start of array 0 in `buf` (64-byte alignment).
    first: usize,
    /// Floats from one array's start to the next's.
    stride: usize,
    /// Segments each array holds room for.
    capacity: usize,
    len: usize,
}

/// A clone gets its own aligned layout (a copy of the buffer could start
/// elsewhere modulo 64 bytes).
impl Clone for SegmentArrays {
    fn clone(&self) -> SegmentArrays {
        let mut c = SegmentArrays::with_capacity(self.capacity);
        for m in 0..ARRAYS {
            let (from, to) = (self.first + m * self.stride, c.first + m * c.stride);
            c.buf[to..to + self.len].copy_from_slice(&self.buf[from..from + self.len]);
        }
        c.len = self.len;
        c
    }
}

impl SegmentArrays {
    /// Empty, with no storage yet.
    #[must_use]
    pub fn new() -> SegmentArrays {
        SegmentArrays::default()
    }

    /// Empty, with room for `capacity` segments before it reallocates.
    #[must_use]
    pub fn with_capacity(capacity: usize) -> SegmentArrays {
        let mut arrays = SegmentArrays::new();
        arrays.reserve(capacity);
        arrays
    }

    /// Segments held.
    #[must_use]
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no segment is held.
    #[must_use]
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Segments it holds room for without reallocating.
    #[must_use]
    pub fn capacity(&self) -> usize {
        self.capacity
    }

    /// Drops every segment, keeping the storage.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Makes room for at least `additional` more segments.
    pub fn reserve(&mut self, additional: usize) {
        let need = self.len.saturating_add(additional);
        if need <= self.capacity {
            return;
        }
        let capacity = need.max(self.capacity.saturating_mul(2)).max(64);
        // The smallest stride ≥ capacity that is 64 floats (256 bytes) past a
        // multiple of 1,024 floats (4 KiB): the 13 arrays then start 256
        // bytes apart modulo 4 KiB (13 × 256 < 4,096).
        let stride = capacity.saturating_sub(64).div_ceil(1024) * 1024 + 64;
        // 15 spare floats to align the first array to 64 bytes.
        let mut buf = vec![0f32; ARRAYS * stride + 15];
        let first = (64 - buf.as_ptr() as usize % 64) % 64 / 4;
        for m in 0..ARRAYS {
            let (old, new) = (self.first + m * self.stride, first + m * stride);
            buf[new..new + self.len].copy_from_slice(&self.buf[old..old + self.len]);
        }
        *self = SegmentArrays {
            buf,
            first,
            stride,
            capacity,
            len: self.len,
        };
    }

    /// Appends a segment (its light is set by the next
    /// [`integrate`](Self::integrate)).
    pub fn push(&mut self, segment: &Segment) {
        if self.len == self.capacity {
            self.reserve(1);
        }
        let k = self.first + self.len;
        let values = [
            segment.length,
            segment.tau_back,
            segment.tau_front,
            segment.color_back[0],
            segment.color_back[1],
            segment.color_back[2],
            segment.color_front[0],
            segment.color_front[1],
            segment.color_front[2],
        ];
        for (m, v) in values.into_iter().enumerate() {
            self.buf[k + m * self.stride] = v;
        }
        self.len += 1;
    }

    /// Segment `k`, if held.
    #[must_use]
    pub fn segment(&self, k: usize) -> Option<Segment> {
        (k < self.len).then(|| {
            let v = |m: usize| self.array(m)[k];
            Segment {
                length: v(0),
                tau_back: v(1),
                tau_front: v(2),
                color_back: [v(3), v(4), v(5)],
                color_front: [v(6), v(7), v(8)],
            }
        })
    }

    /// The light of segment `k` from the last [`integrate`](Self::integrate),
    /// if held (zero for segments pushed since).
    #[must_use]
    pub fn light(&self, k: usize) -> Option<SegmentLight> {
        (k < self.len).then(|| {
            let v = |m: usize| self.array(m)[k];
            SegmentLight {
                color: [v(9), v(10), v(11)],
                transmittance: v(12),
            }
        })
    }

    /// Array `m`, `len` long.
    fn array(&self, m: usize) -> &[f32] {
        let start = self.first + m * self.stride;
        &self.buf[start..start + self.len]
    }

    /// The emitted colors from the last [`integrate`](Self::integrate), one
    /// slice per channel.
    #[must_use]
    pub fn colors(&self) -> [&[f32]; 3] {
        [self.array(9), self.array(10), self.array(11)]
    }

    /// ζ of each segment from the last [`integrate`](Self::integrate).
    #[must_use]
    pub fn transmittance(&self) -> &[f32] {
        self.array(12)
    }

    /// The inputs as a [`SegmentBatch`] and the outputs as a [`LightBatch`],
    /// for calling a batch kernel directly (e.g.
    /// [`PsiTable::integrate_batch_with`](crate::PsiTable::integrate_batch_with)).
    pub fn split(&mut self) -> (SegmentBatch<'_>, LightBatch<'_>) {
        let (n, stride) = (self.len, self.stride);
        let mut arrays: [&mut [f32]; ARRAYS] = Default::default();
        let mut rest = &mut self.buf[self.first..];
        for a in &mut arrays {
            // `buf` holds 13 strides after `first` (≤ 15 floats in).
            let (head, tail) = std::mem::take(&mut rest).split_at_mut(stride);
            *a = &mut head[..n];
            rest = tail;
        }
        let [l, tb, tf, cb0, cb1, cb2, cf0, cf1, cf2, c0, c1, c2, t] = arrays;
        (
            SegmentBatch {
                length: l,
                tau_back: tb,
                tau_front: tf,
                color_back: [cb0, cb1, cb2],
                color_front: [cf0, cf1, cf2],
            },
            LightBatch {
                color: [c0, c1, c2],
                transmittance: t,
            },
        )
    }

    /// Computes the light of every segment held, with the fastest kernel.
    pub fn integrate(&mut self, table: &PsiTable) {
        let (batch, mut out) = self.split();
        // Every array is `len` long by construction, so the length check
        // cannot fail.
        let checked = table.integrate_batch(&batch, &mut out);
        debug_assert!(checked.is_ok());
    }
}
