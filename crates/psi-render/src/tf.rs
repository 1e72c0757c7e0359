//! Transfer functions: scalar → (color C, attenuation τ per unit length),
//! piecewise linear between control points and clamped outside them (as
//! VTK's `vtkColorTransferFunction`/`vtkPiecewiseFunction` clamp).
//!
//! File format (JSON):
//!
//! ```json
//! {"points": [{"scalar": 0.0, "color": [0, 0, 0], "attenuation": 0.0},
//!             {"scalar": 1.0, "color": [1, 0.5, 0], "attenuation": 8.0}]}
//! ```

use crate::Error;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Most control points a transfer function may have.
pub const MAX_POINTS: usize = 4096;
/// Largest transfer-function file read (bytes).
pub const MAX_FILE_BYTES: u64 = 16 << 20;

/// One control point.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlPoint {
    /// Scalar value at which this point sits.
    pub scalar: f64,
    /// Linear RGB emission color.
    pub color: [f64; 3],
    /// τ: attenuation per unit length in mesh coordinates.
    pub attenuation: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TfFile {
    points: Vec<ControlPoint>,
}

/// A validated transfer function (scalars strictly increasing, all values
/// finite, attenuation and colors non-negative).
#[derive(Debug, Clone)]
pub struct TransferFunction {
    /// Control-point scalars, strictly increasing.
    pub(crate) x: Vec<f32>,
    /// Per control point: τ, r, g, b.
    pub(crate) v: Vec<[f32; 4]>,
    /// Per interval k (between `x[k]` and `x[k+1]`): slope of τ, r, g, b per unit scalar.
    pub(crate) slope: Vec<[f32; 4]>,
    points: Vec<ControlPoint>,
}

