//! Bounds on the 6-D velocity of a frame of a robot (mc_rtc's `BoundedSpeedConstr`).
//!
//! The twist `V = [v; ω]` of a frame (a link, or a surface), in world axes or in the frame's
//! own axes, must stay within `[lower, upper]` on the selected components after the step:
//!
//! ```text
//! lower ≤ V + dt (J q̈ + J̇q̇) ≤ upper
//! ```
//!
//! one two-sided row per selected component (an equality when `lower = upper`, mc_rtc's
//! `speed` form). In frame axes `J̇q̇` includes the rotation of the axes (`−ω × v`). Pepper's
//! base uses it on `base_link` with `|v_x|, |v_y| ≤ 0.1 m/s` and `|ω_z| ≤ 0.5 rad/s`.
//! Components are ordered linear first (tact's convention), unlike mc_rtc.

use crate::qp::constraint::{Constraint, ConstraintRows};
use crate::qp::task::{QpContext, UpdateError};
use crate::spatial::Transform;
use nalgebra::{DMatrix, Vector3, Vector6};

/// Which frame's velocity is bounded.
#[derive(Clone, Debug, PartialEq)]
pub enum SpeedFrame {
    /// A link (frame) of the model, at its origin.
    Link(String),
    /// A surface of the robot, at its frame.
    Surface(String),
}

/// Bounds on a frame's twist.
#[derive(Clone, Debug)]
pub struct BoundedSpeedConstraint {
    name: String,
    robot: String,
    frame: SpeedFrame,
    /// Lower bounds `[v; ω]` (−∞: none).
    pub lower: [f64; 6],
    /// Upper bounds `[v; ω]` (+∞: none).
    pub upper: [f64; 6],
    /// True: the twist is expressed in the frame's own axes; false: world axes.
    pub local: bool,
    /// The point Jacobian (6 × nv), kept between steps.
    jac: DMatrix<f64>,
}

impl BoundedSpeedConstraint {
    /// Bounds `|V_i| ≤ limit_i` of `frame` of `robot`, world axes.
    pub fn new(name: &str, robot: &str, frame: SpeedFrame, limit: [f64; 6]) -> Self {
        Self {
            name: name.into(),
            robot: robot.into(),
            frame,
            lower: limit.map(|x| -x),
            upper: limit,
            local: false,
            jac: DMatrix::zeros(0, 0),
        }
    }

    /// Expresses the twist in the frame's own axes.
    pub fn in_frame_axes(mut self) -> Self {
        self.local = true;
        self
    }

    fn error(&self, message: String) -> UpdateError {
        UpdateError::constraint(&self.name, message)
    }
}

impl Constraint for BoundedSpeedConstraint {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        "bounded_speed"
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut ConstraintRows) -> Result<(), UpdateError> {
        let r = ctx
            .robot_index(&self.robot)
            .ok_or_else(|| self.error(format!("no robot named '{}'", self.robot)))?;
        let robot = &ctx.robots[r];
        let (frame, offset) = match &self.frame {
            SpeedFrame::Link(l) => (
                robot.frame(l).ok_or_else(|| {
                    self.error(format!("robot '{}' has no frame '{l}'", self.robot))
                })?,
                Transform::identity(),
            ),
            SpeedFrame::Surface(s) => {
                let s = robot.surface(s).ok_or_else(|| {
                    self.error(format!("robot '{}' has no surface '{s}'", self.robot))
                })?;
                (s.frame, s.surface.placement)
            }
        };
        if self.jac.shape() != (6, robot.model.nv) {
            self.jac = DMatrix::zeros(6, robot.model.nv);
        }
        let j = &mut self.jac;
        robot.point_jacobian(frame, &offset, j);
        let mut v = robot.point_velocity(frame, &offset);
        let mut b = robot.point_bias_acceleration(frame, &offset);
        if self.local {
            let rot = robot.frame_pose(frame).compose(&offset).rotation;
            let rt = rot.transpose();
            let lin = Vector3::new(v[0], v[1], v[2]);
            let ang = Vector3::new(v[3], v[4], v[5]);
            // d/dt (Rᵀ v) = Rᵀ (v̇ − ω × v).
            let b_lin = rt * (Vector3::new(b[0], b[1], b[2]) - ang.cross(&lin));
            let b_ang = rt * Vector3::new(b[3], b[4], b[5]);
            let (l, a) = (rt * lin, rt * ang);
            v = Vector6::new(l.x, l.y, l.z, a.x, a.y, a.z);
            b = Vector6::new(b_lin.x, b_lin.y, b_lin.z, b_ang.x, b_ang.y, b_ang.z);
            // Rᵀ J, column by column in place.
            for c in 0..j.ncols() {
                let jl = rt * Vector3::new(j[(0, c)], j[(1, c)], j[(2, c)]);
                let ja = rt * Vector3::new(j[(3, c)], j[(4, c)], j[(5, c)]);
                for k in 0..3 {
                    j[(k, c)] = jl[k];
                    j[(k + 3, c)] = ja[k];
                }
            }
        }
        let cols = ctx.layout.robot(r);
        let dt = ctx.dt;
        for i in 0..6 {
            let (lo, hi) = (self.lower[i], self.upper[i]);
            if lo == f64::NEG_INFINITY && hi == f64::INFINITY {
                continue;
            }
            // Bounds on J q̈: (bound − V)/dt − J̇q̇.
            let lo = (lo - v[i]) / dt - b[i];
            let hi = (hi - v[i]) / dt - b[i];
            let row = if lo == hi {
                rows.equality(lo)
            } else {
                rows.inequality(lo, hi)
            };
            for (k, c) in cols.clone().enumerate() {
                row[c] = j[(i, k)];
            }
        }
        Ok(())
    }
}

