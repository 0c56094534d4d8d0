//! Gaze (image-based visual servoing): keep a point centred in a camera image.
//!
//! The camera frame is an optical frame (z forward, x right, y down). With
//! `p = (x, y, z)` the point in the camera frame, the task controls its normalised image
//! coordinates `s = (x/z, y/z)`: error `e = s* − s` (default `s* = 0`, the image centre).
//! For a point fixed in the world and the camera twist `(v_c, ω_c)` in camera axes,
//! `ṗ = −v_c + [p]× ω_c` and `ṡ = S ṗ` with `S = ∂s/∂p = [[1/z, 0, −x/z²], [0, 1/z, −y/z²]]`;
//! `S [−I, [p]×]` is the classical 2 × 6 interaction matrix `L_img` of an image point at
//! depth z. The Jacobian is `L_img` times the camera twist Jacobian in camera axes, and
//! `J̇q̇ = S p̈|q̈=0 − (2ż/z) ṡ`.

use schemars::JsonSchema;
use serde::Deserialize;

use super::common::{control_frame, ControlFrame, OffsetConfig};
use super::frame_target::ControlledPoint;
use crate::config::gains::{GainDefaults, GainsConfig};
use crate::config::typed::{bounds, Num};
use crate::config::ConfigError;
use crate::plugin::TaskType;
use crate::qp::task::{QpContext, Task, TaskGains, TaskRows, UpdateError};
use crate::spatial::{skew, Transform};
use nalgebra::{Matrix2x3, Vector2, Vector3};

/// Where the gazed point was last given.
#[derive(Clone, Copy, Debug, PartialEq)]
enum GazePoint {
    /// World coordinates.
    World(Vector3<f64>),
    /// Camera coordinates at the time it was set (a vision measurement); converted to the
    /// world with the camera pose of the next update, then treated as fixed in the world.
    Camera(Vector3<f64>),
}

/// Keeps a world point at a target image position of a camera frame (IBVS, mc_rtc's
/// `GazeTask`): `e = s* − (x/z, y/z)`, stiffness 2, weight 500.
#[derive(Clone, Debug)]
pub struct GazeTask {
    name: String,
    type_name: &'static str,
    /// The camera's point.
    camera: ControlledPoint,
    point: Option<GazePoint>,
    reference: Vector2<f64>,
    gains: TaskGains,
}

impl GazeTask {
    /// Keeps `point` (world) centred in `camera` (an optical frame) of `robot`.
    pub fn new(name: &str, robot: &str, camera: ControlFrame, point: Vector3<f64>) -> Self {
        Self {
            name: name.into(),
            type_name: "gaze",
            camera: ControlledPoint::new(robot, camera),
            point: Some(GazePoint::World(point)),
            reference: Vector2::zeros(),
            gains: TaskGains::new(2, 2.0, 500.0),
        }
    }

    /// Sets stiffness (damping 2√K) and weight.
    pub fn with_gains(mut self, stiffness: f64, weight: f64) -> Self {
        self.gains.set_stiffness(stiffness);
        self.gains.weight = weight;
        self
    }

    /// The camera sits at `offset` in the given frame.
    pub fn with_offset(mut self, offset: Transform) -> Self {
        self.camera.set_offset(offset);
        self
    }

    /// Restricts the task to these joints (mc_rtc's `selectActiveJoints`).
    pub fn with_joints(mut self, joints: &[&str]) -> Self {
        self.camera
            .set_joints(Some(joints.iter().map(|s| s.to_string()).collect()));
        self
    }

    /// Sets the gazed point in world coordinates.
    pub fn set_point_world(&mut self, p: Vector3<f64>) {
        self.point = Some(GazePoint::World(p));
    }

    /// Sets the gazed point in camera coordinates (e.g. a detection); it must be in front
    /// of the camera (z > 0).
    pub fn set_point_camera(&mut self, p: Vector3<f64>) {
        self.point = Some(GazePoint::Camera(p));
    }

    /// The gazed point in world coordinates, once known.
    pub fn point_world(&self) -> Option<Vector3<f64>> {
        match self.point {
            Some(GazePoint::World(p)) => Some(p),
            _ => None,
        }
    }

    /// Sets the target image position `s*` (normalised coordinates; 0 is the centre).
    pub fn set_reference(&mut self, s: Vector2<f64>) {
        self.reference = s;
    }
}

impl Task for GazeTask {
    fn name(&self) -> &str {
        &self.name
    }

