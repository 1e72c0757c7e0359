//! A perspective camera in VTK's terms (`vtkCamera`): position, focal
//! point, view-up and view angle (the vertical field of view in degrees).

use crate::Error;

/// 3-vector helpers in f64.
pub(crate) type V3 = [f64; 3];

#[inline]
pub(crate) fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
pub(crate) fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
pub(crate) fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
#[inline]
pub(crate) fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
#[inline]
pub(crate) fn scale(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

/// `v` divided by the power of two below its largest component (so that
/// component lies in [1, 2)), exactly; `v` itself if it is zero or not
/// finite. Its direction and the sign of its dot product with anything
/// are `v`'s, bit for bit wherever neither underflows or overflows.
pub(crate) fn pow2_normalized(v: V3) -> V3 {
    let m = v[0].abs().max(v[1].abs()).max(v[2].abs());
    if !(m > 0.0 && m.is_finite()) {
        return v;
    }
    let p = pow2_floor(m);
    if p >= f64::MIN_POSITIVE {
        // 1/p is a power of two too, so multiplying by it is dividing.
        let r = 1.0 / p;
        v.map(|x| x * r)
    } else {
        v.map(|x| x / p)
    }
}

/// The largest power of two at most `x`, for a positive finite `x` (normal
/// or subnormal). Dividing by it is exact, so geometry divided by it keeps
/// every bit while its size moves to [1, 2): the same signs, the same
/// comparisons and, multiplied back, the same lengths.
pub(crate) fn pow2_floor(x: f64) -> f64 {
    const EXPONENT: u64 = 0xFFF0_0000_0000_0000;
    if x >= f64::MIN_POSITIVE {
        f64::from_bits(x.to_bits() & EXPONENT)
    } else {
        // Subnormal: scale up by 2^64 (exact), take the power, scale back.
        let up = x * 18_446_744_073_709_551_616.0;
        f64::from_bits(up.to_bits() & EXPONENT) / 18_446_744_073_709_551_616.0
    }
}

/// A validated perspective camera with an orthonormal basis.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub position: V3,
    /// Unit vector from the eye toward the focal point.
    pub forward: V3,
    /// Unit vector to the image's right.
    pub right: V3,
    /// Unit vector to the image's top (view-up made orthogonal to forward).
    pub up: V3,
    /// Vertical field of view in degrees.
    pub view_angle: f64,
}

impl Camera {
    /// A camera as `vtkCamera` describes one. Errors if the position equals
    /// the focal point, view-up is parallel to the view direction, any
    /// number is not finite, or the angle is outside (0, 180).
    pub fn new(
        position: V3,
        focal_point: V3,
        view_up: V3,
        view_angle: f64,
    ) -> Result<Camera, Error> {
        let all = position.iter().chain(&focal_point).chain(&view_up);
        if all.clone().any(|v| !v.is_finite()) || !view_angle.is_finite() {
            return Err(Error::Camera("camera numbers must be finite".into()));
        }
        if !(view_angle > 0.0 && view_angle < 180.0) {
            return Err(Error::Camera(format!(
                "--view-angle {view_angle} must lie strictly between 0 and 180 degrees"
            )));
        }
        let dir = sub(focal_point, position);
        let dist = norm(dir);
        if dist == 0.0 || !dist.is_finite() {
            return Err(Error::Camera(
                "--camera-position and --focal-point must differ".into(),
            ));
        }
        let forward = scale(dir, 1.0 / dist);
        let r = cross(forward, view_up);
        let rn = norm(r);
        let un = norm(view_up);
        if un == 0.0 || rn <= 1e-9 * un {
            return Err(Error::Camera(
                "--view-up must not be zero or parallel to the view direction".into(),
            ));
        }
        let right = scale(r, 1.0 / rn);
        let up = cross(right, forward);
        Ok(Camera {
            position,
            forward,
            right,
            up,
            view_angle,
        })
    }

    /// tan(view_angle / 2).
    pub fn tan_half(&self) -> f64 {
        (self.view_angle.to_radians() * 0.5).tan()
    }

    /// Unit direction of the ray through pixel (i, j) of a w×h image, row 0
    /// at the top, through the pixel's center.
    pub fn ray_dir(&self, i: usize, j: usize, w: usize, h: usize) -> V3 {
        let th = self.tan_half();
        let aspect = w as f64 / h as f64;
        let x = (2.0 * (i as f64 + 0.5) / w as f64 - 1.0) * th * aspect;
        let y = (1.0 - 2.0 * (j as f64 + 0.5) / h as f64) * th;
        let d = [
            self.forward[0] + x * self.right[0] + y * self.up[0],
            self.forward[1] + x * self.right[1] + y * self.up[1],
            self.forward[2] + x * self.right[2] + y * self.up[2],
        ];
        scale(d, 1.0 / norm(d))
    }

    /// Project a world point to continuous pixel coordinates (x right, y
    /// down) and its depth along `forward`. Only meaningful for depth > 0.
    pub fn project(&self, p: V3, w: usize, h: usize) -> (f64, f64, f64) {
        let rel = sub(p, self.position);
        let z = dot(rel, self.forward);
        let th = self.tan_half();
        let aspect = w as f64 / h as f64;
        let x = dot(rel, self.right) / (z * th * aspect);
        let y = dot(rel, self.up) / (z * th);
        ((x + 1.0) * 0.5 * w as f64, (1.0 - y) * 0.5 * h as f64, z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow2_floor_is_the_power_of_two_below() {
        for (x, p) in [
            (1.0, 1.0),
            (1.999, 1.0),
            (2.0, 2.0),
            (0.75, 0.5),
            (3e38, 2f64.powi(127)),
            (f64::MAX, 2f64.powi(1023)),
            (f64::MIN_POSITIVE, f64::MIN_POSITIVE),
            (1.5e-310, f64::from_bits(1 << 44)), // 2^-1030, subnormal
            (5e-324, 5e-324),
        ] {
            assert_eq!(pow2_floor(x), p, "{x:e}");
            assert!((1.0..2.0).contains(&(x / p)), "{x:e}");
        }
    }

    #[test]
    fn projection_inverts_ray_dir() {
        let c = Camera::new([1.0, 2.0, 5.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 30.0).unwrap();
        let d = c.ray_dir(10, 20, 64, 48);
        let p = [
            c.position[0] + 3.0 * d[0],
            c.position[1] + 3.0 * d[1],
            c.position[2] + 3.0 * d[2],
        ];
        let (x, y, z) = c.project(p, 64, 48);
        assert!((x - 10.5).abs() < 1e-9 && (y - 20.5).abs() < 1e-9 && z > 0.0);
    }

    #[test]
    fn rejects_degenerate() {
        assert!(Camera::new([0.0; 3], [0.0; 3], [0.0, 1.0, 0.0], 30.0).is_err());
        assert!(Camera::new([0.0, 0.0, 1.0], [0.0; 3], [0.0, 0.0, 1.0], 30.0).is_err());
        assert!(Camera::new([0.0, 0.0, 1.0], [0.0; 3], [0.0, 1.0, 0.0], 180.0).is_err());
        assert!(Camera::new([f64::NAN, 0.0, 1.0], [0.0; 3], [0.0, 1.0, 0.0], 30.0).is_err());
    }
}
