//! Collision avoidance between convex shapes: a distance velocity damper per pair.
//!
//! One instance keeps pairs of shapes apart: shapes of one robot (self-collision), of two
//! robots (robot–human), or a robot's shapes and static shapes of the environment given in
//! the configuration (the chair of the pHRI scenario). A pair is inactive while its
//! distance `d` is at least its interaction distance `d_i`. Inside, with `n` the unit normal
//! from the first shape to the second, `p_a`, `p_b` the witness points and `J_a`, `J_b`
//! their linear Jacobians, `ḋ = nᵀ(J_b − J_a) q̇` and the next-step rate
//! `ḋ + dt (nᵀ(J_b − J_a) q̈ + nᵀ(J̇_b − J̇_a) q̇)` must stay above the damper
//! `−ξ (d − d_s)/(d_i − d_s)` (mc_rtc's distance constraint), which reaches zero at the
//! security distance `d_s`. Two inequality rows per active pair, the damper and a hard
//! bound (mc_rtc has only the first):
//!
//! ```text
//! nᵀ(J_b − J_a) q̈ ≥ (−ξ (d − d_s)/(d_i − d_s) − ḋ)/dt − nᵀ(J̇_b q̇ − J̇_a q̇)
//! ∇d_free · q̈     ≥ (d_s + ρ (d − d_s) − d_free)/(½ dt²)
//! ```
//!
//! The second row is a hard bound on the distance after the controller's integration step
//! (`q ⊕ (q̇ dt + ½ q̈ dt²)`): `d' − d_f ≥ ρ (d − d_f)` with the floor
//! `d_f = d_s + μ (d_i − d_s)`, i.e. at most the fraction `1 − ρ` of the gap above the floor
//! is closed per step (ρ = [`CollisionConstraint::gap_retention`], ½; μ =
//! [`CollisionConstraint::prediction_margin`], 0.02). `d'` is predicted as
//! `d_free + ½ dt² ∇d_free · q̈`, where `d_free` is the distance measured at the
//! configurations `q ⊕ q̇ dt` the robots reach with zero acceleration, and `∇d_free` its
//! gradient there (`n_freeᵀ(J_b − J_a)` at those witness points). Measuring the free motion
//! (forward kinematics and Jacobians per robot, shared by every constraint of the step through
//! [`crate::qp::free_motion`], one more distance query per pair) instead of
//! the Taylor term `nᵀ(J̇_b − J̇_a)q̇` matters: that term leaves out the normal's rotation and
//! the witness points' sliding, ~1e-4 m per step for shapes sliding past each other at
//! ~1 m/s, and a gradient taken at the current state misses q̇·q̈ cross terms. What is left
//! is second order in `½ q̈ dt²` (~1e-5 m at 12 ms for stiff posture gains), which the floor
//! μ (d_i − d_s) (0.8 mm for 5 cm / 1 cm) absorbs. The damper alone lets a fast pair through
//! when `ξ dt > d_i − d_s` (at 12 ms and `d_i − d_s` = 2 cm, any ξ > 1.7 m/s), so the hard
//! bound is what makes "never closer than `d_s`" hold in discrete time. A pair is also
//! activated before it enters its zone when `d_free` or its two-step extrapolation
//! `2 d_free − d` is inside, so fast pairs are caught in time. Validated by the property
//! test in `tests/constraints.rs` for posture stiffness up to 400 at 5 and 12 ms; at 12 ms
//! with stiffness ~1000 (ω dt > 0.35, outside any sane tuning) the second-order error
//! exceeds the floor and the distance can dip below `d_s` by a fraction of a millimetre.
//!
//! Observed robots (`control = "observed"`, e.g. the person): either robot of the constraint
//! may be one. It has no QP columns, so its witness point's velocity `nᵀ J_b q̇_b` (from its
//! measured state) is a known part of `ḋ`, its `J̇_b q̇_b` a known bias and its free motion
//! `q_b ⊕ q̇_b dt` is in `d_free`; only the controlled robot's variables are in the rows.
//!
//! Broad phase ([`CollisionConstraint::broad_phase`], on by default): before the exact
//! queries, a pair whose bounding spheres are more than `d_i` + 1 mm apart now, after the
//! free motion, and in the two-step extrapolation (the spheres' gap after the free motion
//! minus how far any point of either shape moves, see
//! [`crate::collision::max_displacement`]) would be skipped by the exact test as well, and
//! is skipped without it. Such a pair costs two sphere gaps instead of two parry queries;
//! its [`PairStatus::distance`] is then that lower bound.
//!
//! Automatic damping (`damping = 0`, the default): when a pair enters its zone, ξ is set
//! once from the approach speed, `ξ = (d_i − d_s)/(d − d_s) · max(−ḋ, 0) + offset` (so the
//! current speed is admissible), and kept until the pair leaves the zone.

