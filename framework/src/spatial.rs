//! Rigid-body spatial algebra: transforms, motions, forces and inertias.
//!
//! Spatial vectors are ordered linear part first, then angular part. A `Transform` `X_a_b`
//! is the pose of frame `b` expressed in frame `a`: it maps coordinates in `b` to `a`
//! (`p_a = R p_b + t`), and [`Transform::act_motion`] carries a motion expressed in `b` to `a`.

use nalgebra::{Matrix3, Matrix6, UnitQuaternion, Vector3, Vector6};
use std::ops::{Add, AddAssign, Mul, Neg, Sub};

/// The skew-symmetric matrix `[v]×` such that `[v]× w = v × w`.
#[inline]
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation matrix from URDF roll-pitch-yaw (`R = Rz(yaw) Ry(pitch) Rx(roll)`).
pub fn rpy_to_matrix(roll: f64, pitch: f64, yaw: f64) -> Matrix3<f64> {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    Matrix3::new(
        cy * cp,
        cy * sp * sr - sy * cr,
        cy * sp * cr + sy * sr,
        sy * cp,
        sy * sp * sr + cy * cr,
        sy * sp * cr - cy * sr,
        -sp,
        cp * sr,
        cp * cr,
    )
}

/// Rotation of angle `q` about the unit axis `axis` (Rodrigues' formula).
#[inline]
pub fn axis_angle(axis: &Vector3<f64>, q: f64) -> Matrix3<f64> {
    let (s, c) = q.sin_cos();
    let k = skew(axis);
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}

/// The rotation vector θu of a rotation matrix (the SO(3) logarithm, θ ∈ [0, π]), accurate
/// at 0 and at π; the inverse of [`axis_angle`].
pub fn rotation_log(r: &Matrix3<f64>) -> Vector3<f64> {
    // The skew part is sin θ · u, the trace gives cos θ: atan2 of the two keeps full
    // precision for small angles, where acos of the trace would lose half the digits.
    let s = Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let sin = s.norm();
    let cos = ((r.trace() - 1.0) * 0.5).clamp(-1.0, 1.0);
    let theta = sin.atan2(cos);
    if theta < 1e-9 {
        // θ/sin θ = 1 + θ²/6 + …: the correction is below rounding here.
        return s;
    }
    if cos > -0.5 {
        return s * (theta / sin);
    }
    // Near π sin θ vanishes and the skew part loses the axis; read it from the symmetric
    // part instead: (R + Rᵀ)/2 − cos θ I = (1 − cos θ) u uᵀ.
    let m = (r + r.transpose()) * 0.5 - Matrix3::identity() * cos;
    let k = (0..3)
        .max_by(|&a, &b| m[(a, a)].total_cmp(&m[(b, b)]))
        .unwrap_or(0);
    let mut u: Vector3<f64> = m.column(k).into_owned();
    u /= u.norm().max(f64::MIN_POSITIVE);
    // The sign of u is the sign of the (small but reliable) skew part.
    if u.dot(&s) < 0.0 {
        u = -u;
    }
    u * theta
}

/// A rigid transform: the pose of a child frame in a parent frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// Orientation of the child frame in the parent frame.
    pub rotation: Matrix3<f64>,
    /// Position of the child origin in the parent frame.
    pub translation: Vector3<f64>,
}

impl Default for Transform {
    fn default() -> Self {
        Self::identity()
    }
}

impl Transform {
    /// The identity transform.
    #[inline]
    pub fn identity() -> Self {
        Self {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// A transform from a rotation and a translation.
    #[inline]
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// A pure translation.
    #[inline]
    pub fn from_translation(translation: Vector3<f64>) -> Self {
        Self::new(Matrix3::identity(), translation)
    }

    /// A transform from URDF `xyz` and `rpy`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Self {
        Self::new(
            rpy_to_matrix(rpy[0], rpy[1], rpy[2]),
            Vector3::new(xyz[0], xyz[1], xyz[2]),
        )
    }

    /// A transform from a unit quaternion and a translation.
    pub fn from_quaternion(q: &UnitQuaternion<f64>, translation: Vector3<f64>) -> Self {
        Self::new(*q.to_rotation_matrix().matrix(), translation)
    }

    /// The inverse transform (pose of the parent in the child).
    #[inline]
    pub fn inverse(&self) -> Self {
        let rt = self.rotation.transpose();
        Self::new(rt, -(rt * self.translation))
    }

    /// Composition `self * other` (pose of `other`'s child in `self`'s parent).
    #[inline]
    pub fn compose(&self, other: &Transform) -> Transform {
        Transform::new(
            self.rotation * other.rotation,
            self.rotation * other.translation + self.translation,
        )
    }

    /// Maps a point from child to parent coordinates.
    #[inline]
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }

