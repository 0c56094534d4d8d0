//! Operations on configurations: neutral, random, integration on the manifold, difference.

use super::{JointKind, Model, ModelError, ModelErrorKind, RootJoint};
use crate::spatial::skew;
use nalgebra::{DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};
use rand::Rng;

/// Exponential map of a twist `[v; ω]` (body frame): the relative pose after unit time.
pub(crate) fn exp6(v: &Vector3<f64>, w: &Vector3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    let theta = w.norm();
    let k = skew(w);
    let k2 = k * k;
    let (a, b, c) = if theta < 1e-6 {
        // Taylor series of sinθ/θ, (1−cosθ)/θ², (θ−sinθ)/θ³.
        let t2 = theta * theta;
        (1.0 - t2 / 6.0, 0.5 - t2 / 24.0, 1.0 / 6.0 - t2 / 120.0)
    } else {
        let (s, co) = theta.sin_cos();
        (
            s / theta,
            (1.0 - co) / (theta * theta),
            (theta - s) / (theta * theta * theta),
        )
    };
    let r = Matrix3::identity() + k * a + k2 * b;
    let vmat = Matrix3::identity() + k * b + k2 * c;
    (r, vmat * v)
}

/// Logarithm of a relative pose: the body-frame twist `[v; ω]` whose exponential gives it.
pub(crate) fn log6(r: &Matrix3<f64>, p: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let w = crate::spatial::rotation_log(r);
    let theta = w.norm();
    let k = skew(&w);
    let vinv = if theta < 1e-6 {
        Matrix3::identity() - k * 0.5 + k * k / 12.0
    } else {
        let half = 0.5 * theta;
        let coef = (1.0 - half * half.cos() / half.sin()) / (theta * theta);
        Matrix3::identity() - k * 0.5 + k * k * coef
    };
    (vinv * p, w)
}

impl Model {
    fn check_size(
        &self,
        what: &'static str,
        got: usize,
        expected: usize,
    ) -> Result<(), ModelError> {
        if got != expected {
            return Err(ModelError::new(
                &self.name,
                ModelErrorKind::Size {
                    what,
                    got,
                    expected,
                },
            ));
        }
        Ok(())
    }

    /// Checks the sizes of `q` and `v` against the model.
    pub fn check_state(&self, q: &DVector<f64>, v: &DVector<f64>) -> Result<(), ModelError> {
        self.check_size("q", q.len(), self.nq)?;
        self.check_size("v", v.len(), self.nv)
    }

    /// Checks that a vector has `nv` entries.
    pub fn check_tangent(&self, what: &'static str, x: &DVector<f64>) -> Result<(), ModelError> {
        self.check_size(what, x.len(), self.nv)
    }

    /// The neutral configuration: root at the origin, joints at zero (clamped into limits).
    pub fn neutral(&self) -> DVector<f64> {
        let mut q = DVector::zeros(self.nq);
        match self.root() {
            RootJoint::FreeFlyer => q[6] = 1.0,
            RootJoint::Planar => q[2] = 1.0,
            RootJoint::Fixed => {}
        }
        for j in self.actuated_joints() {
            q[j.q_index] = 0.0f64.clamp(j.lower, j.upper);
        }
        q
    }

    /// A random configuration: joints uniform within limits (±π if unbounded), root pose
    /// uniform in a unit box with a uniformly random orientation.
    pub fn random_configuration(&self, rng: &mut impl Rng) -> DVector<f64> {
        let mut q = self.neutral();
        match self.root() {
            RootJoint::FreeFlyer => {
                for i in 0..3 {
                    q[i] = rng.random_range(-1.0..1.0);
                }
                // Uniform rotation: a normalised 4-D Gaussian-like sample by rejection.
                let quat = loop {
                    let c: [f64; 4] = std::array::from_fn(|_| rng.random_range(-1.0..1.0));
                    let n2: f64 = c.iter().map(|x| x * x).sum();
                    if n2 > 1e-6 && n2 <= 1.0 {
                        let n = n2.sqrt();
                        break [c[0] / n, c[1] / n, c[2] / n, c[3] / n];
                    }
                };
                q.rows_mut(3, 4).copy_from_slice(&quat);
            }
            RootJoint::Planar => {
                q[0] = rng.random_range(-1.0..1.0);
                q[1] = rng.random_range(-1.0..1.0);
                let th: f64 = rng.random_range(-std::f64::consts::PI..std::f64::consts::PI);
                q[2] = th.cos();
                q[3] = th.sin();
            }
            RootJoint::Fixed => {}
        }
        for j in self.actuated_joints() {
            let (lo, hi) = if j.lower.is_finite() && j.upper.is_finite() {
                (j.lower, j.upper)
            } else {
                (-std::f64::consts::PI, std::f64::consts::PI)
            };
            q[j.q_index] = if hi > lo {
                rng.random_range(lo..hi)
            } else {
                lo
            };
        }
        q
    }

    /// The configuration reached from `q` moving with constant velocity `v` for time `dt`.
    pub fn integrate(&self, q: &DVector<f64>, v: &DVector<f64>, dt: f64) -> DVector<f64> {
        let mut out = q.clone();
        self.integrate_into(q, v, dt, &mut out);
        out
    }