impl TransferFunction {
    /// Read and validate a transfer-function JSON file.
    pub fn load(path: &Path) -> Result<TransferFunction, Error> {
        let bad = |message: String| Error::TransferFunction {
            path: path.to_path_buf(),
            message,
        };
        let meta = std::fs::metadata(path).map_err(|e| Error::io(path, e))?;
        if meta.len() > MAX_FILE_BYTES {
            return Err(bad(format!(
                "file is {} bytes, more than the {MAX_FILE_BYTES} accepted",
                meta.len()
            )));
        }
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text).map_err(|e| match e {
            Error::TransferFunction { message, .. } => bad(message),
            other => other,
        })
    }

    /// Parse and validate JSON text.
    pub fn parse(text: &str) -> Result<TransferFunction, Error> {
        let file: TfFile = serde_json::from_str(text).map_err(|e| tf_error(e.to_string()))?;
        Self::new(file.points)
    }

    /// Validate control points.
    pub fn new(points: Vec<ControlPoint>) -> Result<TransferFunction, Error> {
        if points.is_empty() {
            return Err(tf_error(
                "\"points\" is empty; give at least one control point".into(),
            ));
        }
        if points.len() > MAX_POINTS {
            return Err(tf_error(format!(
                "{} control points, more than the {MAX_POINTS} accepted",
                points.len()
            )));
        }
        for (i, p) in points.iter().enumerate() {
            if !p.scalar.is_finite() || p.scalar.abs() > 1e30 {
                return Err(tf_error(format!(
                    "point {i}: scalar {} is not a finite number",
                    p.scalar
                )));
            }
            if !p.attenuation.is_finite() || p.attenuation < 0.0 || p.attenuation > 1e30 {
                return Err(tf_error(format!(
                    "point {i}: attenuation {} must be finite and non-negative",
                    p.attenuation
                )));
            }
            if p.color
                .iter()
                .any(|c| !c.is_finite() || *c < 0.0 || *c > 1e30)
            {
                return Err(tf_error(format!(
                    "point {i}: color {:?} must be finite and non-negative",
                    p.color
                )));
            }
            if i > 0 && (p.scalar as f32) <= (points[i - 1].scalar as f32) {
                return Err(tf_error(format!(
                    "point {i}: scalar {} is not greater than the previous point's {} as \
                     f32 numbers, in which they are evaluated; control points must be sorted \
                     by strictly increasing scalar",
                    p.scalar,
                    points[i - 1].scalar
                )));
            }
        }
        let x: Vec<f32> = points.iter().map(|p| p.scalar as f32).collect();
        let v: Vec<[f32; 4]> = points
            .iter()
            .map(|p| {
                [
                    p.attenuation as f32,
                    p.color[0] as f32,
                    p.color[1] as f32,
                    p.color[2] as f32,
                ]
            })
            .collect();
        let slope = (0..x.len().saturating_sub(1))
            .map(|k| {
                let dx = x[k + 1] - x[k];
                let mut s = [0.0f32; 4];
                for c in 0..4 {
                    s[c] = (v[k + 1][c] - v[k][c]) / dx;
                }
                s
            })
            .collect::<Vec<[f32; 4]>>();
        // Two control points closer than a value change allows in f32 (e.g.
        // scalars 0 and 1e-40): the slope overflows to ∞ and ∞·0 = NaN would
        // reach the image. Refuse them instead.
        if let Some(k) = slope.iter().position(|s| s.iter().any(|v| !v.is_finite())) {
            return Err(tf_error(format!(
                "points {k} and {}: scalars {} and {} are too close together for the change                  in color or attenuation between them (the slope overflows)",
                k + 1,
                points[k].scalar,
                points[k + 1].scalar
            )));
        }
        Ok(TransferFunction {
            x,
            v,
            slope,
            points,
        })
    }

    /// The control points as given.
    pub fn points(&self) -> &[ControlPoint] {
        &self.points
    }

    /// Index k of the interval holding `s`: 0 ≤ k ≤ n−1 where `s < x[0]`
    /// gives 0 and `x[k] ≤ s < x[k+1]` gives k+1... see [`Self::eval`].
    /// Returns the number of control points ≤ s (0..=n).
    #[inline]
    pub(crate) fn rank(&self, s: f32) -> usize {
        // Few points: linear scan is fastest; binary search for long tables.
        if self.x.len() <= 16 {
            self.x.iter().take_while(|&&x| x <= s).count()
        } else {
            self.x.partition_point(|&x| x <= s)
        }
    }

    /// (τ, r, g, b) at scalar `s` whose rank is `rank`.
    #[inline]
    pub(crate) fn eval_ranked(&self, s: f32, rank: usize) -> [f32; 4] {
        let n = self.x.len();
        if rank == 0 {
            self.v[0]
        } else if rank >= n {
            self.v[n - 1]
        } else {
            let k = rank - 1;
            let d = s - self.x[k];
            let (v, sl) = (self.v[k], self.slope[k]);
            [
                v[0] + sl[0] * d,
                v[1] + sl[1] * d,
                v[2] + sl[2] * d,
                v[3] + sl[3] * d,
            ]
        }
    }

    /// (τ, r, g, b) at scalar `s`.
    #[inline]
    pub fn eval(&self, s: f32) -> [f32; 4] {
        self.eval_ranked(s, self.rank(s))
    }

    /// Control-point scalars.
    pub fn scalars(&self) -> &[f32] {
        &self.x
    }

    /// This function as the renderers evaluate it, in f32: its scalars
    /// measured from its first control point's and its attenuation in
    /// units of the power of two below its largest (exact), with that
    /// origin and unit; or itself, 0 and 1 where the shifted and scaled
    /// points would not validate (two of them one f32 apart about zero, two
    /// apart beyond it, or a slope past f32). From this origin a scalar
    /// field 1e6 + [0, 1] keeps its detail, where from 0 it came in f32
    /// steps of 1/16 (17/255 off); in this unit an attenuation of 2.3e-38
    /// over scalars 0 to 2.1e9 keeps its slope, which was 1e-47 and
    /// underflowed to 0 (the cube 1e38 across rendered 0.25 off; both
    /// session 29). τ times a length is the same product either way.
    pub(crate) fn for_rendering(&self) -> Rendered<'_> {
        let origin = self.points[0].scalar;
        let most = self.points.iter().fold(0.0f64, |m, p| m.max(p.attenuation));
        let unit = if most > 0.0 {
            crate::camera::pow2_floor(most)
        } else {
            1.0
        };
        let unchanged = Rendered {
            tf: std::borrow::Cow::Borrowed(self),
            scalar_origin: 0.0,
            attenuation_unit: 1.0,
        };
        if origin == 0.0 && unit == 1.0 {
            return unchanged;
        }
        let moved = self.points.iter().map(|p| ControlPoint {
            scalar: p.scalar - origin,
            attenuation: p.attenuation / unit,
            ..*p
        });
        match TransferFunction::new(moved.collect()) {
            Ok(tf) => Rendered {
                tf: std::borrow::Cow::Owned(tf),
                scalar_origin: origin,
                attenuation_unit: unit,
            },
            Err(_) => unchanged,
        }
    }
}

