//! Structure-of-arrays batches for [`crate::PsiTable::integrate_batch`].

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
