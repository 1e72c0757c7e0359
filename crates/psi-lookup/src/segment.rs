//! The segment formula and front-to-back compositing: the one place where
//! Ψ and ζ become light.
//!
//! A ray crosses a cell over a length D. Attenuation τ and color C vary
//! linearly from the back face (τ_b, C_b) to the front face (τ_f, C_f), the
//! face nearer the eye. With emission density τ(s)·C(s) the light leaving the
//! front face is (Moreland's Eq. 1.5)
//!
//! ```text
//! I = I0·ζ + C_b·(Ψ − ζ) + C_f·(1 − Ψ),     ζ = exp(−(τ_b + τ_f)·D/2)
//! ```
//!
//! where I0 is the light entering through the back face and Ψ = Ψ(τ_bD, τ_fD).
//! [`SegmentLight::color`] is the emitted part, `C_b(Ψ − ζ) + C_f(1 − Ψ)`;
//! [`SegmentLight::transmittance`] is ζ.

/// One ray segment through a cell: length D, attenuation τ (per unit length)
/// and color at the back face (far from the eye) and the front face.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Segment {
    /// Length D of the segment.
    pub length: f32,
    /// Attenuation τ_b at the back face, per unit length.
    pub tau_back: f32,
    /// Attenuation τ_f at the front face, per unit length.
    pub tau_front: f32,
    /// Color C_b at the back face.
    pub color_back: [f32; 3],
    /// Color C_f at the front face.
    pub color_front: [f32; 3],
}

/// The light a segment contributes: the color it emits toward its front face
/// and the fraction of light from behind that it lets through.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SegmentLight {
    /// `C_b(Ψ − ζ) + C_f(1 − Ψ)`, the emitted light leaving the front face.
    pub color: [f32; 3],
    /// ζ = exp(−(τ_b + τ_f)D/2).
    pub transmittance: f32,
}

impl SegmentLight {
    /// A segment that emits nothing and lets everything through.
    pub const CLEAR: SegmentLight = SegmentLight {
        color: [0.0; 3],
        transmittance: 1.0,
    };

    /// The light leaving the front face when `incoming` enters the back face:
    /// `incoming·ζ + color`.
    #[must_use]
    pub fn apply(&self, incoming: [f32; 3]) -> [f32; 3] {
        std::array::from_fn(|c| incoming[c] * self.transmittance + self.color[c])
    }
}

/// The optical depths (τ_bD, τ_fD) of a segment as the lookup sees them:
/// computed as f32 products; a negative result (negative τ or D) or −0 counts
/// as 0; NaN (from a NaN input or 0·∞) stays NaN.
#[inline]
#[must_use]
pub fn optical_depths(length: f32, tau_back: f32, tau_front: f32) -> (f32, f32) {
    (sanitize(tau_back * length), sanitize(tau_front * length))
}

/// Negative and −0 become +0, NaN stays NaN, everything else is unchanged.
#[inline]
pub(crate) fn sanitize(x: f32) -> f32 {
    if x > 0.0 || x.is_nan() {
        x
    } else {
        0.0
    }
}

/// ζ = exp(−(τ_bD + τ_fD)/2), the transmittance of a segment (Moreland's
/// Eq. 1.5). Arguments as in [`crate::PsiTable::psi`]: negative and −0 count as
/// 0, +∞ gives 0, NaN gives NaN.
///
/// ```
/// use psi_lookup::zeta;
/// assert_eq!(zeta(0.0, 0.0), 1.0);
/// assert!((zeta(1.0, 3.0) - (-2.0f32).exp()).abs() < 1e-7);
/// assert_eq!(zeta(f32::INFINITY, 0.0), 0.0);
/// ```
#[inline]
#[must_use]
pub fn zeta(tau_back_d: f32, tau_front_d: f32) -> f32 {
    let a = sanitize(tau_back_d);
    let b = sanitize(tau_front_d);
    // Halves first so that the sum cannot overflow to +∞ before the exp.
    (-(0.5 * a + 0.5 * b)).exp()
}

