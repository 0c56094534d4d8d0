//! `solve`: from the problem and the 16 part clouds to a posture — fit the contact parts'
//! surfaces and trimming curves, build the hulls, assemble the program from the task
//! description (task-aware guess), run the SQP and check the answer independently.

use crate::cloud::{voxel_downsample, voxel_size_for};
use crate::fit::FitOptions;
use crate::hull::Hull;
use crate::parts::{Part, PartClouds};
use crate::pg::check::{check, CheckReport};
use crate::pg::sqp::{self, SqpOptions};
use crate::pg::{ContactGeom, Nlp, Obstacle, Pair, RobotShape};
use crate::problem::PgProblem;
use crate::trim::{TrimOptions, TrimRegion};
use crate::TrimmedFit;
use nalgebra::{DVector, Matrix3, Point3, Vector3};
use serde::Serialize;
use std::collections::BTreeMap;
use std::time::Instant;
use tact_framework::collision::Shape;
use tact_framework::model::{Model, RootJoint};
use tact_framework::robot::{RobotModule, ShapeGeometry};
use tact_framework::spatial::Transform;
use tact_pepper::Pepper;

/// Points kept on a contact part before the fit (the thesis' ≈ 3000).
pub const CONTACT_POINTS: usize = 3000;
/// Voxel of the hull clouds (m): a hull needs only the cloud's outline.
pub const HULL_VOXEL: f64 = 0.02;
/// Camera frame of the gaze term: the Azure Kinect's depth optical frame on the thesis' Pepper.
pub const CAMERA_FRAME: &str = "kinect_depth_optical_frame";

/// Wall times of the pipeline's phases (ms).
#[derive(Debug, Clone, Default, Serialize)]
pub struct TimeMs {
    /// Perception (the synthetic view until the simulated camera lands).
    pub perception: f64,
    /// Segmentation (0 while the synthetic view labels points itself).
    pub segmentation: f64,
    /// Surface and trimming-curve fits, hulls.
    pub fit: f64,
    /// The posture generator.
    pub pg: f64,
    /// Everything.
    pub total: f64,
}

/// One contact of the answer.
#[derive(Debug, Clone, Serialize)]
pub struct ContactResult {
    /// Robot surface.
    pub frame: String,
    /// Body part.
    pub part: String,
    /// Surface parameters.
    pub uv: [f64; 2],
    /// S(u, v) in the world (m).
    pub point: [f64; 3],
    /// Outward unit normal there.
    pub normal: [f64; 3],
    /// Force on the person in the contact frame (t₁, t₂, into the surface) (N).
    pub force: [f64; 3],
}

/// Largest residuals of the answer.
#[derive(Debug, Clone, Serialize)]
pub struct Violations {
    /// Largest |equality|.
    pub equality: f64,
    /// Largest inequality or bound violation.
    pub inequality: f64,
}

/// The posture generator's answer (`RESULT.json`).
#[derive(Debug, Clone, Serialize)]
pub struct PgResult {
    /// `converged`, `iteration_limit`, `infeasible`, `line_search_failed`, `qp_failure`.
    pub status: String,
    /// What went wrong, when something did.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub message: Option<String>,
    /// SQP iterations.
    pub iterations: usize,
    /// Phase times.
    pub time_ms: TimeMs,
    /// Joint values (rad).
    pub q: BTreeMap<String, f64>,
    /// Base x, y (m), θ (rad).
    pub base: [f64; 3],
    /// Contacts.
    pub contacts: Vec<ContactResult>,
    /// Wheel ground forces (world, N).
    pub ground_forces: Vec<[f64; 3]>,
    /// The solver's own residuals.
    pub violations: Violations,
    /// Last KKT residual and step of the SQP.
    pub kkt: f64,
    /// Last step ∞-norm.
    pub step: f64,
    /// Cost per iteration.
    pub cost_history: Vec<f64>,
    /// The independent re-evaluation of every constraint.
    pub check: CheckReport,
    /// The fitted contact surfaces, in contact order (written beside RESULT.json).
    #[serde(skip)]
    pub fits: Vec<TrimmedFit>,
}

/// The Pepper model of the posture generator (planar base).
pub fn pepper_model() -> Model {
    Pepper::new()
        .model(RootJoint::Planar)
        .expect("the bundled Pepper URDF loads")
}

