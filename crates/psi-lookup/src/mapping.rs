//! The axis mapping: optical depth x = τD ∈ [0, ∞] ↦ table coordinate γ ∈ [0, 1].
//!
//! This file is the one definition of the mapping. The baker places its grid
//! nodes with [`AxisMapping::depth_at`], the lookup finds its cell with
//! [`AxisMapping::gamma`] / [`AxisMapping::gamma_f32`], and both file formats
//! store the parameters defined here.
//!
//! # The `power` family
//!
//! ```text
//! γ(x) = 1 − (1 + x/S)^(−P),      0 < P ≤ 1,  S > 0
//! x(γ) = S·((1 − γ)^(−1/P) − 1)
//! ```
//!
//! `power:1` is Moreland's γ = x/(1 + x) (dissertation §4.3, the mapping VTK's
//! `vtkUnstructuredGridPartialPreIntegration` uses). Nodes sit at
//! γ_i = i/(n − 1), both ends included; the γ = 1 node is x = ∞, where Ψ = 0.
//!
//! Why P < 1: as τ_bD → ∞, Ψ ≈ √(π/(2τ_bD)), and as τ_fD → ∞, Ψ ≈ 1/(τ_fD).
//! In γ this is Ψ ∝ (1 − γ)^(1/(2P)) and (1 − γ)^(1/P): with P = 1 the back axis
//! has a square-root singularity at γ = 1 that no bilinear table resolves.
//! P = ¼ on the back axis and P = ½ on the front axis make both ends behave
//! like (1 − γ)², which bilinear interpolation follows closely. The scale S
//! moves nodes towards (S < 1) or away from (S > 1) the origin. The study that
//! chose the default is in `docs/accuracy.md`.
//!
//! # Text form
//!
//! `power:P` (scale 1) or `power:P,scale=S`, e.g. `power:0.25` or
//! `power:0.5,scale=2`. This is the form used by the CLI, the EXR header
//! attributes and the manifest.

use std::fmt;
use std::str::FromStr;

/// Why a mapping could not be parsed or accepted.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MappingError {
    /// The family name before the first `:` is not one we know.
    #[error("unknown mapping family \"{}\" (expected `power:P` or `power:P,scale=S`)", crate::error::excerpt(.0))]
    UnknownFamily(String),
    /// The text does not follow `power:P[,scale=S]`.
    #[error("malformed mapping \"{}\" (expected `power:P` or `power:P,scale=S`)", crate::error::excerpt(.0))]
    Malformed(String),
    /// The exponent must satisfy 0 < P ≤ 1.
    #[error("mapping power {0} is outside (0, 1]")]
    BadPower(f64),
    /// The scale must be finite and positive, within
    /// [`MIN_SCALE`](AxisMapping::MIN_SCALE)..=[`MAX_SCALE`](AxisMapping::MAX_SCALE).
    #[error("mapping scale {0} is not a finite positive number in [1e-30, 1e30]")]
    BadScale(f64),
    /// A binary file named a family code we do not know.
    #[error("unknown mapping family code {0}")]
    UnknownCode(u32),
}

/// How [`AxisMapping::gamma_f32`] evaluates `(1 + x/S)^(−P)`; the SIMD kernels
/// specialise on this.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PowerKind {
    /// P = 1: one division.
    One,
    /// P = ½: one reciprocal square root.
    Half,
    /// P = ¼: a square root and a reciprocal square root.
    Quarter,
    /// Any other P: `powf`.
    General,
}

/// One axis of a Ψ table: the `power` family `γ = 1 − (1 + x/S)^(−P)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AxisMapping {
    power: f64,
    scale: f64,
}

/// Family code of the `power` mapping in binary headers (`.psit`).
pub const FAMILY_POWER: u32 = 1;

impl AxisMapping {
    /// Moreland's γ = x/(1 + x), `power:1`, the axis VTK uses.
    pub const MORELAND: AxisMapping = AxisMapping {
        power: 1.0,
        scale: 1.0,
    };

