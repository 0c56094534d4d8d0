//! The posture generator's nonlinear program (thesis eq. 3.1, 3.4, 3.5) over Pepper's
//! configuration (planar base x, y, θ and every actuated joint), each contact's (u, v) on its
//! fitted surface and contact force, and the three ground forces of the wheels:
//!
//! - cost (eq. 3.5a): ½ Σ w_p (q − q_pref)² (base and head free) + ½ w_g ‖z_cam − d̂‖², with
//!   d̂ the unit direction from the camera to the face; ‖z − d̂‖² = 2 (1 − z·d̂) has the
//!   thesis' minimiser (z·d̂ = 1) and a Gauss–Newton Hessian that is not singular there;
//! - contact point = S(u, v) (3 rows), end-effector axis ⟂ both surface tangents (2 rows) and
//!   against the outward normal (a·n ≤ 0), (u, v) inside the trimming curve (signed distance
//!   to its polygon ≥ margin);
//! - static equilibrium of the whole robot (6 rows): wheel forces, the reactions of the
//!   contact forces and gravity at the centre of mass; friction pyramids at the wheels;
//! - light-touch force bounds in the contact frame (t₁, t₂, −n) as variable bounds;
//! - joint limits as variable bounds; distances ≥ clearance between every robot shape and
//!   every sub-cloud hull and scene box, and between Pepper's self-collision pairs.
//!
//! Every Jacobian is analytic; tests/pg_jacobians.rs checks them against finite differences.

pub mod check;
pub mod sqp;

use crate::bspline::NurbsSurface;
use crate::parts::Part;
use nalgebra::{DMatrix, DVector, Matrix3, Vector2, Vector3};
use tact_framework::collision::{distance, distance_lower_bound, Shape};
use tact_framework::dynamics::{self, Data};
use tact_framework::model::Model;
use tact_framework::spatial::{skew, Transform};

/// Friction coefficient of the wheels on the floor (rubber on linoleum, conservative).
pub const WHEEL_FRICTION: f64 = 0.5;
/// Margin kept between (u, v) and the trimming polygon ((u, v) units: 2 % of the domain).
pub const TRIM_MARGIN: f64 = 0.02;
/// Pairs whose bounding spheres are farther apart than this are not queried exactly (m):
/// their distance is above every clearance, so the row is inactive and its gradient zero.
pub const BROAD_PHASE: f64 = 0.15;

/// A contact of the program: robot surface, part, fitted surface, trimming polygon.
#[derive(Debug, Clone)]
pub struct ContactGeom {
    /// Robot surface name (`RightHand`).
    pub robot_surface: String,
    /// Model frame of the surface's link.
    pub frame: usize,
    /// Surface frame in the link frame (its +z is the end-effector axis).
    pub placement: Transform,
    /// Body part touched.
    pub part: Part,
    /// Fitted surface of the part.
    pub surface: NurbsSurface,
    /// Trimming polygon in (u, v).
    pub trim: Vec<Vector2<f64>>,
}

/// A robot collision shape on a model frame.
#[derive(Debug, Clone)]
pub struct RobotShape {
    /// Shape name (the link name).
    pub name: String,
    /// Model frame of its link.
    pub frame: usize,
    /// Shape frame in the link frame.
    pub placement: Transform,
    /// The convex shape.
    pub shape: Shape,
}

/// A fixed obstacle: a sub-cloud hull or a scene box.
#[derive(Debug, Clone)]
pub struct Obstacle {
    /// Name in reports (`hull LUpperArm`, `box chair_seat`).
    pub name: String,
    /// The part whose hull it is, if any.
    pub part: Option<Part>,
    /// The convex shape.
    pub shape: Shape,
    /// Its pose in the world.
    pub pose: Transform,
}

/// A pair kept apart: robot shape against an obstacle or against another robot shape.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pair {
    /// Robot shape index, obstacle index.
    Env(usize, usize),
    /// Two robot shape indices.
    SelfPair(usize, usize),
}

/// Where each group of variables sits in x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Layout {
    /// Robot variables (3 base + joints), = model.nv.
    pub robot: usize,
    /// Number of contacts.
    pub contacts: usize,
}