/// The robot part of the task-aware guess: stance, the manifest's joints, its base.
pub fn guess_vector(model: &Model, problem: &PgProblem) -> Result<DVector<f64>, String> {
    let mut x = DVector::zeros(model.nv);
    x[0] = problem.guess.base[0];
    x[1] = problem.guess.base[1];
    x[2] = problem.guess.base[2];
    for (name, value) in Pepper::new().stance() {
        if let Some(j) = model.joint_index(&name) {
            x[model.joints[j].v_index] = value;
        }
    }
    for (name, value) in &problem.guess.joints {
        let j = model
            .joint_index(name)
            .filter(|&j| model.joints[j].nv == 1)
            .ok_or_else(|| format!("guess.joints.{name}: Pepper has no such actuated joint"))?;
        let jt = &model.joints[j];
        if !(jt.lower..=jt.upper).contains(value) {
            return Err(format!(
                "guess.joints.{name}: {value} is outside the joint's limits [{}, {}]",
                jt.lower, jt.upper
            ));
        }
        x[jt.v_index] = *value;
    }
    Ok(x)
}

/// Fits every contact part, builds hulls and the program; returns it with the fits.
pub fn build(
    problem: &PgProblem,
    clouds: &PartClouds,
    viewpoint: Vector3<f64>,
) -> Result<(Nlp, Vec<TrimmedFit>, DVector<f64>), String> {
    let model = pepper_model();
    let pepper = Pepper::new();
    let x_pref = guess_vector(&model, problem)?;
    let surfaces = pepper.surfaces();
    let mut fits = Vec::new();
    let mut contacts = Vec::new();
    let mut fitted: BTreeMap<Part, usize> = BTreeMap::new();
    for (i, (spec, part)) in problem
        .task
        .contacts
        .iter()
        .zip(problem.contact_parts())
        .enumerate()
    {
        let fit_index = match fitted.get(&part) {
            Some(&k) => k,
            None => {
                let cloud = clouds.get(part);
                if cloud.len() < 50 {
                    return Err(format!(
                        "task.contacts[{i}]: the {part} cloud has {} points, too few to fit a surface",
                        cloud.len()
                    ));
                }
                let points = if cloud.len() > CONTACT_POINTS {
                    voxel_downsample(cloud, voxel_size_for(cloud, CONTACT_POINTS))
                } else {
                    cloud.to_vec()
                };
                let options = FitOptions {
                    viewpoint: Some(viewpoint),
                    ..FitOptions::default()
                };
                let f = crate::fit_cloud(&points, &options, &TrimOptions::default())
                    .map_err(|e| format!("task.contacts[{i}]: fit of {part}: {e}"))?;
                fits.push(f);
                fitted.insert(part, fits.len() - 1);
                fits.len() - 1
            }
        };
        let surface = surfaces
            .iter()
            .find(|s| s.name == spec.robot_surface)
            .ok_or_else(|| {
                format!(
                    "task.contacts[{i}].robot_surface: no `{}`",
                    spec.robot_surface
                )
            })?;
        let frame = model
            .frame_index(&surface.link)
            .ok_or_else(|| format!("Pepper has no link `{}`", surface.link))?;
        let f = &fits[fit_index];
        contacts.push(ContactGeom {
            robot_surface: spec.robot_surface.clone(),
            frame,
            placement: surface.placement,
            part,
            surface: f.surface.surface.clone(),
            trim: TrimRegion::new(&f.trim.curve, 200).polygon().to_vec(),
        });
    }

    // Robot shapes.
    let mut shapes = Vec::new();
    for s in pepper.collision_shapes() {
        let frame = model
            .frame_index(&s.link)
            .ok_or_else(|| format!("collision shape `{}`: no link `{}`", s.name, s.link))?;
        shapes.push(RobotShape {
            name: s.name.clone(),
            frame,
            placement: s.placement,
            shape: Shape::new(&s.name, &s.geometry).map_err(|e| e.to_string())?,
        });
    }
    let shape_index = |name: &str| shapes.iter().position(|s| s.name == name);

    // Obstacles: a hull per seen part, the scene boxes, the floor.
    let mut obstacles = Vec::new();
    for (part, cloud) in clouds.iter() {
        let pts = voxel_downsample(cloud, HULL_VOXEL);
        if pts.len() < 4 {
            continue;
        }
        let hull = Hull::new(part.name(), &pts, 0.0).map_err(|e| e.0)?;
        let points: Vec<Point3<f64>> = hull.vertices().into_iter().map(Point3::from).collect();
        let shape = Shape::new(
            format!("hull {part}"),
            &ShapeGeometry::ConvexHull { points },
        )
        .map_err(|e| e.to_string())?;
        obstacles.push(Obstacle {
            name: format!("hull {part}"),
            part: Some(part),
            shape,
            pose: Transform::identity(),
        });
    }
    for b in &problem.scene.boxes {
        let shape = Shape::new(
            &b.name,
            &ShapeGeometry::Box {
                half_extents: b.half_extents,
            },
        )
        .map_err(|e| format!("scene.boxes `{}`: {e}", b.name))?;
        obstacles.push(Obstacle {
            name: format!("box {}", b.name),
            part: None,
            shape,
            pose: Transform::new(Matrix3::identity(), Vector3::from(b.centre)),
        });
    }
    let floor = obstacles.len();
    obstacles.push(Obstacle {
        name: "floor".into(),
        part: None,
        shape: Shape::new(
            "floor",
            &ShapeGeometry::Box {
                half_extents: [10.0, 10.0, 0.5],
            },
        )
        .map_err(|e| e.to_string())?,
        pose: Transform::new(Matrix3::identity(), Vector3::new(0.0, 0.0, -0.5)),
    });

    // Pairs: every robot shape against every obstacle, except each contact's end-effector
    // against the part it touches (thesis §3.3.1) and the base on the floor it stands on.
    let clearance = problem.solver.clearance;
    let mut pairs = Vec::new();
    for (s, shape) in shapes.iter().enumerate() {
        for (o, obs) in obstacles.iter().enumerate() {
            if o == floor && matches!(shape.name.as_str(), "base_link" | "Tibia") {
                continue;
            }
            let excluded = problem
                .task
                .contacts
                .iter()
                .zip(problem.contact_parts())
                .any(|(c, p)| obs.part == Some(p) && c.exclude.iter().any(|e| e == &shape.name));
            if excluded {
                continue;
            }
            pairs.push((Pair::Env(s, o), clearance));
        }
    }
    for p in pepper.self_collision_pairs() {
        let (Some(a), Some(b)) = (shape_index(&p.first), shape_index(&p.second)) else {
            return Err(format!(
                "self-collision pair {} – {}: unknown shape",
                p.first, p.second
            ));
        };
        pairs.push((Pair::SelfPair(a, b), p.security_distance));
    }

    let camera_frame = model
        .frame_index(CAMERA_FRAME)
        .ok_or_else(|| format!("Pepper has no frame `{CAMERA_FRAME}`"))?;
    let look: Part = problem.task.look_at.parse().expect("checked");
    let head = clouds.get(look);
    if head.is_empty() {
        return Err(format!(
            "task.look_at: the {look} cloud is empty, no gaze target"
        ));
    }
    let face = head.iter().sum::<Vector3<f64>>() / head.len() as f64;
    // Posture weights: 1 on every joint, 0 on the base and the neck (thesis §3.4.3).
    let mut w_pref = DVector::from_element(model.nv, 1.0);
    for i in 0..3 {
        w_pref[i] = 0.0;
    }
    for name in ["HeadYaw", "HeadPitch"] {
        if let Some(j) = model.joint_index(name) {
            w_pref[model.joints[j].v_index] = 0.0;
        }
    }
    let fp = pepper
        .surfaces()
        .into_iter()
        .find(|s| s.name == "MobileBase")
        .expect("Pepper has a MobileBase surface");
    let wheels = [0, 1, 2].map(|k| Vector3::new(fp.polygon[k].x, fp.polygon[k].y, 0.0));
    let nlp = Nlp::new(
        model,
        contacts,
        shapes,
        obstacles,
        pairs,
        camera_frame,
        face,
        x_pref.clone(),
        w_pref,
        wheels,
        problem.task.f_min,
        problem.task.f_max,
    );
    // The full guess: preferred posture, the manifest's (u, v), mid-range forces, the
    // robot's weight shared by the wheels.
    let mut x0 = DVector::zeros(nlp.n());
    x0.rows_mut(0, nlp.layout.robot).copy_from(&x_pref);
    for (c, spec) in problem.task.contacts.iter().enumerate() {
        let k = nlp.layout.contact(c);
        x0[k] = spec.uv_guess[0];
        x0[k + 1] = spec.uv_guess[1];
        for i in 0..3 {
            x0[k + 2 + i] = (problem.task.f_min[i] + problem.task.f_max[i]) / 2.0;
        }
    }
    let weight = -nlp.model.gravity.z * nlp.model.total_mass();
    for w in 0..3 {
        x0[nlp.layout.wheel(w) + 2] = weight / 3.0;
    }
    Ok((nlp, fits, x0))
}