use crate::collision::{distance, distance_lower_bound, max_displacement, Shape};
use crate::dynamics;
use crate::qp::constraint::{Constraint, ConstraintRows};
use crate::qp::free_motion::FreeMotionRobot;
use crate::qp::task::{QpContext, UpdateError};
use crate::robot::Robot;
use crate::spatial::Transform;
use nalgebra::{DMatrix, Point3, Vector3};

/// A pair of shapes kept apart, by name (`prefix*` matches every shape with that prefix).
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionPair {
    /// A shape of the constraint's robot.
    pub first: String,
    /// An environment shape, else a shape of `other_robot` (or of the robot itself).
    pub second: String,
    /// Interaction distance `d_i` (m): the pair is constrained below it.
    pub interaction: f64,
    /// Security distance `d_s` (m): the pair never gets closer.
    pub security: f64,
    /// Damping ξ (m/s); 0 for automatic damping.
    pub damping: f64,
}

impl CollisionPair {
    /// A pair with automatic damping.
    pub fn new(first: &str, second: &str, interaction: f64, security: f64) -> Self {
        Self {
            first: first.into(),
            second: second.into(),
            interaction,
            security,
            damping: 0.0,
        }
    }
}

/// A static shape of the environment.
#[derive(Clone, Debug)]
pub struct EnvironmentShape {
    /// Name used in pairs.
    pub name: String,
    /// The geometry.
    pub shape: Shape,
    /// World pose of the shape frame.
    pub pose: Transform,
}

/// How one pair was last seen (for monitors, logs and tests).
#[derive(Clone, Debug, PartialEq)]
pub struct PairStatus {
    /// First shape.
    pub first: String,
    /// Second shape.
    pub second: String,
    /// Signed distance at the last update (m); a lower bound when `culled`.
    pub distance: f64,
    /// The damping ξ in use (0 outside the zone with automatic damping).
    pub damping: f64,
    /// True if the pair had a row.
    pub active: bool,
    /// True if the broad phase skipped the pair: `distance` is then a lower bound (the
    /// bounding spheres' gap), more than the interaction distance.
    pub culled: bool,
}

/// The second shape of a resolved pair.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Second {
    /// Shape index in the other robot (`other = true`) or in the robot itself.
    Robot { other: bool, shape: usize },
    /// Index in `environment`.
    Environment(usize),
}

/// A pair with names expanded and indices found.
#[derive(Clone, Debug)]
struct Resolved {
    pair: CollisionPair,
    first: usize,
    second: Second,
    /// Automatic damping fixed on entering the zone (0 when outside).
    xi: f64,
}

/// Distance dampers between pairs of shapes (self, robot–robot and robot–environment).
#[derive(Clone, Debug)]
pub struct CollisionConstraint {
    name: String,
    robot: String,
    other_robot: Option<String>,
    /// Pairs by name.
    pub pairs: Vec<CollisionPair>,
    /// Also keep the robot module's self-collision pairs apart.
    pub self_collisions: bool,
    /// Static shapes pairs may name.
    pub environment: Vec<EnvironmentShape>,
    /// Offset added to the automatic damping (m/s, mc_rtc: 0.1).
    pub damping_offset: f64,
    /// Fraction of the gap above the hard bound's floor that must remain after one step
    /// (in [0, 1)).
    pub gap_retention: f64,
    /// Height of the hard bound's floor above `d_s`, as a fraction of `d_i − d_s`: room for
    /// the prediction's second-order error.
    pub prediction_margin: f64,
    /// Skip the exact distance of pairs whose bounding spheres are far beyond the
    /// interaction distance (true by default; the rows are the same either way).
    pub broad_phase: bool,
    resolved: Option<Vec<Resolved>>,
    status: Vec<PairStatus>,
    /// Buffers of `update` (free-motion kinematics, shape poses, rows).
    scratch: Scratch,
}