impl Layout {
    /// Index of contact `c`'s u (then v, f₁, f₂, f₃).
    pub fn contact(&self, c: usize) -> usize {
        self.robot + 5 * c
    }
    /// Index of wheel `w`'s force (x, y, z, world).
    pub fn wheel(&self, w: usize) -> usize {
        self.robot + 5 * self.contacts + 3 * w
    }
    /// Number of variables.
    pub fn len(&self) -> usize {
        self.robot + 5 * self.contacts + 9
    }
    /// Never empty (the base is always there).
    pub fn is_empty(&self) -> bool {
        false
    }
}

/// Values (and, when asked, first derivatives) of the program at one point.
#[derive(Debug, Clone)]
pub struct Eval {
    /// Cost ½‖r‖².
    pub cost: f64,
    /// Cost residuals r.
    pub residual: DVector<f64>,
    /// ∂r/∂x.
    pub jr: DMatrix<f64>,
    /// Equality values (= 0 at a solution).
    pub ce: DVector<f64>,
    /// ∂ce/∂x.
    pub je: DMatrix<f64>,
    /// Inequality row values, kept within [il, iu].
    pub ci: DVector<f64>,
    /// ∂ci/∂x.
    pub ji: DMatrix<f64>,
    /// Inequality lower bounds.
    pub il: DVector<f64>,
    /// Inequality upper bounds.
    pub iu: DVector<f64>,
}

impl Eval {
    /// Largest equality residual |ce| and largest inequality or bound violation at x.
    pub fn violations(&self, nlp: &Nlp, x: &DVector<f64>) -> (f64, f64) {
        let eq = self.ce.amax();
        let mut ineq: f64 = 0.0;
        for i in 0..self.ci.len() {
            ineq = ineq
                .max(self.il[i] - self.ci[i])
                .max(self.ci[i] - self.iu[i]);
        }
        for i in 0..x.len() {
            ineq = ineq.max(nlp.lb[i] - x[i]).max(x[i] - nlp.ub[i]);
        }
        (eq, ineq)
    }

    /// ℓ1 sum of constraint violations (rows only; the SQP keeps bounds exactly).
    pub fn l1_violation(&self) -> f64 {
        let mut s: f64 = self.ce.iter().map(|c| c.abs()).sum();
        for i in 0..self.ci.len() {
            s += (self.il[i] - self.ci[i]).max(0.0) + (self.ci[i] - self.iu[i]).max(0.0);
        }
        s
    }
}

/// The posture-generation program, ready to evaluate.
#[derive(Debug, Clone)]
pub struct Nlp {
    /// Pepper, planar root.
    pub model: Model,
    /// Variable layout.
    pub layout: Layout,
    /// Contacts.
    pub contacts: Vec<ContactGeom>,
    /// Robot collision shapes.
    pub shapes: Vec<RobotShape>,
    /// Hulls and boxes.
    pub obstacles: Vec<Obstacle>,
    /// Pairs kept apart, with the clearance of each (m).
    pub pairs: Vec<(Pair, f64)>,
    /// Camera optical frame (z forward).
    pub camera_frame: usize,
    /// Gaze target: the head sub-cloud's average point.
    pub face: Vector3<f64>,
    /// Gaze weight.
    pub gaze_weight: f64,
    /// Preferred posture (robot part of x).
    pub x_pref: DVector<f64>,
    /// Weight of each robot variable in the posture term.
    pub w_pref: DVector<f64>,
    /// Wheel contact points in the base frame (z = 0).
    pub wheels: [Vector3<f64>; 3],
    /// Variable lower bounds.
    pub lb: DVector<f64>,
    /// Variable upper bounds.
    pub ub: DVector<f64>,
    /// Row names of the equalities, for reports.
    pub eq_names: Vec<String>,
    /// Row names of the inequalities.
    pub ineq_names: Vec<String>,
    data: Data,
}

/// Weight that keeps every variable's Gauss–Newton curvature positive (the QP subproblems
/// need a positive definite Hessian); small against the posture weight 1.
const REGULARISATION: f64 = 1e-3;

