//! The independent check of an answer: every constraint recomputed from the returned joint
//! values, base, (u, v) and forces alone — the framework's kinematics and centre of mass,
//! parry's distances on every pair (no broad phase), the surface and trimming polygon — not
//! from the solver's rows or Jacobians.

use super::{Nlp, Pair, TRIM_MARGIN, WHEEL_FRICTION};
use crate::problem::PgProblem;
use crate::solve::PgResult;
use nalgebra::{DVector, Vector3};
use serde::Serialize;
use tact_framework::collision::distance;
use tact_framework::dynamics::{self, Data};
use tact_framework::spatial::Transform;

/// The largest residual of each family of constraints, and which row it is.
#[derive(Debug, Clone, Default, Serialize)]
pub struct CheckReport {
    /// Largest equality residual (contact point, axis, equilibrium).
    pub equality: f64,
    /// Largest inequality violation (limits, bounds, trim, friction, distances).
    pub inequality: f64,
    /// The row of the largest equality residual.
    pub worst_equality: String,
    /// The row of the largest inequality violation.
    pub worst_inequality: String,
    /// Smallest distance over all pairs minus its clearance (m).
    pub min_clearance_margin: f64,
}

impl CheckReport {
    fn eq(&mut self, value: f64, what: impl FnOnce() -> String) {
        if value.abs() > self.equality || self.worst_equality.is_empty() {
            self.equality = self.equality.max(value.abs());
            self.worst_equality = what();
        }
    }
    /// `value` must be ≥ 0.
    fn ge(&mut self, value: f64, what: impl FnOnce() -> String) {
        let v = (-value).max(0.0);
        if v > self.inequality || self.worst_inequality.is_empty() {
            self.inequality = self.inequality.max(v);
            self.worst_inequality = what();
        }
    }
}