    /// Smallest scale S accepted. The lookup works with 1/S in f32; a scale
    /// outside [`MIN_SCALE`](Self::MIN_SCALE)..=[`MAX_SCALE`](Self::MAX_SCALE)
    /// made 1/S infinite or zero there, and Ψ(0, ·) or Ψ(∞, ·) NaN (caught
    /// by the checks of the table fuzz targets).
    pub const MIN_SCALE: f64 = 1e-30;
    /// Largest scale S accepted (see [`MIN_SCALE`](Self::MIN_SCALE)).
    pub const MAX_SCALE: f64 = 1e30;

    /// A `power` mapping, validated: 0 < P ≤ 1 and
    /// [`MIN_SCALE`](Self::MIN_SCALE) ≤ S ≤ [`MAX_SCALE`](Self::MAX_SCALE).
    pub fn power(power: f64, scale: f64) -> Result<Self, MappingError> {
        if !(power > 0.0 && power <= 1.0) {
            return Err(MappingError::BadPower(power));
        }
        if !(Self::MIN_SCALE..=Self::MAX_SCALE).contains(&scale) {
            return Err(MappingError::BadScale(scale));
        }
        Ok(AxisMapping { power, scale })
    }

    /// Rebuild a mapping from the numbers a binary header stores.
    pub fn from_code(code: u32, power: f64, scale: f64) -> Result<Self, MappingError> {
        match code {
            FAMILY_POWER => Self::power(power, scale),
            other => Err(MappingError::UnknownCode(other)),
        }
    }

    /// The family code stored in binary headers.
    #[must_use]
    pub fn family_code(&self) -> u32 {
        FAMILY_POWER
    }

    /// The exponent P.
    #[must_use]
    pub fn exponent(&self) -> f64 {
        self.power
    }

    /// The scale S.
    #[must_use]
    pub fn scale(&self) -> f64 {
        self.scale
    }

    pub(crate) fn kind(&self) -> PowerKind {
        if self.power == 1.0 {
            PowerKind::One
        } else if self.power == 0.5 {
            PowerKind::Half
        } else if self.power == 0.25 {
            PowerKind::Quarter
        } else {
            PowerKind::General
        }
    }

    /// γ(x) in f64, accurate to a few ulp for every x ≥ 0 (computed as
    /// −expm1(−P·ln1p(x/S)) so that small x keep their relative precision).
    /// Negative x and −0 count as 0, +∞ gives 1, NaN gives NaN.
    #[must_use]
    pub fn gamma(&self, x: f64) -> f64 {
        if x.is_nan() {
            return f64::NAN;
        }
        if x <= 0.0 {
            return 0.0;
        }
        if x == f64::INFINITY {
            return 1.0;
        }
        -(-self.power * (x / self.scale).ln_1p()).exp_m1()
    }

    /// The inverse x(γ) = S·((1 − γ)^(−1/P) − 1); γ ≥ 1 gives +∞, γ ≤ 0 gives 0.
    #[must_use]
    pub fn depth_at(&self, gamma: f64) -> f64 {
        if gamma.is_nan() {
            return f64::NAN;
        }
        if gamma <= 0.0 {
            return 0.0;
        }
        if gamma >= 1.0 {
            return f64::INFINITY;
        }
        self.scale * ((-(-gamma).ln_1p() / self.power).exp_m1())
    }

    /// The depth of node `i` of `n` (γ_i = i/(n − 1)); node n − 1 is +∞.
    #[must_use]
    pub fn node_depth(&self, i: usize, n: usize) -> f64 {
        if i + 1 >= n {
            return f64::INFINITY;
        }
        self.depth_at(i as f64 / (n - 1) as f64)
    }

    /// γ(x) in f32, the form the lookup uses. The input must already be
    /// sanitised (x ≥ 0 or +∞, not NaN); the result is in [0, 1].
    #[inline]
    #[must_use]
    pub fn gamma_f32(&self, x: f32) -> f32 {
        let z = 1.0 + x * (1.0 / self.scale as f32);
        let r = match self.kind() {
            PowerKind::One => 1.0 / z,
            PowerKind::Half => 1.0 / z.sqrt(),
            PowerKind::Quarter => 1.0 / z.sqrt().sqrt(),
            PowerKind::General => z.powf(-(self.power as f32)),
        };
        1.0 - r
    }
}