    /// [`Model::integrate`] into `out` (size nq), allocating nothing.
    ///
    /// # Panics
    /// If `q` or `out` is not of size nq, or `v` not of size nv.
    pub fn integrate_into(
        &self,
        q: &DVector<f64>,
        v: &DVector<f64>,
        dt: f64,
        out: &mut DVector<f64>,
    ) {
        assert!(
            q.len() == self.nq && out.len() == self.nq && v.len() == self.nv,
            "Model::integrate of '{}': q has {} entries and out {} (expected nq = {}), v {} \
             (expected nv = {})",
            self.name,
            q.len(),
            out.len(),
            self.nq,
            v.len(),
            self.nv
        );
        out.copy_from(q);
        match self.root() {
            RootJoint::FreeFlyer => {
                let lin = Vector3::new(v[0], v[1], v[2]) * dt;
                let ang = Vector3::new(v[3], v[4], v[5]) * dt;
                let quat = UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]));
                let r0 = quat.to_rotation_matrix();
                let (dr, dp) = exp6(&lin, &ang);
                let p = Vector3::new(q[0], q[1], q[2]) + r0 * dp;
                let r = UnitQuaternion::from_rotation_matrix(
                    &nalgebra::Rotation3::from_matrix_unchecked(r0.matrix() * dr),
                );
                // Keep the quaternion in the hemisphere of the input to avoid sign flips.
                let mut c = [r.i, r.j, r.k, r.w];
                if c[0] * q[3] + c[1] * q[4] + c[2] * q[5] + c[3] * q[6] < 0.0 {
                    c.iter_mut().for_each(|x| *x = -*x);
                }
                out.rows_mut(0, 3).copy_from(&p);
                out.rows_mut(3, 4).copy_from_slice(&c);
            }
            RootJoint::Planar => {
                let (vx, vy, w) = (v[0] * dt, v[1] * dt, v[2] * dt);
                // SE(2) exponential of the body-frame twist.
                let (dx, dy) = if w.abs() < 1e-9 {
                    (vx - 0.5 * w * vy, vy + 0.5 * w * vx)
                } else {
                    let (s, c) = w.sin_cos();
                    ((s * vx - (1.0 - c) * vy) / w, ((1.0 - c) * vx + s * vy) / w)
                };
                let (c0, s0) = (q[2], q[3]);
                out[0] = q[0] + c0 * dx - s0 * dy;
                out[1] = q[1] + s0 * dx + c0 * dy;
                let th = s0.atan2(c0) + w;
                out[2] = th.cos();
                out[3] = th.sin();
            }
            RootJoint::Fixed => {}
        }
        let r = self.joints[0].nq;
        let rv = self.joints[0].nv;
        for k in 0..(self.nq - r) {
            out[r + k] = q[r + k] + v[rv + k] * dt;
        }
    }

    /// The velocity that takes `q0` to `q1` in unit time (inverse of [`Model::integrate`]).
    pub fn difference(&self, q0: &DVector<f64>, q1: &DVector<f64>) -> DVector<f64> {
        let mut v = DVector::zeros(self.nv);
        match self.root() {
            RootJoint::FreeFlyer => {
                let rot = |q: &DVector<f64>| {
                    *UnitQuaternion::from_quaternion(Quaternion::new(q[6], q[3], q[4], q[5]))
                        .to_rotation_matrix()
                        .matrix()
                };
                let (r0, r1) = (rot(q0), rot(q1));
                let p0 = Vector3::new(q0[0], q0[1], q0[2]);
                let p1 = Vector3::new(q1[0], q1[1], q1[2]);
                let (lin, ang) = log6(&(r0.transpose() * r1), &(r0.transpose() * (p1 - p0)));
                v.rows_mut(0, 3).copy_from(&lin);
                v.rows_mut(3, 3).copy_from(&ang);
            }
            RootJoint::Planar => {
                let th0 = q0[3].atan2(q0[2]);
                let th1 = q1[3].atan2(q1[2]);
                let w = (th1 - th0 + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                    - std::f64::consts::PI;
                let (c0, s0) = (th0.cos(), th0.sin());
                let (ex, ey) = (q1[0] - q0[0], q1[1] - q0[1]);
                let (dx, dy) = (c0 * ex + s0 * ey, -s0 * ex + c0 * ey);
                // Invert the SE(2) exponential used in `integrate`.
                let (vx, vy) = if w.abs() < 1e-9 {
                    (dx + 0.5 * w * dy, dy - 0.5 * w * dx)
                } else {
                    let (s, c) = w.sin_cos();
                    let det = (s * s + (1.0 - c) * (1.0 - c)) / (w * w);
                    let a = s / w;
                    let b = (1.0 - c) / w;
                    ((a * dx + b * dy) / det, (-b * dx + a * dy) / det)
                };
                v[0] = vx;
                v[1] = vy;
                v[2] = w;
            }
            RootJoint::Fixed => {}
        }
        let r = self.joints[0].nq;
        let rv = self.joints[0].nv;
        for k in 0..(self.nq - r) {
            v[rv + k] = q1[r + k] - q0[r + k];
        }
        v
    }

    /// The position of joint `body` (mimic coupling applied); 0 for the root.
    #[inline]
    pub fn joint_position(&self, body: usize, q: &DVector<f64>) -> f64 {
        let j = &self.joints[body];
        match j.kind {
            JointKind::Root(_) => 0.0,
            _ => j.multiplier() * q[j.q_index] + j.offset(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_log_round_trip() {
        let v = Vector3::new(0.3, -0.2, 0.5);
        let w = Vector3::new(0.4, 1.1, -0.7);
        let (r, p) = exp6(&v, &w);
        let (v2, w2) = log6(&r, &p);
        assert!((v - v2).norm() < 1e-10 && (w - w2).norm() < 1e-10);
        let small = Vector3::new(1e-8, 0.0, 2e-8);
        let (r, p) = exp6(&v, &small);
        let (v2, w2) = log6(&r, &p);
        assert!((v - v2).norm() < 1e-10 && (small - w2).norm() < 1e-12);
    }
}