/// Recomputes every constraint of `result` (see the module doc).
pub fn check(result: &PgResult, problem: &PgProblem, nlp: &Nlp) -> CheckReport {
    let model = &nlp.model;
    let mut rep = CheckReport {
        min_clearance_margin: f64::INFINITY,
        ..CheckReport::default()
    };
    // q from the names.
    let mut q = DVector::zeros(model.nq);
    let [bx, by, th] = result.base;
    q[0] = bx;
    q[1] = by;
    q[2] = th.cos();
    q[3] = th.sin();
    for j in model.joints.iter().skip(1) {
        if j.nv != 1 {
            continue;
        }
        let value = result.q[&j.name];
        q[j.q_index] = value;
        rep.ge(value - j.lower, || format!("{} lower limit", j.name));
        rep.ge(j.upper - value, || format!("{} upper limit", j.name));
    }
    // Mimic joints own no coordinate: the kinematics derives them from their masters.
    let mut data = Data::new(model);
    dynamics::forward_kinematics(model, &mut data, &q);
    let com = dynamics::center_of_mass(model, &mut data);
    let weight = model.gravity * model.total_mass();
    let mut force = weight;
    let mut moment = com.cross(&weight);
    for (c, (g, cr)) in nlp.contacts.iter().zip(&result.contacts).enumerate() {
        let [u, v] = cr.uv;
        let sp = g.surface.evaluate(u, v);
        let link = dynamics::frame_placement(model, &data, g.frame);
        let ee = link.compose(&g.placement);
        let gap = ee.translation - sp.point;
        for k in 0..3 {
            rep.eq(gap[k], || format!("contact {c} point {k}"));
        }
        let n = sp.du.cross(&sp.dv).normalize();
        let axis = ee.rotation.column(2).into_owned();
        let misalign = axis + n;
        for k in 0..3 {
            rep.eq(misalign[k], || format!("contact {c} axis + normal {k}"));
        }
        for (k, val) in [u, v].into_iter().enumerate() {
            rep.ge(val, || format!("contact {c} uv[{k}] ≥ 0"));
            rep.ge(1.0 - val, || format!("contact {c} uv[{k}] ≤ 1"));
        }
        // Inside the trimming polygon by the margin: even–odd test and edge distance.
        let inside = point_in_polygon(&g.trim, u, v);
        let edge = polygon_distance(&g.trim, u, v);
        rep.ge(
            if inside {
                edge - TRIM_MARGIN
            } else {
                -edge - TRIM_MARGIN
            },
            || format!("contact {c} inside trim"),
        );
        for k in 0..3 {
            rep.ge(cr.force[k] - problem.task.f_min[k], || {
                format!("contact {c} f_min[{k}]")
            });
            rep.ge(problem.task.f_max[k] - cr.force[k], || {
                format!("contact {c} f_max[{k}]")
            });
        }
        let t1 = sp.du.normalize();
        let t2 = n.cross(&t1);
        let on_human = t1 * cr.force[0] + t2 * cr.force[1] - n * cr.force[2];
        force -= on_human;
        moment += ee.translation.cross(&(-on_human));
    }
    let c = th.cos();
    let s = th.sin();
    for (w, f) in result.ground_forces.iter().enumerate() {
        let f = Vector3::from(*f);
        let local = nlp.wheels[w];
        let p = Vector3::new(
            bx + c * local.x - s * local.y,
            by + s * local.x + c * local.y,
            0.0,
        );
        force += f;
        moment += p.cross(&f);
        rep.ge(f.z, || format!("wheel {w} fz ≥ 0"));
        rep.ge(WHEEL_FRICTION * f.z - f.x.abs(), || {
            format!("wheel {w} friction x")
        });
        rep.ge(WHEEL_FRICTION * f.z - f.y.abs(), || {
            format!("wheel {w} friction y")
        });
    }
    for k in 0..3 {
        rep.eq(force[k], || format!("equilibrium force {k}"));
        // Moments about the world origin here (the program takes them about the base).
        rep.eq(moment[k], || format!("equilibrium moment {k}"));
    }
    // Every pair, exact distance.
    let pose = |i: usize| -> Transform {
        let s = &nlp.shapes[i];
        dynamics::frame_placement(model, &data, s.frame).compose(&s.placement)
    };
    for (pair, clearance) in &nlp.pairs {
        let (d, name) = match *pair {
            Pair::Env(a, o) => {
                let ob = &nlp.obstacles[o];
                (
                    distance(&nlp.shapes[a].shape, &pose(a), &ob.shape, &ob.pose).distance,
                    format!("{} – {}", nlp.shapes[a].name, ob.name),
                )
            }
            Pair::SelfPair(a, b) => (
                distance(
                    &nlp.shapes[a].shape,
                    &pose(a),
                    &nlp.shapes[b].shape,
                    &pose(b),
                )
                .distance,
                format!("{} – {}", nlp.shapes[a].name, nlp.shapes[b].name),
            ),
        };
        rep.min_clearance_margin = rep.min_clearance_margin.min(d - clearance);
        rep.ge(d - clearance, || format!("distance {name}"));
    }
    rep
}

fn point_in_polygon(poly: &[nalgebra::Vector2<f64>], u: f64, v: f64) -> bool {
    let mut inside = false;
    for k in 0..poly.len() {
        let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
        if (a.y > v) != (b.y > v) && u < a.x + (v - a.y) * (b.x - a.x) / (b.y - a.y) {
            inside = !inside;
        }
    }
    inside
}

fn polygon_distance(poly: &[nalgebra::Vector2<f64>], u: f64, v: f64) -> f64 {
    let p = nalgebra::Vector2::new(u, v);
    (0..poly.len())
        .map(|k| {
            let (a, b) = (poly[k], poly[(k + 1) % poly.len()]);
            let ab = b - a;
            let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
            (p - a - ab * t).norm()
        })
        .fold(f64::INFINITY, f64::min)
}