impl fmt::Display for AxisMapping {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.scale == 1.0 {
            write!(f, "power:{}", self.power)
        } else {
            write!(f, "power:{},scale={}", self.power, self.scale)
        }
    }
}

impl FromStr for AxisMapping {
    type Err = MappingError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let text = s.trim();
        let (family, rest) = text
            .split_once(':')
            .ok_or_else(|| MappingError::Malformed(s.to_owned()))?;
        if family != "power" {
            return Err(MappingError::UnknownFamily(family.to_owned()));
        }
        let (power, scale) = match rest.split_once(',') {
            None => (rest, None),
            Some((p, opt)) => {
                let v = opt
                    .strip_prefix("scale=")
                    .ok_or_else(|| MappingError::Malformed(s.to_owned()))?;
                (p, Some(v))
            }
        };
        let number = |t: &str| -> Result<f64, MappingError> {
            t.trim()
                .parse::<f64>()
                .map_err(|_| MappingError::Malformed(s.to_owned()))
        };
        let power = number(power)?;
        let scale = scale.map(number).transpose()?.unwrap_or(1.0);
        AxisMapping::power(power, scale)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_print_round_trip() {
        for text in ["power:0.25", "power:1", "power:0.5,scale=2", "power:0.4"] {
            let m: AxisMapping = text.parse().unwrap();
            assert_eq!(m.to_string(), text);
        }
    }

    #[test]
    fn parse_rejects_bad_text() {
        for text in [
            "",
            "power",
            "power:",
            "power:0",
            "power:-1",
            "power:1.5",
            "power:nan",
            "power:inf",
            "gamma:1",
            "power:0.5,scale=0",
            "power:0.5,scale=-1",
            "power:0.5,s=1",
            "power:0.5,scale=inf",
            // Caught by the fuzz checks: 1/S is ∞ or 0 in f32, and Ψ was NaN.
            "power:0.5,scale=1e-300",
            "power:0.5,scale=1e300",
            "power:0.3,scale=1e-40",
        ] {
            assert!(text.parse::<AxisMapping>().is_err(), "{text:?} parsed");
        }
        assert!(matches!(
            "linear:1".parse::<AxisMapping>(),
            Err(MappingError::UnknownFamily(_))
        ));
    }

    #[test]
    fn moreland_is_x_over_one_plus_x() {
        let m = AxisMapping::MORELAND;
        for x in [0.0, 1e-9, 0.5, 1.0, 3.0, 1e6] {
            assert!((m.gamma(x) - x / (1.0 + x)).abs() < 1e-15);
        }
    }

    #[test]
    fn inverse_round_trips_and_ends_are_exact() {
        for text in ["power:0.25", "power:0.5,scale=3", "power:1", "power:0.37"] {
            let m: AxisMapping = text.parse().unwrap();
            assert_eq!(m.gamma(0.0), 0.0);
            assert_eq!(m.gamma(f64::INFINITY), 1.0);
            assert_eq!(m.depth_at(0.0), 0.0);
            assert_eq!(m.depth_at(1.0), f64::INFINITY);
            assert_eq!(m.node_depth(10, 11), f64::INFINITY);
            for i in 1..100 {
                let g = i as f64 / 100.0;
                let back = m.gamma(m.depth_at(g));
                assert!((back - g).abs() < 1e-14, "{text} γ={g} → {back}");
            }
        }
    }

    #[test]
    fn f32_gamma_matches_f64() {
        for text in ["power:0.25", "power:0.5", "power:1", "power:0.4,scale=0.5"] {
            let m: AxisMapping = text.parse().unwrap();
            for e in -30..=38 {
                let x = 10f32.powi(e);
                let err = (m.gamma_f32(x) as f64 - m.gamma(x as f64)).abs();
                assert!(err < 4e-7, "{text} x={x} err={err}");
            }
            assert_eq!(m.gamma_f32(f32::INFINITY), 1.0);
            assert_eq!(m.gamma_f32(0.0), 0.0);
        }
    }
}