/// Builds a bounded-speed constraint from TOML: `robot`, `frame` (a link) or `surface`,
/// `lower` / `upper` (6 numbers `[v; ω]`, ±inf allowed) or `speed` (6 numbers, equality),
/// `dof` (6 numbers, 0 frees a component; default all 1), `axes` (`world` or `frame`).
fn from_config(
    name: &str,
    table: &toml::Table,
) -> Result<Box<dyn Constraint>, crate::config::ConfigError> {
    let c = crate::config::Config::new(format!("constraint '{name}'"), table);
    c.check_keys(&[
        "type", "robot", "frame", "surface", "lower", "upper", "speed", "dof", "axes",
    ])?;
    let frame = match (c.opt_str("frame")?, c.opt_str("surface")?) {
        (Some(f), None) => SpeedFrame::Link(f.into()),
        (None, Some(s)) => SpeedFrame::Surface(s.into()),
        _ => return Err(c.error("frame", "give exactly one of `frame` and `surface`")),
    };
    let arr = |key: &str| -> Result<Option<[f64; 6]>, crate::config::ConfigError> {
        // Speeds of a frame (m/s, rad/s), bounded like speed limits in either direction;
        // ±inf leaves a component unbounded.
        const SPEED: crate::config::Range =
            crate::config::Range::closed(-1e3, 1e3, "m/s or rad/s (or ±inf: unbounded)");
        let Some(v) = c.opt_f64_array(key, 6)? else {
            return Ok(None);
        };
        for (i, &x) in v.iter().enumerate() {
            if !x.is_infinite() {
                SPEED
                    .check(x)
                    .map_err(|m| c.error(&format!("{key}[{i}]"), m))?;
            }
        }
        Ok(Some(std::array::from_fn(|i| v[i])))
    };
    let (lower, upper) = match (arr("speed")?, arr("lower")?, arr("upper")?) {
        (Some(s), None, None) => (s, s),
        (None, lo, hi) if lo.is_some() || hi.is_some() => (
            lo.unwrap_or([f64::NEG_INFINITY; 6]),
            hi.unwrap_or([f64::INFINITY; 6]),
        ),
        _ => {
            return Err(c.error(
                "speed",
                "give `speed`, or `lower` and/or `upper` (not both forms)",
            ))
        }
    };
    let mut k = BoundedSpeedConstraint::new(name, c.str("robot")?, frame, [0.0; 6]);
    k.lower = lower;
    k.upper = upper;
    for i in 0..6 {
        if k.lower[i].is_nan() || k.upper[i].is_nan() || k.lower[i] > k.upper[i] {
            return Err(c.error("lower", format!("component {i}: need lower ≤ upper")));
        }
    }
    if let Some(dof) = c.opt_finite_array("dof", 6)? {
        for (i, d) in dof.iter().enumerate() {
            if *d == 0.0 {
                k.lower[i] = f64::NEG_INFINITY;
                k.upper[i] = f64::INFINITY;
            }
        }
    }
    k.local = match c.opt_str("axes")?.unwrap_or("world") {
        "world" => false,
        "frame" => true,
        other => {
            return Err(c.error(
                "axes",
                format!("expected `world` or `frame`, found '{other}'"),
            ))
        }
    };
    Ok(Box::new(k))
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.constraint_fn("bounded_speed", from_config);
}