impl Nlp {
    /// Assembles a program; bounds and row names follow from the parts.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        model: Model,
        contacts: Vec<ContactGeom>,
        shapes: Vec<RobotShape>,
        obstacles: Vec<Obstacle>,
        pairs: Vec<(Pair, f64)>,
        camera_frame: usize,
        face: Vector3<f64>,
        x_pref: DVector<f64>,
        w_pref: DVector<f64>,
        wheels: [Vector3<f64>; 3],
        f_min: [f64; 3],
        f_max: [f64; 3],
    ) -> Nlp {
        let layout = Layout {
            robot: model.nv,
            contacts: contacts.len(),
        };
        let n = layout.len();
        let mut lb = DVector::from_element(n, f64::NEG_INFINITY);
        let mut ub = DVector::from_element(n, f64::INFINITY);
        for j in model.joints.iter().skip(1) {
            if j.nv == 1 {
                lb[j.v_index] = j.lower;
                ub[j.v_index] = j.upper;
            }
        }
        for c in 0..layout.contacts {
            let k = layout.contact(c);
            for i in 0..2 {
                lb[k + i] = 0.0;
                ub[k + i] = 1.0;
            }
            for i in 0..3 {
                lb[k + 2 + i] = f_min[i];
                ub[k + 2 + i] = f_max[i];
            }
        }
        for w in 0..3 {
            lb[layout.wheel(w) + 2] = 0.0;
        }
        let mut eq_names = Vec::new();
        let mut ineq_names = Vec::new();
        for c in &contacts {
            for a in ["x", "y", "z"] {
                eq_names.push(format!(
                    "contact {} on {}: point {a}",
                    c.robot_surface, c.part
                ));
            }
            for a in ["t1", "t2"] {
                eq_names.push(format!(
                    "contact {} on {}: axis·{a}",
                    c.robot_surface, c.part
                ));
            }
            ineq_names.push(format!(
                "contact {} on {}: axis·n ≤ 0",
                c.robot_surface, c.part
            ));
            ineq_names.push(format!(
                "contact {} on {}: inside trim",
                c.robot_surface, c.part
            ));
        }
        for a in [
            "force x", "force y", "force z", "moment x", "moment y", "moment z",
        ] {
            eq_names.push(format!("equilibrium {a}"));
        }
        for w in 0..3 {
            for s in ["+x", "-x", "+y", "-y"] {
                ineq_names.push(format!("wheel {w} friction {s}"));
            }
        }
        for (p, _) in &pairs {
            ineq_names.push(match p {
                Pair::Env(s, o) => format!("distance {} – {}", shapes[*s].name, obstacles[*o].name),
                Pair::SelfPair(a, b) => {
                    format!("distance {} – {}", shapes[*a].name, shapes[*b].name)
                }
            });
        }
        let data = Data::new(&model);
        Nlp {
            model,
            layout,
            contacts,
            shapes,
            obstacles,
            pairs,
            camera_frame,
            face,
            gaze_weight: 1.0,
            x_pref,
            w_pref,
            wheels,
            lb,
            ub,
            eq_names,
            ineq_names,
            data,
        }
    }

    /// Number of variables.
    pub fn n(&self) -> usize {
        self.layout.len()
    }

    /// The model configuration q (planar root [x y cos θ sin θ]) of x.
    pub fn configuration(&self, x: &DVector<f64>) -> DVector<f64> {
        config_of(&self.model, x)
    }

    /// Frame Jacobian (6 × robot vars, linear rows first, world axes at the frame origin) with
    /// respect to x: the base columns turned from the base frame into world x, y.
    fn frame_jac(&self, frame: usize, theta: f64) -> DMatrix<f64> {
        let mut j = DMatrix::zeros(6, self.model.nv);
        dynamics::frame_jacobian(&self.model, &self.data, frame, &mut j);
        base_to_world(&mut j, theta);
        j
    }

    /// Evaluates the program at x; Jacobians only when `jac` (the line search needs values).
    pub fn eval(&mut self, x: &DVector<f64>, jac: bool) -> Eval {
        let n = self.n();
        let nr = self.layout.robot;
        let l = self.layout;
        let theta = x[2];
        let q = self.configuration(x);
        dynamics::forward_kinematics(&self.model, &mut self.data, &q);
        if jac {
            dynamics::compute_joint_jacobians(&self.model, &mut self.data);
        }
        let base = Vector3::new(x[0], x[1], 0.0);
        let rz = rot_z(theta);

        // Cost residuals: posture, regularisation of every variable, gaze.
        let nres = nr + n + 3;
        let mut residual = DVector::zeros(nres);
        let mut jr = DMatrix::zeros(if jac { nres } else { 0 }, n);
        for i in 0..nr {
            let w = self.w_pref[i].sqrt();
            residual[i] = w * (x[i] - self.x_pref[i]);
            if jac {
                jr[(i, i)] = w;
            }
        }
        for i in 0..n {
            // Wheel forces are ~100 N: their curvature is kept at the same relative size.
            let reg = if i >= l.wheel(0) {
                1e-3
            } else {
                REGULARISATION.sqrt()
            };
            let centre = if self.lb[i].is_finite() && self.ub[i].is_finite() && i >= nr {
                (self.lb[i] + self.ub[i]) / 2.0
            } else if i < nr {
                self.x_pref[i]
            } else {
                0.0
            };
            residual[nr + i] = reg * (x[i] - centre);
            if jac {
                jr[(nr + i, i)] = reg;
            }
        }
        let cam = dynamics::frame_placement(&self.model, &self.data, self.camera_frame);
        let z = cam.rotation.column(2).into_owned();
        let to_face = self.face - cam.translation;
        let dist = to_face.norm();
        let d_hat = to_face / dist;
        let wg = self.gaze_weight.sqrt();
        for k in 0..3 {
            residual[nr + n + k] = wg * (z[k] - d_hat[k]);
        }
        if jac {
            let jc = self.frame_jac(self.camera_frame, theta);
            let jz = -skew(&z) * jc.rows(3, 3);
            let proj = (Matrix3::identity() - d_hat * d_hat.transpose()) / dist;
            let jd = -proj * jc.rows(0, 3);
            let g = (jz - jd) * wg;
            jr.view_mut((nr + n, 0), (3, nr)).copy_from(&g);
        }
        let cost = 0.5 * residual.norm_squared();

        // Rows.
        let neq = 5 * l.contacts + 6;
        let nineq = 2 * l.contacts + 12 + self.pairs.len();
        let mut ce = DVector::zeros(neq);
        let mut ci = DVector::zeros(nineq);
        let mut il = DVector::from_element(nineq, f64::NEG_INFINITY);
        let mut iu = DVector::from_element(nineq, f64::INFINITY);
        let (mut je, mut ji) = if jac {
            (DMatrix::zeros(neq, n), DMatrix::zeros(nineq, n))
        } else {
            (DMatrix::zeros(0, n), DMatrix::zeros(0, n))
        };
        let gravity = self.model.gravity * self.model.total_mass();
        // Equilibrium accumulators: total force and moment about the base origin.
        let mut force = gravity;
        let mut moment = Vector3::zeros();
        let mut jforce = DMatrix::zeros(3, if jac { n } else { 0 });
        let mut jmoment = DMatrix::zeros(3, if jac { n } else { 0 });
        // ∂(p − base)/∂x for a point with Jacobian jp (3 × nr): jp − [I₂; 0] on x, y.
        let rel = |jp: &DMatrix<f64>| {
            let mut r = DMatrix::zeros(3, n);
            r.view_mut((0, 0), (3, nr)).copy_from(jp);
            r[(0, 0)] -= 1.0;
            r[(1, 1)] -= 1.0;
            r
        };

        for (c, geom) in self.contacts.iter().enumerate() {
            let k = l.contact(c);
            let (u, v) = (x[k], x[k + 1]);
            let fc = Vector3::new(x[k + 2], x[k + 3], x[k + 4]);
            let sp = geom.surface.evaluate(u, v);
            let fr = SurfaceFrame::new(&sp);
            let link = dynamics::frame_placement(&self.model, &self.data, geom.frame);
            let ee = link.compose(&geom.placement);
            let p = ee.translation;
            let a = ee.rotation.column(2).into_owned();
            let row = 5 * c;
            let e = p - sp.point;
            for i in 0..3 {
                ce[row + i] = e[i];
            }
            ce[row + 3] = a.dot(&fr.t1);
            ce[row + 4] = a.dot(&fr.t2);
            let irow = 2 * c;
            ci[irow] = a.dot(&fr.n);
            iu[irow] = 0.0;
            let (sd, sd_grad) = trim_distance(&geom.trim, u, v);
            ci[irow + 1] = sd;
            il[irow + 1] = TRIM_MARGIN;
            // The force on the human in the world, and its reaction on the robot at p.
            let f_world = fr.t1 * fc[0] + fr.t2 * fc[1] - fr.n * fc[2];
            force -= f_world;
            moment += (p - base).cross(&(-f_world));
            if jac {
                let j6 = self.frame_jac(geom.frame, theta);
                let jp = point_jac(&j6, &(p - link.translation));
                let ja = -skew(&a) * j6.rows(3, 3);
                je.view_mut((row, 0), (3, nr)).copy_from(&jp);
                for i in 0..3 {
                    je[(row + i, k)] = -sp.du[i];
                    je[(row + i, k + 1)] = -sp.dv[i];
                }
                je.view_mut((row + 3, 0), (1, nr))
                    .copy_from(&(fr.t1.transpose() * &ja));
                je.view_mut((row + 4, 0), (1, nr))
                    .copy_from(&(fr.t2.transpose() * &ja));
                je[(row + 3, k)] = a.dot(&fr.dt1[0]);
                je[(row + 3, k + 1)] = a.dot(&fr.dt1[1]);
                je[(row + 4, k)] = a.dot(&fr.dt2[0]);
                je[(row + 4, k + 1)] = a.dot(&fr.dt2[1]);
                ji.view_mut((irow, 0), (1, nr))
                    .copy_from(&(fr.n.transpose() * &ja));
                ji[(irow, k)] = a.dot(&fr.dn[0]);
                ji[(irow, k + 1)] = a.dot(&fr.dn[1]);
                ji[(irow + 1, k)] = sd_grad.x;
                ji[(irow + 1, k + 1)] = sd_grad.y;
                // ∂F/∂(u, v, f).
                let mut jf = DMatrix::zeros(3, n);
                for (i, d) in [k, k + 1].into_iter().enumerate() {
                    let dfd = fr.dt1[i] * fc[0] + fr.dt2[i] * fc[1] - fr.dn[i] * fc[2];
                    jf.column_mut(d).copy_from(&dfd);
                }
                jf.column_mut(k + 2).copy_from(&fr.t1);
                jf.column_mut(k + 3).copy_from(&fr.t2);
                jf.column_mut(k + 4).copy_from(&(-fr.n));
                jforce -= &jf;
                // d[(p − o) × (−F)] = −[−F]× d(p − o) + [p − o]× d(−F).
                let r = p - base;
                jmoment += skew(&f_world) * rel(&jp) - skew(&r) * &jf;
            }
        }
        // Gravity at the centre of mass.
        let com = dynamics::center_of_mass(&self.model, &mut self.data);
        moment += (com - base).cross(&gravity);
        if jac {
            let mut jcom = dynamics::com_jacobian(&self.model, &mut self.data).clone_owned();
            let mut jc = DMatrix::from_fn(3, nr, |i, j| jcom[(i, j)]);
            base_to_world3(&mut jc, theta);
            jcom.fill(0.0);
            jmoment += -skew(&gravity) * rel(&jc);
        }
        // Wheels.
        for w in 0..3 {
            let kw = l.wheel(w);
            let fw = Vector3::new(x[kw], x[kw + 1], x[kw + 2]);
            let r = rz * self.wheels[w];
            force += fw;
            moment += r.cross(&fw);
            let irow = 2 * l.contacts + 4 * w;
            ci[irow] = WHEEL_FRICTION * fw.z - fw.x;
            ci[irow + 1] = WHEEL_FRICTION * fw.z + fw.x;
            ci[irow + 2] = WHEEL_FRICTION * fw.z - fw.y;
            ci[irow + 3] = WHEEL_FRICTION * fw.z + fw.y;
            for i in 0..4 {
                il[irow + i] = 0.0;
            }
            if jac {
                for i in 0..3 {
                    jforce[(i, kw + i)] += 1.0;
                }
                let sr = skew(&r);
                for a in 0..3 {
                    for b in 0..3 {
                        jmoment[(a, kw + b)] += sr[(a, b)];
                    }
                }
                // ∂r/∂θ = ẑ × r.
                let dr = Vector3::z().cross(&r);
                let dm = dr.cross(&fw);
                for i in 0..3 {
                    jmoment[(i, 2)] += dm[i];
                }
                for (i, s) in [(-1.0, 0), (1.0, 0), (-1.0, 1), (1.0, 1)]
                    .into_iter()
                    .enumerate()
                {
                    ji[(irow + i, kw + s.1)] = s.0;
                    ji[(irow + i, kw + 2)] = WHEEL_FRICTION;
                }
            }
        }
        let erow = 5 * l.contacts;
        for i in 0..3 {
            ce[erow + i] = force[i];
            ce[erow + 3 + i] = moment[i];
        }
        if jac {
            je.view_mut((erow, 0), (3, n)).copy_from(&jforce);
            je.view_mut((erow + 3, 0), (3, n)).copy_from(&jmoment);
        }

        // Distances.
        let poses: Vec<Transform> = self
            .shapes
            .iter()
            .map(|s| {
                dynamics::frame_placement(&self.model, &self.data, s.frame).compose(&s.placement)
            })
            .collect();
        let drow = 2 * l.contacts + 12;
        for (i, (pair, clearance)) in self.pairs.iter().enumerate() {
            il[drow + i] = *clearance;
            let (sa, pa, other) = match *pair {
                Pair::Env(s, o) => (
                    s,
                    poses[s],
                    (None, &self.obstacles[o].shape, self.obstacles[o].pose),
                ),
                Pair::SelfPair(a, b) => (a, poses[a], (Some(b), &self.shapes[b].shape, poses[b])),
            };
            let lower = distance_lower_bound(&self.shapes[sa].shape, &pa, other.1, &other.2);
            if lower > clearance + BROAD_PHASE {
                ci[drow + i] = lower;
                continue;
            }
            let prox = distance(&self.shapes[sa].shape, &pa, other.1, &other.2);
            ci[drow + i] = prox.distance;
            if jac {
                let frame_a = self.shapes[sa].frame;
                let ja = self.frame_jac(frame_a, theta);
                let oa = dynamics::frame_placement(&self.model, &self.data, frame_a).translation;
                let jpa = point_jac(&ja, &(prox.point_a.coords - oa));
                let mut g = -(prox.normal.transpose() * jpa);
                if let Some(b) = other.0 {
                    let frame_b = self.shapes[b].frame;
                    let jb = self.frame_jac(frame_b, theta);
                    let ob =
                        dynamics::frame_placement(&self.model, &self.data, frame_b).translation;
                    let jpb = point_jac(&jb, &(prox.point_b.coords - ob));
                    g += prox.normal.transpose() * jpb;
                }
                ji.view_mut((drow + i, 0), (1, nr)).copy_from(&g);
            }
        }
        Eval {
            cost,
            residual,
            jr,
            ce,
            je,
            ci,
            ji,
            il,
            iu,
        }
    }
}