    /// Maps a point from parent to child coordinates.
    #[inline]
    pub fn inverse_transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation.tr_mul(&(p - self.translation))
    }

    /// Carries a motion expressed in the child frame to the parent frame.
    #[inline]
    pub fn act_motion(&self, m: &Motion) -> Motion {
        let w = self.rotation * m.angular;
        let v = self.rotation * m.linear + self.translation.cross(&w);
        Motion::new(v, w)
    }

    /// Carries a motion expressed in the parent frame to the child frame.
    #[inline]
    pub fn inv_act_motion(&self, m: &Motion) -> Motion {
        let w = self.rotation.tr_mul(&m.angular);
        let v = self
            .rotation
            .tr_mul(&(m.linear - self.translation.cross(&m.angular)));
        Motion::new(v, w)
    }

    /// Carries a force expressed in the child frame to the parent frame.
    #[inline]
    pub fn act_force(&self, f: &Force) -> Force {
        let lin = self.rotation * f.linear;
        let ang = self.rotation * f.angular + self.translation.cross(&lin);
        Force::new(lin, ang)
    }

    /// Carries a force expressed in the parent frame to the child frame.
    #[inline]
    pub fn inv_act_force(&self, f: &Force) -> Force {
        let lin = self.rotation.tr_mul(&f.linear);
        let ang = self
            .rotation
            .tr_mul(&(f.angular - self.translation.cross(&f.linear)));
        Force::new(lin, ang)
    }

    /// Carries a spatial inertia expressed in the child frame to the parent frame.
    #[inline]
    pub fn act_inertia(&self, y: &SpatialInertia) -> SpatialInertia {
        SpatialInertia {
            mass: y.mass,
            com: self.transform_point(&y.com),
            inertia_com: self.rotation * y.inertia_com * self.rotation.transpose(),
        }
    }

    /// The 6×6 matrix acting on motion vectors `[v; ω]` (child → parent).
    pub fn motion_matrix(&self) -> Matrix6<f64> {
        let mut x = Matrix6::zeros();
        let r = self.rotation;
        let pr = skew(&self.translation) * r;
        x.fixed_view_mut::<3, 3>(0, 0).copy_from(&r);
        x.fixed_view_mut::<3, 3>(0, 3).copy_from(&pr);
        x.fixed_view_mut::<3, 3>(3, 3).copy_from(&r);
        x
    }
}

impl Mul for Transform {
    type Output = Transform;
    #[inline]
    fn mul(self, rhs: Transform) -> Transform {
        self.compose(&rhs)
    }
}

impl Mul<&Transform> for &Transform {
    type Output = Transform;
    #[inline]
    fn mul(self, rhs: &Transform) -> Transform {
        self.compose(rhs)
    }
}

/// A spatial motion (twist or spatial acceleration): `[linear; angular]`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Motion {
    /// Linear part: velocity of the point at the frame origin (for a twist).
    pub linear: Vector3<f64>,
    /// Angular part.
    pub angular: Vector3<f64>,
}

impl Motion {
    /// A motion from its two parts.
    #[inline]
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// The zero motion.
    #[inline]
    pub fn zero() -> Self {
        Self::new(Vector3::zeros(), Vector3::zeros())
    }

    /// As a 6-vector `[linear; angular]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    /// From a 6-vector `[linear; angular]`.
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self::new(
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        )
    }

    /// Spatial cross product on motions: `self ×ₘ m`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion::new(
            self.angular.cross(&m.linear) + self.linear.cross(&m.angular),
            self.angular.cross(&m.angular),
        )
    }

    /// Spatial cross product on forces: `self ×* f`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force::new(
            self.angular.cross(&f.linear),
            self.angular.cross(&f.angular) + self.linear.cross(&f.linear),
        )
    }

    /// The power `self · f` of a force along this motion.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.linear.dot(&f.linear) + self.angular.dot(&f.angular)
    }

    /// Scales both parts.
    #[inline]
    pub fn scale(&self, s: f64) -> Motion {
        Motion::new(self.linear * s, self.angular * s)
    }
}

impl Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, o: Motion) -> Motion {
        Motion::new(self.linear + o.linear, self.angular + o.angular)
    }
}

impl Sub for Motion {
    type Output = Motion;
    #[inline]
    fn sub(self, o: Motion) -> Motion {
        Motion::new(self.linear - o.linear, self.angular - o.angular)
    }
}

impl AddAssign for Motion {
    #[inline]
    fn add_assign(&mut self, o: Motion) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}

impl Neg for Motion {
    type Output = Motion;
    #[inline]
    fn neg(self) -> Motion {
        Motion::new(-self.linear, -self.angular)
    }
}

/// A spatial force (wrench): `[force; torque about the frame origin]`.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Force {
    /// The force.
    pub linear: Vector3<f64>,
    /// The torque about the frame origin.
    pub angular: Vector3<f64>,
}