impl CollisionConstraint {
    /// Pairs within `robot` (none yet).
    pub fn new(name: &str, robot: &str) -> Self {
        Self {
            name: name.into(),
            robot: robot.into(),
            other_robot: None,
            pairs: Vec::new(),
            self_collisions: false,
            environment: Vec::new(),
            damping_offset: 0.1,
            gap_retention: 0.5,
            prediction_margin: 0.02,
            broad_phase: true,
            resolved: None,
            status: Vec::new(),
            scratch: Scratch::default(),
        }
    }

    /// Second shapes of pairs are looked up in `other` (after the environment).
    pub fn with_other_robot(mut self, other: &str) -> Self {
        self.other_robot = Some(other.into());
        self.resolved = None;
        self
    }

    /// Adds a pair.
    pub fn with_pair(mut self, pair: CollisionPair) -> Self {
        self.pairs.push(pair);
        self.resolved = None;
        self
    }

    /// Adds a static environment shape.
    pub fn with_environment(mut self, shape: EnvironmentShape) -> Self {
        self.environment.push(shape);
        self.resolved = None;
        self
    }

    /// Also keeps the module's self-collision pairs apart.
    pub fn with_self_collisions(mut self) -> Self {
        self.self_collisions = true;
        self.resolved = None;
        self
    }

    /// The robot whose shapes are the pairs' first shapes.
    pub fn robot(&self) -> &str {
        &self.robot
    }

    /// Every resolved pair as seen at the last update.
    pub fn status(&self) -> &[PairStatus] {
        &self.status
    }

    /// The smallest distance over every pair at the last update (∞ without pairs); a lower
    /// bound when every pair was culled by the broad phase.
    pub fn min_distance(&self) -> f64 {
        self.status
            .iter()
            .map(|s| s.distance)
            .fold(f64::INFINITY, f64::min)
    }

    fn error(&self, message: String) -> UpdateError {
        UpdateError::constraint(&self.name, message)
    }

    /// Expands wildcards and finds every shape.
    fn resolve(&self, robot: &Robot, other: Option<&Robot>) -> Result<Vec<Resolved>, UpdateError> {
        let matches = |r: &Robot, pattern: &str| -> Vec<usize> {
            match pattern.strip_suffix('*') {
                Some(prefix) => (0..r.shapes.len())
                    .filter(|&i| r.shapes[i].name.starts_with(prefix))
                    .collect(),
                None => (0..r.shapes.len())
                    .filter(|&i| r.shapes[i].name == pattern)
                    .collect(),
            }
        };
        let mut requested: Vec<(CollisionPair, bool)> =
            self.pairs.iter().map(|p| (p.clone(), true)).collect();
        if self.self_collisions {
            requested.extend(robot.self_collisions.iter().map(|p| {
                let pair = CollisionPair::new(
                    &p.first,
                    &p.second,
                    p.interaction_distance,
                    p.security_distance,
                );
                (pair, false)
            }));
        }
        let mut out = Vec::new();
        for (pair, may_use_other) in requested {
            if !(pair.interaction > pair.security && pair.security >= 0.0) {
                return Err(self.error(format!(
                    "pair {}/{}: need interaction > security ≥ 0, found {} and {}",
                    pair.first, pair.second, pair.interaction, pair.security
                )));
            }
            let firsts = matches(robot, &pair.first);
            if firsts.is_empty() {
                return Err(self.error(format!(
                    "robot '{}' has no shape matching '{}'",
                    robot.name, pair.first
                )));
            }
            let env: Vec<usize> = (0..self.environment.len())
                .filter(|&i| match pair.second.strip_suffix('*') {
                    Some(prefix) => self.environment[i].name.starts_with(prefix),
                    None => self.environment[i].name == pair.second,
                })
                .collect();
            let (other_robot, is_other) = match (may_use_other, other) {
                (true, Some(o)) => (o, true),
                _ => (robot, false),
            };
            let robot_seconds = matches(other_robot, &pair.second);
            if !env.is_empty() && !robot_seconds.is_empty() {
                return Err(self.error(format!(
                    "'{}' names both an environment shape and a shape of robot '{}'",
                    pair.second, other_robot.name
                )));
            }
            let seconds: Vec<Second> = if env.is_empty() {
                robot_seconds
                    .into_iter()
                    .map(|shape| Second::Robot {
                        other: is_other,
                        shape,
                    })
                    .collect()
            } else {
                env.into_iter().map(Second::Environment).collect()
            };
            if seconds.is_empty() {
                return Err(self.error(format!(
                    "no environment shape nor shape of robot '{}' matches '{}'",
                    other_robot.name, pair.second
                )));
            }
            for &a in &firsts {
                for &b in &seconds {
                    if let Second::Robot {
                        other: false,
                        shape,
                    } = b
                    {
                        // Shapes on one rigid body keep their distance.
                        let body = |s: usize| robot.model.frames[robot.shapes[s].frame].body;
                        if shape == a || body(shape) == body(a) {
                            continue;
                        }
                    }
                    let mut p = pair.clone();
                    p.first = robot.shapes[a].name.clone();
                    p.second = match b {
                        Second::Robot { other: true, shape } => {
                            other_robot.shapes[shape].name.clone()
                        }
                        Second::Robot {
                            other: false,
                            shape,
                        } => robot.shapes[shape].name.clone(),
                        Second::Environment(i) => self.environment[i].name.clone(),
                    };
                    out.push(Resolved {
                        pair: p,
                        first: a,
                        second: b,
                        xi: 0.0,
                    });
                }
            }
        }
        Ok(out)
    }
}