/// The model configuration of x (planar root [x y cos θ sin θ], then the joints).
pub fn config_of(model: &Model, x: &DVector<f64>) -> DVector<f64> {
    let mut q = DVector::zeros(model.nq);
    q[0] = x[0];
    q[1] = x[1];
    q[2] = x[2].cos();
    q[3] = x[2].sin();
    for i in 3..model.nv {
        q[i + 1] = x[i];
    }
    q
}

/// Rotation about z by θ.
pub fn rot_z(theta: f64) -> Matrix3<f64> {
    let (s, c) = theta.sin_cos();
    Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0)
}

/// Turns the base columns of a Jacobian in the planar velocity (base-frame vx, vy) into world
/// x, y: ṗ = J[:, 0..2] Rᵀ (ẋ, ẏ).
fn base_to_world(j: &mut DMatrix<f64>, theta: f64) {
    let (s, c) = theta.sin_cos();
    for r in 0..j.nrows() {
        let (a, b) = (j[(r, 0)], j[(r, 1)]);
        j[(r, 0)] = a * c - b * s;
        j[(r, 1)] = a * s + b * c;
    }
}

fn base_to_world3(j: &mut DMatrix<f64>, theta: f64) {
    base_to_world(j, theta)
}

/// The linear Jacobian of the point at offset `r` (world axes) from the frame origin.
fn point_jac(j6: &DMatrix<f64>, r: &Vector3<f64>) -> DMatrix<f64> {
    let lin = j6.rows(0, 3) - skew(r) * j6.rows(3, 3);
    DMatrix::from_iterator(3, j6.ncols(), lin.iter().copied())
}

