//! The scalar the equations are written in ([`Real`]: `f64`, or a dual number for exact
//! derivatives), the conversion of the model's f64 constants into it, and the attitude
//! matrix of Euler parameters: the helpers every module of the equations shares, apart
//! from the equations themselves.

use nalgebra::{Matrix3, Quaternion, RealField, UnitQuaternion, Vector3};

/// The scalar the right-hand side is written in: `f64` for simulation, and a dual number
/// (`num_dual::Dual64`) for its exact derivatives (the Jacobians of `linear.rs`).  One
/// definition of the equations serves both; for `f64` the conversions of the constants
/// below compile to nothing.
pub trait Real: RealField + Copy {
    /// A constant of the model (f64) as this scalar.
    fn of(x: f64) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn of(x: f64) -> f64 {
        x
    }
}

impl Real for num_dual::Dual64 {
    #[inline(always)]
    fn of(x: f64) -> Self {
        num_dual::Dual64::from(x)
    }
}

/// A constant of the model (f64) as the scalar `T`.
#[inline(always)]
pub(crate) fn c<T: Real>(x: f64) -> T {
    T::of(x)
}

/// A constant 3-vector of the model as `T`.
#[inline(always)]
pub(crate) fn cv<T: Real>(v: &Vector3<f64>) -> Vector3<T> {
    Vector3::new(c(v.x), c(v.y), c(v.z))
}

/// Body→inertial rotation matrix A of Euler parameters (λ0, λ1, λ2, λ3) (normalised here).
///
/// nalgebra's rotation matrix of the unit quaternion λ0 + λ1 i + λ2 j + λ3 k.  We
/// normalise with Σ λ_i² summed in the order λ0, λ1, λ2, λ3 instead of calling
/// `UnitQuaternion::from_quaternion`, whose norm sums λ1, λ2, λ3, λ0 and so differs in the
/// last bit for about one state in seven: this keeps every trajectory bit-for-bit what it
/// was (and costs the same, 4 ns).
#[inline]
pub fn attitude_matrix<T: Real>(l: &[T]) -> Matrix3<T> {
    let norm = (l[0] * l[0] + l[1] * l[1] + l[2] * l[2] + l[3] * l[3]).sqrt();
    let unit = Quaternion::new(l[0] / norm, l[1] / norm, l[2] / norm, l[3] / norm);
    UnitQuaternion::new_unchecked(unit).to_rotation_matrix().into_inner()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn attitude_matrix_is_a_rotation_and_matches_the_axis_angle_form() {
        let angle: f64 = 0.7;
        let axis = Vector3::new(1.0, -2.0, 0.5).normalize();
        let l = [(angle / 2.0).cos(), axis.x * (angle / 2.0).sin(), axis.y * (angle / 2.0).sin(), axis.z * (angle / 2.0).sin()];
        let a = attitude_matrix(&l);
        let r = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
        assert!((a - r.into_inner()).norm() < 1e-14);
        // Not normalised: the same rotation, and nalgebra's own normalisation to round-off.
        let scaled = l.map(|v| 1.3 * v);
        assert!((attitude_matrix(&scaled) - a).norm() < 1e-15);
        let from_quaternion = UnitQuaternion::from_quaternion(Quaternion::new(scaled[0], scaled[1], scaled[2], scaled[3]));
        assert!((attitude_matrix(&scaled) - from_quaternion.to_rotation_matrix().into_inner()).norm() < 1e-15);
    }
}