/// Solves `problem` on `clouds` (seen from `viewpoint`) from its task-aware guess.
pub fn solve(
    problem: &PgProblem,
    clouds: &PartClouds,
    viewpoint: Vector3<f64>,
) -> Result<PgResult, String> {
    let t0 = Instant::now();
    let (mut nlp, fits, x0) = build(problem, clouds, viewpoint)?;
    let fit_ms = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let r = solve_from(&mut nlp, &x0, problem);
    let pg_ms = t1.elapsed().as_secs_f64() * 1e3;
    let mut result = result_of(&nlp, &r, problem, fits);
    result.time_ms.fit = fit_ms;
    result.time_ms.pg = pg_ms;
    result.time_ms.total = fit_ms + pg_ms;
    Ok(result)
}

/// Runs the SQP of `nlp` from `x0` with the problem's settings.
pub fn solve_from(nlp: &mut Nlp, x0: &DVector<f64>, problem: &PgProblem) -> sqp::SqpResult {
    let opts = SqpOptions {
        max_iterations: problem.solver.max_iterations,
        backend: problem.solver.backend.clone(),
        ..SqpOptions::default()
    };
    sqp::solve(nlp, x0, &opts)
}

/// The answer of an SQP run, with its independent check.
pub fn result_of(
    nlp: &Nlp,
    r: &sqp::SqpResult,
    problem: &PgProblem,
    fits: Vec<TrimmedFit>,
) -> PgResult {
    let model = &nlp.model;
    let x = &r.x;
    let mut q = BTreeMap::new();
    for j in model.joints.iter().skip(1) {
        if j.nv == 1 {
            q.insert(j.name.clone(), x[j.v_index]);
        }
    }
    let mut contacts = Vec::new();
    for (c, g) in nlp.contacts.iter().enumerate() {
        let k = nlp.layout.contact(c);
        let sp = g.surface.evaluate(x[k], x[k + 1]);
        let n = sp.normal();
        contacts.push(ContactResult {
            frame: g.robot_surface.clone(),
            part: g.part.name().into(),
            uv: [x[k], x[k + 1]],
            point: sp.point.into(),
            normal: n.into(),
            force: [x[k + 2], x[k + 3], x[k + 4]],
        });
    }
    let ground_forces = (0..3)
        .map(|w| {
            let k = nlp.layout.wheel(w);
            [x[k], x[k + 1], x[k + 2]]
        })
        .collect();
    let mut result = PgResult {
        status: r.status.name().into(),
        message: r.message.clone(),
        iterations: r.iterations,
        time_ms: TimeMs::default(),
        q,
        base: [x[0], x[1], x[2]],
        contacts,
        ground_forces,
        violations: Violations {
            equality: r.eq_violation,
            inequality: r.ineq_violation,
        },
        kkt: r.kkt,
        step: r.step,
        cost_history: r.cost_history.clone(),
        check: CheckReport::default(),
        fits,
    };
    result.check = check(&result, problem, nlp);
    result
}