/// The contact frame of a surface point (t₁ along ∂S/∂u, n outward, t₂ = n × t₁) and its
/// derivatives with respect to u and v (index 0: u, 1: v).
#[derive(Debug, Clone)]
pub struct SurfaceFrame {
    /// Unit tangent along u.
    pub t1: Vector3<f64>,
    /// n × t₁.
    pub t2: Vector3<f64>,
    /// Unit normal (∂S/∂u × ∂S/∂v).
    pub n: Vector3<f64>,
    /// ∂t₁/∂u, ∂t₁/∂v.
    pub dt1: [Vector3<f64>; 2],
    /// ∂t₂/∂u, ∂t₂/∂v.
    pub dt2: [Vector3<f64>; 2],
    /// ∂n/∂u, ∂n/∂v.
    pub dn: [Vector3<f64>; 2],
}

impl SurfaceFrame {
    /// The frame at a surface point with its second derivatives.
    pub fn new(sp: &crate::bspline::SurfacePoint) -> SurfaceFrame {
        let big_n = sp.du.cross(&sp.dv);
        let ln = big_n.norm();
        let n = big_n / ln;
        let pn = (Matrix3::identity() - n * n.transpose()) / ln;
        let dn_u = pn * (sp.duu.cross(&sp.dv) + sp.du.cross(&sp.duv));
        let dn_v = pn * (sp.duv.cross(&sp.dv) + sp.du.cross(&sp.dvv));
        let lu = sp.du.norm();
        let t1 = sp.du / lu;
        let pt = (Matrix3::identity() - t1 * t1.transpose()) / lu;
        let dt1_u = pt * sp.duu;
        let dt1_v = pt * sp.duv;
        let t2 = n.cross(&t1);
        SurfaceFrame {
            t1,
            t2,
            n,
            dt1: [dt1_u, dt1_v],
            dt2: [
                dn_u.cross(&t1) + n.cross(&dt1_u),
                dn_v.cross(&t1) + n.cross(&dt1_v),
            ],
            dn: [dn_u, dn_v],
        }
    }
}

/// Signed distance of (u, v) to a closed polygon (positive inside) and its gradient.
pub fn trim_distance(poly: &[Vector2<f64>], u: f64, v: f64) -> (f64, Vector2<f64>) {
    let p = Vector2::new(u, v);
    let mut best = (f64::INFINITY, Vector2::zeros());
    let mut inside = false;
    let m = poly.len();
    for k in 0..m {
        let (a, b) = (poly[k], poly[(k + 1) % m]);
        if (a.y > v) != (b.y > v) {
            let xc = a.x + (v - a.y) * (b.x - a.x) / (b.y - a.y);
            if u < xc {
                inside = !inside;
            }
        }
        let ab = b - a;
        let t = ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0);
        let c = a + ab * t;
        let d = (p - c).norm();
        if d < best.0 {
            best = (
                d,
                if d > 0.0 {
                    (p - c) / d
                } else {
                    Vector2::zeros()
                },
            );
        }
    }
    // Inside, the distance grows away from the nearest edge point c, along (p − c)/|p − c|.
    if inside {
        (best.0, best.1)
    } else {
        (-best.0, -best.1)
    }
}