/// A witness point on a robot: its 6 × nv point Jacobian into `jac` (linear rows first, the
/// rows a gradient reads) and its bias acceleration `J̇q̇`.
fn witness(
    robot: &Robot,
    frame: usize,
    point: &Point3<f64>,
    jac: &mut DMatrix<f64>,
) -> Vector3<f64> {
    let offset = Transform::from_translation(
        robot
            .frame_pose(frame)
            .inverse_transform_point(&point.coords),
    );
    fit(jac, robot.model.nv);
    robot.point_jacobian(frame, &offset, jac);
    let b = robot.point_bias_acceleration(frame, &offset);
    Vector3::new(b[0], b[1], b[2])
}

/// Linear Jacobian of a world point attached to `frame`, from kinematics in `data`
/// (placements and joint Jacobians), into the first three rows of `jac` (6 × nv).
fn point_jacobian_in(
    model: &crate::model::Model,
    data: &dynamics::Data,
    frame: usize,
    point: &Point3<f64>,
    jac: &mut DMatrix<f64>,
) {
    fit(jac, model.nv);
    dynamics::frame_jacobian(model, data, frame, jac);
    let r = point.coords - dynamics::frame_placement(model, data, frame).translation;
    for c in 0..model.nv {
        let w = Vector3::new(jac[(3, c)], jac[(4, c)], jac[(5, c)]);
        let dv = w.cross(&r);
        for k in 0..3 {
            jac[(k, c)] += dv[k];
        }
    }
}

/// Makes `jac` 6 × `nv` (a no-op once sized: the buffers live in the constraint).
fn fit(jac: &mut DMatrix<f64>, nv: usize) {
    if jac.shape() != (6, nv) {
        *jac = DMatrix::zeros(6, nv);
    }
}

/// Adds `sign · nᵀ J` (J the first three rows of `j`) into `row` at robot `r`'s columns.
fn add_gradient(
    row: &mut [f64],
    ctx: &QpContext,
    r: usize,
    j: &DMatrix<f64>,
    n: &Vector3<f64>,
    sign: f64,
) {
    for (k, c) in ctx.layout.robot(r).enumerate() {
        let g = j[(0, k)] * n[0] + j[(1, k)] * n[1] + j[(2, k)] * n[2];
        row[c] += sign * g;
    }
}

/// `n · (J v)` for J the first three rows of `j`: the witness point's velocity along `n`.
fn normal_rate(j: &DMatrix<f64>, v: &nalgebra::DVector<f64>, n: &Vector3<f64>) -> f64 {
    let mut jv = Vector3::zeros();
    for c in 0..v.len() {
        for k in 0..3 {
            jv[k] += j[(k, c)] * v[c];
        }
    }
    n.dot(&jv)
}