impl Force {
    /// A force from its two parts.
    #[inline]
    pub fn new(linear: Vector3<f64>, angular: Vector3<f64>) -> Self {
        Self { linear, angular }
    }

    /// The zero force.
    #[inline]
    pub fn zero() -> Self {
        Self::new(Vector3::zeros(), Vector3::zeros())
    }

    /// As a 6-vector `[force; torque]`.
    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.linear.x,
            self.linear.y,
            self.linear.z,
            self.angular.x,
            self.angular.y,
            self.angular.z,
        )
    }

    /// From a 6-vector `[force; torque]`.
    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Self {
        Self::new(
            Vector3::new(v[0], v[1], v[2]),
            Vector3::new(v[3], v[4], v[5]),
        )
    }

    /// Scales both parts.
    #[inline]
    pub fn scale(&self, s: f64) -> Force {
        Force::new(self.linear * s, self.angular * s)
    }
}

impl Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, o: Force) -> Force {
        Force::new(self.linear + o.linear, self.angular + o.angular)
    }
}

impl Sub for Force {
    type Output = Force;
    #[inline]
    fn sub(self, o: Force) -> Force {
        Force::new(self.linear - o.linear, self.angular - o.angular)
    }
}

impl AddAssign for Force {
    #[inline]
    fn add_assign(&mut self, o: Force) {
        self.linear += o.linear;
        self.angular += o.angular;
    }
}

/// The spatial inertia of a rigid body: mass, centre of mass and rotational inertia about it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpatialInertia {
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the body frame (m).
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, in body axes (kg·m²).
    pub inertia_com: Matrix3<f64>,
}

impl Default for SpatialInertia {
    fn default() -> Self {
        Self::zero()
    }
}

impl SpatialInertia {
    /// A massless inertia.
    #[inline]
    pub fn zero() -> Self {
        Self {
            mass: 0.0,
            com: Vector3::zeros(),
            inertia_com: Matrix3::zeros(),
        }
    }

    /// An inertia from mass, centre of mass and rotational inertia about the centre of mass.
    #[inline]
    pub fn new(mass: f64, com: Vector3<f64>, inertia_com: Matrix3<f64>) -> Self {
        Self {
            mass,
            com,
            inertia_com,
        }
    }

    /// The momentum `I v` of a body moving with twist `v`.
    #[inline]
    pub fn mul_motion(&self, v: &Motion) -> Force {
        let lin = (v.linear - self.com.cross(&v.angular)) * self.mass;
        let ang = self.inertia_com * v.angular + self.com.cross(&lin);
        Force::new(lin, ang)
    }

    /// The rotational inertia about the frame origin.
    #[inline]
    pub fn inertia_origin(&self) -> Matrix3<f64> {
        let c = skew(&self.com);
        self.inertia_com - c * c * self.mass
    }

    /// The 6×6 matrix acting on `[v; ω]` and returning `[f; τ]`.
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let mut m = Matrix6::zeros();
        let c = skew(&self.com) * self.mass;
        m.fixed_view_mut::<3, 3>(0, 0)
            .copy_from(&(Matrix3::identity() * self.mass));
        m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-c));
        m.fixed_view_mut::<3, 3>(3, 0).copy_from(&c);
        m.fixed_view_mut::<3, 3>(3, 3)
            .copy_from(&self.inertia_origin());
        m
    }

    /// Kinetic energy `½ vᵀ I v` of a body moving with twist `v`.
    #[inline]
    pub fn kinetic_energy(&self, v: &Motion) -> f64 {
        0.5 * v.dot(&self.mul_motion(v))
    }
}

impl Add for SpatialInertia {
    type Output = SpatialInertia;
    fn add(self, o: SpatialInertia) -> SpatialInertia {
        let mass = self.mass + o.mass;
        if mass <= 0.0 {
            return SpatialInertia::zero();
        }
        let com = (self.com * self.mass + o.com * o.mass) / mass;
        let d1 = skew(&(self.com - com));
        let d2 = skew(&(o.com - com));
        let inertia_com = self.inertia_com + o.inertia_com - d1 * d1 * self.mass - d2 * d2 * o.mass;
        SpatialInertia::new(mass, com, inertia_com)
    }
}

