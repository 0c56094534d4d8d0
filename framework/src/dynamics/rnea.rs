//! Inverse dynamics by the recursive Newton–Euler algorithm (Featherstone, ch. 5).

use super::{add_joint_torque, joint_motion, joint_placement, Data};
use crate::model::Model;
use crate::spatial::{Force, Motion};
use nalgebra::DVector;

/// Joint torques `τ = M(q) a + c(q, v)` (size nv), stored in `data.tau`.
pub fn rnea<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
) -> &'d DVector<f64> {
    rnea_impl(model, data, q, Some(v), Some(a), None);
    &data.tau
}

/// RNEA with external forces on the bodies (body frame, one per body), as `τ = M a + c − Σ Jᵀ f`.
pub fn rnea_with_external<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
    a: &DVector<f64>,
    fext: &[Force],
) -> &'d DVector<f64> {
    assert_eq!(fext.len(), model.nbodies(), "one external force per body");
    rnea_impl(model, data, q, Some(v), Some(a), Some(fext));
    &data.tau
}

fn rnea_impl(
    model: &Model,
    data: &mut Data,
    q: &DVector<f64>,
    v: Option<&DVector<f64>>,
    a: Option<&DVector<f64>>,
    fext: Option<&[Force]>,
) {
    // `None` stands for a zero vector, so gravity and nonlinear effects allocate nothing.
    let motion = |i: usize, x: Option<&DVector<f64>>| {
        x.map_or(Motion::zero(), |x| joint_motion(model, i, x))
    };
    // Gravity enters as an upward acceleration of the world.
    let a_world = Motion::new(-model.gravity, nalgebra::Vector3::zeros());
    for i in 0..model.nbodies() {
        let li = joint_placement(model, i, q);
        data.li_mi[i] = li;
        let vj = motion(i, v);
        let aj = motion(i, a);
        let p = model.parents[i];
        let (vi, ai) = if p == usize::MAX {
            data.o_mi[i] = li;
            (vj, li.inv_act_motion(&a_world) + aj)
        } else {
            data.o_mi[i] = data.o_mi[p].compose(&li);
            let vi = li.inv_act_motion(&data.v[p]) + vj;
            (
                vi,
                li.inv_act_motion(&data.a_gf[p]) + aj + vi.cross_motion(&vj),
            )
        };
        data.v[i] = vi;
        data.a_gf[i] = ai;
        let y = &model.inertias[i];
        let mut f = y.mul_motion(&ai) + vi.cross_force(&y.mul_motion(&vi));
        if let Some(fe) = fext {
            f = f - fe[i];
        }
        data.f[i] = f;
    }
    backward_pass(model, data);
}

/// The joint torques of the body forces in `data.f` (body frames), accumulated from the
/// leaves to the root through `data.li_mi`, into `data.tau`.
fn backward_pass(model: &Model, data: &mut Data) {
    data.tau.fill(0.0);
    for i in (0..model.nbodies()).rev() {
        add_joint_torque(model, i, &data.f[i], &mut data.tau);
        let p = model.parents[i];
        if p != usize::MAX {
            let fp = data.li_mi[i].act_force(&data.f[i]);
            data.f[p] += fp;
        }
    }
}

/// Nonlinear effects `c(q, v)` = RNEA with zero acceleration, stored in `data.nle`.
pub fn nonlinear_effects<'d>(
    model: &Model,
    data: &'d mut Data,
    q: &DVector<f64>,
    v: &DVector<f64>,
) -> &'d DVector<f64> {
    rnea_impl(model, data, q, Some(v), None, None);
    data.nle.copy_from(&data.tau);
    &data.nle
}

/// Generalised gravity `g(q)` = RNEA with zero velocity and acceleration, in `data.tau`.
///
/// A pass of its own: with no velocity and no joint acceleration every body's spatial
/// acceleration is the world's upward one with no angular part, so the forward pass only
/// rotates a 3-vector and a body's force is `(m a, m c × a)`. It fills `data.li_mi`,
/// `data.a_gf` (each body's upward acceleration, linear part only) and `data.f`, not
/// `o_mi` or `v`, and costs about half of [`rnea`].
pub fn gravity<'d>(model: &Model, data: &'d mut Data, q: &DVector<f64>) -> &'d DVector<f64> {
    let up = -model.gravity;
    for i in 0..model.nbodies() {
        let li = joint_placement(model, i, q);
        data.li_mi[i] = li;
        let p = model.parents[i];
        let parent_up = if p == usize::MAX {
            up
        } else {
            data.a_gf[p].linear
        };
        let a = li.rotation.tr_mul(&parent_up);
        data.a_gf[i] = Motion::new(a, nalgebra::Vector3::zeros());
        let y = &model.inertias[i];
        let lin = a * y.mass;
        data.f[i] = Force::new(lin, y.com.cross(&lin));
    }
    backward_pass(model, data);
    &data.tau
}