/// Euclidean norm of a row.
fn row_norm(row: &[f64]) -> f64 {
    row.iter().map(|x| x * x).sum::<f64>().sqrt()
}

impl Constraint for CollisionConstraint {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        "collision"
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut ConstraintRows) -> Result<(), UpdateError> {
        // Either robot may be observed: its motion then enters as a known term.
        let ra = ctx
            .any_robot_index(&self.robot)
            .ok_or_else(|| self.error(format!("no robot named '{}'", self.robot)))?;
        let rb = match &self.other_robot {
            Some(o) => Some(
                ctx.any_robot_index(o)
                    .ok_or_else(|| self.error(format!("no robot named '{o}'")))?,
            ),
            None => None,
        };
        if self.resolved.is_none() {
            let resolved = self.resolve(&ctx.robots[ra], rb.map(|r| &ctx.robots[r]))?;
            self.status = resolved
                .iter()
                .map(|p| PairStatus {
                    first: p.pair.first.clone(),
                    second: p.pair.second.clone(),
                    distance: f64::INFINITY,
                    damping: 0.0,
                    active: false,
                    culled: false,
                })
                .collect();
            self.resolved = Some(resolved);
        }
        let mut resolved = self.resolved.take().unwrap_or_default();
        // Placements of the robots after one step at zero acceleration, `q ⊕ q̇ dt`, shared
        // with the step's other constraints; their Jacobians only once a pair needs them
        // (`pair_rows`).
        let mut free = ctx
            .free_motion
            .robots(ctx.robots, std::iter::once(ra).chain(rb), ctx.dt);
        let mut scratch = std::mem::take(&mut self.scratch);
        scratch
            .robots
            .retain(|s| s.robot == ra || Some(s.robot) == rb);
        for r in std::iter::once(ra).chain(rb) {
            let robot = &ctx.robots[r];
            let k = match scratch.robots.iter().position(|s| s.robot == r) {
                Some(k) => k,
                None => {
                    scratch.robots.push(RobotScratch::new(r, robot));
                    scratch.robots.len() - 1
                }
            };
            let s = &mut scratch.robots[k];
            if s.jac.ncols() != robot.model.nv {
                *s = RobotScratch::new(r, robot);
            }
            s.poses.clear();
            s.poses.resize(robot.shapes.len(), None);
        }
        let result = self.pair_rows(ctx, rows, &mut resolved, &mut scratch, &mut free, (ra, rb));
        self.resolved = Some(resolved);
        self.scratch = scratch;
        result
    }
}

/// Per-robot buffers of one update, kept between steps so that a step allocates nothing.
#[derive(Clone, Debug)]
struct RobotScratch {
    /// Index of the robot in the context.
    robot: usize,
    /// Per shape, its world pose now and after the free motion, once a pair asked for it
    /// (a shape is in many pairs).
    poses: Vec<Option<(Transform, Transform)>>,
    /// A 6 × nv point Jacobian.
    jac: DMatrix<f64>,
}

impl RobotScratch {
    fn new(r: usize, robot: &Robot) -> Self {
        Self {
            robot: r,
            poses: Vec::new(),
            jac: DMatrix::zeros(6, robot.model.nv),
        }
    }
}

/// Buffers of [`CollisionConstraint::update`].
#[derive(Clone, Debug, Default)]
struct Scratch {
    /// The constraint's robot and the other robot (if any).
    robots: Vec<RobotScratch>,
    /// The two rows of a pair and the stacked joint velocities (QP width).
    damper_row: Vec<f64>,
    hard_row: Vec<f64>,
    qdot: Vec<f64>,
}

impl Scratch {
    /// Index of robot `r` in `robots` (set up by `update` for both robots of the constraint).
    fn of(&self, r: usize) -> usize {
        self.robots
            .iter()
            .position(|s| s.robot == r)
            .expect("scratch of every pair's robot")
    }