impl AddAssign for SpatialInertia {
    fn add_assign(&mut self, o: SpatialInertia) {
        *self = *self + o;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `rotation_log(axis_angle(u, θ))` for a unit axis off every coordinate plane.
    fn log_of(theta: f64) -> (Vector3<f64>, Vector3<f64>) {
        let u = Vector3::new(1.0, -2.0, 0.5).normalize();
        (rotation_log(&axis_angle(&u, theta)), u * theta)
    }

    #[test]
    fn rotation_log_inverts_axis_angle_near_zero() {
        // Down to 1e-12 rad the result keeps ~14 significant digits: the relative error
        // bound 1e-13 fails for acos(trace), which keeps none below ~1e-8 rad.
        for theta in [0.0, 1e-12, 1e-9, 1e-6, 1e-3, 0.3] {
            let (got, want) = log_of(theta);
            assert!(
                (got - want).norm() <= 1e-13 * theta.max(1e-300),
                "θ = {theta}: {got:?} vs {want:?}"
            );
        }
        assert_eq!(rotation_log(&Matrix3::identity()), Vector3::zeros());
    }

    #[test]
    fn rotation_log_inverts_axis_angle_near_and_at_pi() {
        use std::f64::consts::PI;
        // 2e-7 rad below π the skew part holds only sin θ ≈ 2e-7 of the axis; the
        // symmetric-part axis keeps the error at rounding level (1e-12 absolute).
        for theta in [2.0, 2.5, 3.0, PI - 1e-4, PI - 2e-7] {
            let (got, want) = log_of(theta);
            assert!(
                (got - want).norm() < 1e-12,
                "θ = {theta}: {got:?} vs {want:?}"
            );
        }
        // At π the axis is defined up to sign only: the result is ±π u.
        let (got, want) = log_of(PI);
        assert!(
            (got - want).norm() < 1e-12 || (got + want).norm() < 1e-12,
            "{got:?} vs ±{want:?}"
        );
        // A half turn about a coordinate axis (exact matrix entries).
        let half_z = Matrix3::new(-1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0);
        let w = rotation_log(&half_z);
        assert!(
            (w.norm() - PI).abs() < 1e-15 && (w.z.abs() - PI).abs() < 1e-15,
            "{w:?}"
        );
        // And the exponential of the result gives the rotation back.
        assert!((axis_angle(&(w / w.norm()), w.norm()) - half_z).norm() < 1e-15);
    }

    fn sample() -> Transform {
        Transform::from_xyz_rpy([0.3, -0.2, 0.5], [0.4, -0.7, 1.1])
    }

    #[test]
    fn motion_action_matches_matrix() {
        let x = sample();
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.2, 0.9));
        let by_matrix = x.motion_matrix() * m.to_vector();
        assert!((x.act_motion(&m).to_vector() - by_matrix).norm() < 1e-12);
        assert!((x.inv_act_motion(&x.act_motion(&m)).to_vector() - m.to_vector()).norm() < 1e-12);
    }

    #[test]
    fn force_action_is_dual_of_motion_action() {
        // Power is frame independent: (X v)·(X* f) = v·f.
        let x = sample();
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.2, 0.9));
        let f = Force::new(Vector3::new(0.3, -1.0, 2.0), Vector3::new(0.1, 0.7, -0.4));
        assert!((x.act_motion(&m).dot(&x.act_force(&f)) - m.dot(&f)).abs() < 1e-12);
        assert!((x.inv_act_force(&x.act_force(&f)).to_vector() - f.to_vector()).norm() < 1e-12);
    }

    #[test]
    fn inertia_action_commutes_with_momentum() {
        let x = sample();
        let y = SpatialInertia::new(
            2.5,
            Vector3::new(0.1, 0.05, -0.2),
            Matrix3::new(0.3, 0.01, 0.02, 0.01, 0.2, -0.01, 0.02, -0.01, 0.25),
        );
        let m = Motion::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(-0.5, 0.2, 0.9));
        let lhs = x.act_inertia(&y).mul_motion(&x.act_motion(&m));
        let rhs = x.act_force(&y.mul_motion(&m));
        assert!((lhs.to_vector() - rhs.to_vector()).norm() < 1e-12);
        assert!((y.to_matrix() * m.to_vector() - y.mul_motion(&m).to_vector()).norm() < 1e-12);
    }

    #[test]
    fn inertia_sum_matches_matrix_sum() {
        let a = SpatialInertia::new(1.0, Vector3::new(0.1, 0.0, 0.0), Matrix3::identity() * 0.01);
        let b = SpatialInertia::new(
            3.0,
            Vector3::new(0.0, -0.2, 0.3),
            Matrix3::identity() * 0.02,
        );
        assert!(((a + b).to_matrix() - (a.to_matrix() + b.to_matrix())).norm() < 1e-12);
    }

    #[test]
    fn rpy_matches_nalgebra_euler() {
        let r = rpy_to_matrix(0.4, -0.7, 1.1);
        let q = UnitQuaternion::from_euler_angles(0.4, -0.7, 1.1);
        assert!((r - q.to_rotation_matrix().matrix()).norm() < 1e-12);
        let a = Vector3::new(1.0, 2.0, -1.0).normalize();
        let ra = axis_angle(&a, 0.8);
        let qa = UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(a), 0.8);
        assert!((ra - qa.to_rotation_matrix().matrix()).norm() < 1e-12);
    }
}