    fn type_name(&self) -> &'static str {
        self.type_name
    }

    fn dim(&self) -> usize {
        2
    }

    fn gains(&self) -> &TaskGains {
        &self.gains
    }

    fn gains_mut(&mut self) -> &mut TaskGains {
        &mut self.gains
    }

    fn update(&mut self, ctx: &QpContext, rows: &mut TaskRows) -> Result<(), UpdateError> {
        let state = self.camera.kinematics(ctx, &self.name)?;
        let (r, cam) = (state.robot, state.point);
        let world = match self.point {
            Some(GazePoint::World(p)) => p,
            Some(GazePoint::Camera(p)) => {
                if p.z <= 0.0 {
                    return Err(UpdateError::task(
                        &self.name,
                        format!("camera point {p:?} is not in front of the camera (z ≤ 0)"),
                    ));
                }
                cam.pose.transform_point(&p)
            }
            None => return Err(UpdateError::task(&self.name, "no gazed point set")),
        };
        self.point = Some(GazePoint::World(world));

        let rt = cam.pose.rotation.transpose();
        let p = cam.pose.inverse_transform_point(&world);
        if p.z < 1e-6 {
            return Err(UpdateError::task(
                &self.name,
                format!("the point is behind or at the camera (depth {:.3e} m)", p.z),
            ));
        }
        let (v, w) = (
            cam.twist.fixed_rows::<3>(0).into_owned(),
            cam.twist.fixed_rows::<3>(3).into_owned(),
        );
        let (a, alpha) = (
            cam.bias.fixed_rows::<3>(0).into_owned(),
            cam.bias.fixed_rows::<3>(3).into_owned(),
        );
        let (vc, wc) = (rt * v, rt * w);
        let p_dot = -vc - wc.cross(&p);
        // d/dt (Rᵀ v) = Rᵀ (a − ω × v) and d/dt (Rᵀ ω) = Rᵀ α, with the q̈-free a, α.
        let vc_dot = rt * (a - w.cross(&v));
        let wc_dot = rt * alpha;
        let p_ddot = -vc_dot - wc_dot.cross(&p) - wc.cross(&p_dot);

        let z = p.z;
        let s = Vector2::new(p.x / z, p.y / z);
        let ds = Matrix2x3::new(1.0 / z, 0.0, -p.x / (z * z), 0.0, 1.0 / z, -p.y / (z * z));
        let s_dot = ds * p_dot;
        // s̈ = S p̈ + Ṡ ṗ, and Ṡ ṗ works out to −(2ż/z) ṡ for both coordinates.
        let bias = ds * p_ddot - s_dot * (2.0 * p_dot.z / z);

        let cols = ctx.layout.robot(r);
        rows.reshape(2, ctx.layout.len());
        rows.error.copy_from(&(self.reference - s));
        rows.speed.copy_from(&s_dot);
        rows.bias.copy_from(&bias);
        // J = S (p̂ Rᵀ J_ω − Rᵀ J_v), a column at a time: no 3 × nv temporaries per step.
        let skew_p = skew(&p);
        for (k, c) in cols.clone().enumerate() {
            let jv = rt * self.camera.jac.fixed_view::<3, 1>(0, k);
            let jw = rt * self.camera.jac.fixed_view::<3, 1>(3, k);
            let j = ds * (skew_p * jw - jv);
            rows.jacobian[(0, c)] = j[0];
            rows.jacobian[(1, c)] = j[1];
        }
        rows.columns = cols;
        Ok(())
    }

    fn reset(&mut self, ctx: &QpContext) -> Result<(), UpdateError> {
        // Keep the point where it is in the image: s* = s (with s* = 0 the error is −s).
        self.reference = Vector2::zeros();
        let mut rows = TaskRows::new(2, ctx.layout.len());
        self.update(ctx, &mut rows)?;
        self.reference = -Vector2::new(rows.error[0], rows.error[1]);
        Ok(())
    }
}

/// The keys of a `gaze` (or `look_at`) task.
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
pub struct GazeTaskConfig {
    /// The robot that carries the camera.
    pub robot: String,
    /// The camera's optical frame (z forward, x right, y down); or give `camera_surface`.
    #[serde(default)]
    pub camera_frame: Option<String>,
    /// A robot surface used as the camera frame, instead of `camera_frame`.
    #[serde(default)]
    pub camera_surface: Option<String>,
    /// The camera's pose in that frame (default: its origin).
    #[serde(default)]
    pub offset: OffsetConfig,
    /// The gazed point [x, y, z] in the world (m).
    pub point: [Num<bounds::Finite>; 3],
    /// Target normalised image position [x/z, y/z] (default: the image centre).
    #[serde(default)]
    pub target: Option<[Num<bounds::Finite>; 2]>,
    /// The joints the task may move (default: all).
    #[serde(default)]
    pub joints: Option<Vec<String>>,
    /// Stiffness, damping, weight and per-axis weights.
    #[serde(flatten)]
    pub gains: GainsConfig<GazeTask>,
}

/// mc_rtc's gaze task gains.
impl GainDefaults for GazeTask {
    const STIFFNESS: f64 = 2.0;
    const WEIGHT: f64 = 500.0;
}

impl GazeTask {
    /// The task of `c`, reported as `type_name`.
    fn from_config(
        name: &str,
        c: GazeTaskConfig,
        type_name: &'static str,
    ) -> Result<Self, ConfigError> {
        let owner = format!("task '{name}'");
        let camera = control_frame(
            &owner,
            c.camera_frame.as_deref(),
            c.camera_surface.as_deref(),
            ("camera_frame", "camera_surface"),
        )?;
        let point = Vector3::new(*c.point[0], *c.point[1], *c.point[2]);
        let mut task =
            GazeTask::new(name, &c.robot, camera, point).with_offset(c.offset.transform());
        task.type_name = type_name;
        if let Some(t) = c.target {
            task.reference = Vector2::new(*t[0], *t[1]);
        }
        task.camera.set_joints(c.joints);
        task.gains = c.gains.build(&owner, 2)?;
        Ok(task)
    }
}

impl TaskType for GazeTask {
    const TYPE_NAME: &'static str = "gaze";
    type Config = GazeTaskConfig;

    fn build(name: &str, c: GazeTaskConfig) -> Result<Self, ConfigError> {
        GazeTask::from_config(name, c, "gaze")
    }
}

/// Registers this file's types.
pub(crate) fn register(r: &mut crate::plugin::Registrar) {
    r.task::<GazeTask>();
    // `look_at`: the same task under the name used by the SPEC's task list (a `GazeTask`
    // whose `type_name` says `look_at`, so that it downcasts like one); its keys are
    // `gaze`'s.
    r.task_fn_typed::<GazeTaskConfig>("look_at", |name, table| {
        let c = crate::config::typed::read::<GazeTaskConfig>(&format!("task '{name}'"), table)?;
        Ok(Box::new(GazeTask::from_config(name, c, "look_at")?))
    });
}