    /// World poses (now, after the free motion) of shape `shape` of robot `r`.
    fn poses(
        &mut self,
        ctx: &QpContext,
        free: &[FreeMotionRobot],
        r: usize,
        shape: usize,
    ) -> (Transform, Transform) {
        let k = self.of(r);
        let s = &mut self.robots[k];
        if let Some(p) = s.poses[shape] {
            return p;
        }
        let robot = &ctx.robots[r];
        let sh = &robot.shapes[shape];
        let now = robot.frame_pose(sh.frame).compose(&sh.placement);
        let later = dynamics::frame_placement(&robot.model, free[r].data(), sh.frame)
            .compose(&sh.placement);
        s.poses[shape] = Some((now, later));
        (now, later)
    }
}

/// Clearance (m) above the interaction distance that the broad phase requires before it
/// skips a pair: the exact query may report a distance up to ~2e-5 m off (a cylinder's
/// round side, see [`crate::collision::Proximity`]), so a pair within 1 mm of the bound
/// always gets the exact test and the culled constraint keeps the same rows.
const CULL_MARGIN: f64 = 1e-3;

impl CollisionConstraint {
    /// The rows of every active pair (see the module documentation).
    fn pair_rows(
        &mut self,
        ctx: &QpContext,
        rows: &mut ConstraintRows,
        resolved: &mut [Resolved],
        scratch: &mut Scratch,
        fm: &mut [FreeMotionRobot],
        (ra, rb): (usize, Option<usize>),
    ) -> Result<(), UpdateError> {
        let dt = ctx.dt;
        let n_vars = ctx.layout.len();
        let robot_a = &ctx.robots[ra];
        for (pair, status) in resolved.iter_mut().zip(self.status.iter_mut()) {
            let sa = &robot_a.shapes[pair.first];
            // The second shape: robot index, frame and shape index, or a static pose.
            let (shape_b, body_b, static_pose) = match pair.second {
                Second::Robot { other, shape } => {
                    let r = if other { rb.unwrap_or(ra) } else { ra };
                    let s = &ctx.robots[r].shapes[shape];
                    (&s.shape, Some((r, s.frame, shape)), None)
                }
                Second::Environment(i) => {
                    let e = &self.environment[i];
                    (&e.shape, None, Some(e.pose))
                }
            };
            let (pose_a_now, pose_a_later) = scratch.poses(ctx, fm, ra, pair.first);
            let (pose_b_now, pose_b_later) = match body_b {
                Some((r, _, shape)) => scratch.poses(ctx, fm, r, shape),
                None => {
                    let p = static_pose.unwrap_or_default();
                    (p, p)
                }
            };
            let (di, ds) = (pair.pair.interaction, pair.pair.security);
            status.active = false;
            status.culled = false;
            // Broad phase: bounding spheres far enough apart, now, after the free motion and
            // in the two-step extrapolation `2 d_free − d = d_free − (d − d_free)`, whose
            // change `d − d_free` is at most how far the shapes' points move, mean the exact
            // test below would skip the pair too.
            if self.broad_phase {
                let clear = di + CULL_MARGIN;
                let lb = distance_lower_bound(&sa.shape, &pose_a_now, shape_b, &pose_b_now);
                if lb >= clear {
                    let lb_free =
                        distance_lower_bound(&sa.shape, &pose_a_later, shape_b, &pose_b_later);
                    let moved = max_displacement(&sa.shape, &pose_a_now, &pose_a_later)
                        + max_displacement(shape_b, &pose_b_now, &pose_b_later);
                    if lb_free >= clear && lb_free - moved >= clear {
                        pair.xi = 0.0;
                        status.distance = lb;
                        status.damping = 0.0;
                        status.culled = true;
                        continue;
                    }
                }
            }
            let prox = distance(&sa.shape, &pose_a_now, shape_b, &pose_b_now);
            let free = distance(&sa.shape, &pose_a_later, shape_b, &pose_b_later);
            let (d, d_free) = (prox.distance, free.distance);
            status.distance = d;
            status.damping = pair.xi;
            // A pair still outside its zone but closing in fast could cross it within a
            // step or two: constrain it now so the hard bound gets a chance to act.
            if d >= di && d_free >= di && 2.0 * d_free - d >= di {
                pair.xi = 0.0;
                status.damping = 0.0;
                continue;
            }
            // Damper row, at the current state. An observed robot has no columns: its
            // witness point's velocity goes into ḋ as a known term instead.
            let n = prox.normal;
            let ka = scratch.of(ra);
            let kb = body_b.map(|(r, _, _)| scratch.of(r));
            let damper_row = &mut scratch.damper_row;
            damper_row.clear();
            damper_row.resize(n_vars, 0.0);
            let mut observed_rate = 0.0;
            let jac = &mut scratch.robots[ka].jac;
            let ba = witness(robot_a, sa.frame, &prox.point_a, jac);
            add_gradient(damper_row, ctx, ra, jac, &n, -1.0);
            if robot_a.is_observed() {
                observed_rate -= normal_rate(jac, &robot_a.v, &n);
            }
            let bb = match body_b {
                Some((r, frame, _)) => {
                    let robot_b = &ctx.robots[r];
                    let jac = &mut scratch.robots[kb.expect("the second robot's scratch")].jac;
                    let bb = witness(robot_b, frame, &prox.point_b, jac);
                    add_gradient(damper_row, ctx, r, jac, &n, 1.0);
                    if robot_b.is_observed() {
                        observed_rate += normal_rate(jac, &robot_b.v, &n);
                    }
                    bb
                }
                None => Vector3::zeros(),
            };
            let bias = n.dot(&(bb - ba));
            let qdot = &mut scratch.qdot;
            qdot.clear();
            qdot.resize(n_vars, 0.0);
            for r in std::iter::once(ra).chain(body_b.map(|b| b.0)) {
                if !ctx.robots[r].is_observed() {
                    let start = ctx.layout.robot(r).start;
                    let v = &ctx.robots[r].v;
                    qdot[start..start + v.len()].copy_from_slice(v.as_slice());
                }
            }
            let d_dot: f64 = damper_row
                .iter()
                .zip(qdot.iter())
                .map(|(g, v)| g * v)
                .sum::<f64>()
                + observed_rate;
            if pair.pair.damping > 0.0 {
                pair.xi = pair.pair.damping;
            } else if pair.xi == 0.0 {
                let approach = (-d_dot).max(0.0);
                // Inside the security distance already: the border's ratio (1), not a blow-up.
                let ratio = if d > ds { (di - ds) / (d - ds) } else { 1.0 };
                pair.xi = ratio * approach + self.damping_offset;
            }
            status.damping = pair.xi;
            // Hard row: the distance's gradient at the free-motion configuration, where the
            // acceleration's ½ q̈ dt² displacement starts from. An observed robot's free
            // motion is already in `d_free`.
            let nf = free.normal;
            let hard_row = &mut scratch.hard_row;
            hard_row.clear();
            hard_row.resize(n_vars, 0.0);
            for (r, frame, point, sign) in std::iter::once((ra, sa.frame, free.point_a, -1.0))
                .chain(body_b.map(|(r, frame, _)| (r, frame, free.point_b, 1.0)))
            {
                let robot = &ctx.robots[r];
                if robot.is_observed() {
                    continue;
                }
                let k = if r == ra {
                    ka
                } else {
                    kb.expect("the second robot's scratch")
                };
                let f = &mut scratch.robots[k];
                let future = fm[r].data_with_jacobians();
                point_jacobian_in(&robot.model, future, frame, &point, &mut f.jac);
                add_gradient(hard_row, ctx, r, &f.jac, &nf, sign);
            }
            let damper = (-pair.xi * (d - ds) / (di - ds) - d_dot) / dt - bias;
            let floor = ds + self.prediction_margin * (di - ds);
            let hard = (floor + self.gap_retention * (d - floor) - d_free) / (0.5 * dt * dt);
            if !damper.is_finite() || !hard.is_finite() {
                return Err(UpdateError::constraint(
                    &self.name,
                    format!("pair {}/{}: non-finite row", status.first, status.second),
                ));
            }
            // Rows no robot can act on (a singular configuration, or only observed robots)
            // would only make the QP infeasible: they are left out.
            for (row, lower) in [(&scratch.damper_row, damper), (&scratch.hard_row, hard)] {
                if row_norm(row) > 1e-9 {
                    rows.inequality(lower, f64::INFINITY).copy_from_slice(row);
                    status.active = true;
                }
            }
        }
        Ok(())
    }
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.constraint::<CollisionConstraint>();
}