/// A transfer function as the renderers evaluate it
/// ([`TransferFunction::for_rendering`]): at scalar `s` it gives what `tf`
/// gives at `s − scalar_origin`, its attenuation times `attenuation_unit`.
#[derive(Debug)]
pub(crate) struct Rendered<'a> {
    pub tf: std::borrow::Cow<'a, TransferFunction>,
    pub scalar_origin: f64,
    pub attenuation_unit: f64,
}

fn tf_error(message: String) -> Error {
    Error::TransferFunction {
        path: PathBuf::from("<transfer function>"),
        // (serde_json's errors quote the file: a fuzzed key `attla\r`.)
        message: crate::error::one_line(message),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_are_read_correctly_rounded() {
        // serde_json's default float parser reads about one 15–19-digit
        // decimal in five one unit in the last place off (of 10⁶ random
        // ones, 219,377; 130.65331632653061 read as 130.6533163265306);
        // with `float_roundtrip` it reads each as Rust's `parse` does.
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state
        };
        let mut texts = vec!["130.65331632653061".to_string()];
        for _ in 0..2000 {
            let digits = 15 + (next() % 5) as usize;
            let mut t = String::new();
            for k in 0..digits {
                t.push(char::from(b'0' + (next() % 10) as u8));
                if k == 0 {
                    t.push('.');
                }
            }
            texts.push(format!("{t}e{}", (next() % 20) as i64 - 10));
        }
        for chunk in texts.chunks(500) {
            let points: Vec<String> = chunk
                .iter()
                .map(|t| format!(r#"{{"scalar": 0, "color": [0,0,0], "attenuation": {t}}}"#))
                .collect();
            let file: TfFile =
                serde_json::from_str(&format!(r#"{{"points": [{}]}}"#, points.join(","))).unwrap();
            for (p, t) in file.points.iter().zip(chunk) {
                assert_eq!(p.attenuation, t.parse::<f64>().unwrap(), "{t}");
            }
        }
    }

    #[test]
    fn parses_and_interpolates() {
        let tf = TransferFunction::parse(
            r#"{"points": [{"scalar": 0, "color": [0,0,0], "attenuation": 0},
                           {"scalar": 2, "color": [1,0.5,0], "attenuation": 4}]}"#,
        )
        .unwrap();
        assert_eq!(tf.eval(1.0), [2.0, 0.5, 0.25, 0.0]);
        assert_eq!(tf.eval(-5.0), [0.0; 4]);
        assert_eq!(tf.eval(7.0), [4.0, 1.0, 0.5, 0.0]);
    }

    #[test]
    fn rejects_bad_input() {
        for bad in [
            r#"{"points": []}"#,
            r#"{"points": [{"scalar": 1, "color": [0,0,0], "attenuation": -1}]}"#,
            r#"{"points": [{"scalar": 1, "color": [0,0], "attenuation": 1}]}"#,
            r#"{"points": [{"scalar": 1, "color": [0,0,0], "attenuation": 1},
                           {"scalar": 0, "color": [0,0,0], "attenuation": 1}]}"#,
            r#"{"points": [{"scalar": 1, "color": [0,0,0], "attenuaton": 1}]}"#,
            r#"{"points": [{"scalar": 1e999, "color": [0,0,0], "attenuation": 1}]}"#,
            // Found by fuzzing: the slope between these overflows f32, and
            // eval(0) was NaN.
            r#"{"points": [{"scalar": 0, "color": [0,0,0], "attenuation": 0},
                           {"scalar": 1e-40, "color": [1,1,1], "attenuation": 1}]}"#,
            "not json",
        ] {
            assert!(TransferFunction::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn control_points_are_limited() {
        let json = |n: usize| {
            let points: Vec<String> = (0..n)
                .map(|i| format!(r#"{{"scalar": {i}, "color": [0,0,0], "attenuation": 1}}"#))
                .collect();
            format!(r#"{{"points": [{}]}}"#, points.join(","))
        };
        assert!(TransferFunction::parse(&json(MAX_POINTS)).is_ok());
        let err = TransferFunction::parse(&json(MAX_POINTS + 1)).unwrap_err();
        assert!(err.to_string().contains("4097 control points"), "{err}");
    }
}