/// The clouds of the scenario's person seen from the guess' camera, and that camera's origin.
pub fn synthetic_view(problem: &PgProblem) -> Result<(PartClouds, Vector3<f64>), String> {
    let model = pepper_model();
    let x = guess_vector(&model, problem)?;
    let q = crate::pg::config_of(&model, &x);
    let mut data = tact_framework::dynamics::Data::new(&model);
    tact_framework::dynamics::forward_kinematics(&model, &mut data, &q);
    let frame = model
        .frame_index(CAMERA_FRAME)
        .expect("Pepper has the camera frame");
    let eye = tact_framework::dynamics::frame_placement(&model, &data, frame).translation;
    let body = crate::scenario::human(
        &problem.human.posture,
        problem.human.position,
        problem.human.yaw,
    );
    let target = crate::scenario::part_centre(&body, Part::Torso).expect("the model has a torso");
    let pose = crate::synthetic::CameraPose::look_at(eye, target);
    let camera = crate::synthetic::DepthCamera::azure_nfov();
    let clouds = crate::scenario::synthetic_part_clouds(&camera, &pose, &body, problem.human.seed);
    Ok((clouds, eye))
}

/// The whole pipeline of `tact pg solve`: synthetic view, fits, posture generator.
pub fn run(problem: &PgProblem) -> Result<PgResult, String> {
    let t0 = Instant::now();
    let (clouds, eye) = synthetic_view(problem)?;
    let perception = t0.elapsed().as_secs_f64() * 1e3;
    let mut r = solve(problem, &clouds, eye)?;
    r.time_ms.perception = perception;
    r.time_ms.total += perception;
    Ok(r)
}
