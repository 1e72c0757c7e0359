//! (in progress)
use super::View;
use crate::batch::{LightBatch, SegmentBatch};
pub(super) unsafe fn psi_batch(view: &View<'_>, a: &[f32], b: &[f32], out: &mut [f32]) {
    super::scalar::psi_batch(view, a, b, out)
}
pub(super) unsafe fn integrate_batch(view: &View<'_>, s: &SegmentBatch<'_>, out: &mut LightBatch<'_>) {
    super::scalar::integrate_batch(view, s, out)
}