/// Moreland's Eq. 1.5 given Ψ and ζ: clamps Ψ into [ζ, 1] (the true Ψ always
/// lies there; the clamp keeps both weights non-negative whatever the table's
/// interpolation error) and forms the emitted color. NaN in Ψ or ζ gives NaN.
#[inline]
#[must_use]
pub fn light_from(
    psi: f32,
    zeta: f32,
    color_back: [f32; 3],
    color_front: [f32; 3],
) -> SegmentLight {
    let psi = clamp_psi(psi, zeta);
    let wb = psi - zeta;
    let wf = 1.0 - psi;
    SegmentLight {
        color: std::array::from_fn(|c| color_back[c] * wb + color_front[c] * wf),
        transmittance: zeta,
    }
}

/// Ψ clamped into [ζ, 1], NaN kept.
#[inline]
pub(crate) fn clamp_psi(psi: f32, zeta: f32) -> f32 {
    if psi.is_nan() || zeta.is_nan() {
        return f32::NAN;
    }
    psi.max(zeta).min(1.0)
}

/// Front-to-back compositing along one ray: segments are added in order from
/// the eye outward; each one's light is dimmed by everything in front of it.
///
/// ```text
/// color ← color + T·light.color,    T ← T·light.transmittance
/// ```
///
/// ```
/// use psi_lookup::{RayAccumulator, SegmentLight};
/// let mut ray = RayAccumulator::new();
/// ray.add(&SegmentLight { color: [0.5, 0.0, 0.0], transmittance: 0.5 });
/// ray.add(&SegmentLight { color: [0.0, 1.0, 0.0], transmittance: 0.0 });
/// assert_eq!(ray.color, [0.5, 0.5, 0.0]);
/// assert!(ray.is_opaque(1e-3));
/// ```
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayAccumulator {
    /// Light gathered so far, as seen by the eye.
    pub color: [f32; 3],
    /// Transmittance from the eye to the current point.
    pub transmittance: f32,
}

impl Default for RayAccumulator {
    fn default() -> Self {
        Self::new()
    }
}

impl RayAccumulator {
    /// Nothing gathered yet, full transmittance.
    #[must_use]
    pub fn new() -> Self {
        RayAccumulator {
            color: [0.0; 3],
            transmittance: 1.0,
        }
    }

    /// Add the next segment behind everything added so far.
    #[inline]
    pub fn add(&mut self, light: &SegmentLight) {
        for c in 0..3 {
            self.color[c] += self.transmittance * light.color[c];
        }
        self.transmittance *= light.transmittance;
    }

    /// Whether the transmittance has fallen below `threshold`, so that what
    /// lies further on can change the color by at most `threshold` times its
    /// brightness: the early-termination test.
    #[inline]
    #[must_use]
    pub fn is_opaque(&self, threshold: f32) -> bool {
        self.transmittance < threshold
    }

    /// The final color over a background: `color + T·background`.
    #[must_use]
    pub fn over(&self, background: [f32; 3]) -> [f32; 3] {
        std::array::from_fn(|c| self.color[c] + self.transmittance * background[c])
    }

    /// The accumulated result as one segment's light.
    #[must_use]
    pub fn as_light(&self) -> SegmentLight {
        SegmentLight {
            color: self.color,
            transmittance: self.transmittance,
        }
    }
}

/// Composite segment lights front to back (first = nearest the eye), stopping
/// early once the transmittance falls below `threshold` (pass 0 to never stop).
#[must_use]
pub fn composite_front_to_back<I>(lights: I, threshold: f32) -> SegmentLight
where
    I: IntoIterator<Item = SegmentLight>,
{
    let mut ray = RayAccumulator::new();
    for light in lights {
        ray.add(&light);
        if ray.is_opaque(threshold) {
            break;
        }
    }
    ray.as_light()
}
