//! `tact pg perceive`: the simulated depth camera and the 16-part segmentation (thesis §3.3.2).
//!
//! ```text
//! tact pg perceive SCENE.toml --out DIR [--seed N]
//! ```
//!
//! SCENE.toml is a manifest or a file of its own. The person is its `[[robots]]` entry of
//! module `human` (`position`, `rpy`, `posture`, pelvis welded) or `[perception.person]`;
//! furniture is its `[[simulation.obstacles]]` boxes or `[[perception.furniture]]`; the floor
//! is z = 0. The camera (table `[perception.camera]`) is either `eye`/`target` (world, m) or a
//! `robot` of `[[robots]]` and its `frame` (default: the `pepper` entry and
//! `kinect_depth_optical_frame`, the Azure Kinect on its head) with joint angles `posture`
//! over the entry's. `[perception] seed` and `sensor` (`nfov_unbinned`, default, or
//! `nfov_binned`) are optional.
//!
//! DIR gets: `depth.png` (16-bit, millimetres, 0 = no depth), `depth_view.png` (8-bit, near
//! bright), `likelihood_PART.png` (8-bit, the likelihood map of each part at its stride),
//! `labels.png` (the segmentation, a colour per part), `segmented.png` (the sub-clouds in 3D,
//! Fig. 3.5's style), `PART.ply` (each non-empty sub-cloud, world frame, ASCII) and
//! `perception.json` (sensor, camera pose, keypoints, points per part, times).

use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use serde::Deserialize;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::time::Instant;
use tact_framework::model::RootJoint;
use tact_framework::robot::Robot;
use tact_framework::spatial::Transform;
use tact_posture_generation::parts::Part;
use tact_posture_generation::perception::setup::{place_person, scene_of, BoxObstacle};
use tact_posture_generation::perception::{
    look_at, perceive, DepthSensor, Frame, LikelihoodModel, NoiseModel,
};
use tact_posture_generation::segmentation::{segment, SegmentOptions, Segmentation};

#[path = "plot/segmented.rs"]
mod segmented;

/// Arguments of `tact pg perceive`.
#[derive(Debug, Args)]
pub struct PerceiveArgs {
    /// A manifest or scene file (TOML).
    pub scene: PathBuf,
    /// Output directory (created).
    #[arg(long)]
    pub out: PathBuf,
    /// Seed of the noise and detector simulation (overrides `[perception] seed`).
    #[arg(long)]
    pub seed: Option<u64>,
}

/// `[perception]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct PerceptionConfig {
    /// Seed of the simulated noise and detector.
    seed: Option<u64>,
    /// `nfov_unbinned` or `nfov_binned`.
    sensor: Option<String>,
    /// The camera pose.
    camera: Option<CameraConfig>,
    /// The person, if not a `[[robots]]` entry.
    person: Option<PersonConfig>,
    /// Furniture boxes, if not `[[simulation.obstacles]]`.
    #[serde(default)]
    furniture: Vec<BoxConfig>,
}

/// `[perception.camera]`.
#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct CameraConfig {
    eye: Option<[f64; 3]>,
    target: Option<[f64; 3]>,
    robot: Option<String>,
    frame: Option<String>,
    #[serde(default)]
    posture: BTreeMap<String, f64>,
}

/// A fixed-root robot placement (`[[robots]]`'s keys that matter here).
#[derive(Debug, Default, Deserialize)]
struct PersonConfig {
    #[serde(default)]
    module: Option<String>,
    #[serde(default)]
    position: Option<[f64; 3]>,
    #[serde(default)]
    rpy: Option<[f64; 3]>,
    #[serde(default)]
    posture: BTreeMap<String, f64>,
}

/// A box: `[[perception.furniture]]` or `[[simulation.obstacles]]` with `shape = "box"`.
#[derive(Debug, Deserialize)]
struct BoxConfig {
    name: String,
    #[serde(default)]
    shape: Option<String>,
    half_extents: [f64; 3],
    position: [f64; 3],
    #[serde(default)]
    rpy: Option<[f64; 3]>,
}

/// Runs `tact pg perceive`.
pub fn run(args: PerceiveArgs) -> Result<()> {
    let file = args.scene.display().to_string();
    let text = std::fs::read_to_string(&args.scene).with_context(|| format!("reading {file}"))?;
    let doc: toml::Table = toml::from_str(&text).map_err(|e| anyhow!("{file}: {e}"))?;
    let config: PerceptionConfig = match doc.get("perception") {
        Some(v) => v
            .clone()
            .try_into()
            .map_err(|e| anyhow!("{file}: [perception]: {e}"))?,
        None => PerceptionConfig::default(),
    };
    let robots: Vec<(String, PersonConfig)> = doc
        .get("robots")
        .and_then(|v| v.as_array())
        .map(|a| {
            a.iter()
                .enumerate()
                .map(|(i, r)| {
                    let name = r
                        .get("name")
                        .and_then(|n| n.as_str())
                        .unwrap_or_default()
                        .to_string();
                    let c: PersonConfig = r
                        .clone()
                        .try_into()
                        .map_err(|e| anyhow!("{file}: robots[{i}]: {e}"))?;
                    Ok((name, c))
                })
                .collect::<Result<Vec<_>>>()
        })
        .transpose()?
        .unwrap_or_default();
    // The person.
    let person_cfg = match &config.person {
        Some(p) => p,
        None => robots
            .iter()
            .find(|(_, r)| r.module.as_deref() == Some("human"))
            .map(|(_, r)| r)
            .ok_or_else(|| {
                anyhow!(
                    "{file}: no person: give [perception.person] or a [[robots]] entry with \
                     module = \"human\""
                )
            })?,
    };
    let module_name = person_cfg.module.as_deref().unwrap_or("human");
    let module = tact_framework::plugin::robot_module(module_name)
        .map_err(|e| anyhow!("{file}: person: {e}"))?;
    let posture: Vec<(String, f64)> = person_cfg
        .posture
        .iter()
        .map(|(j, v)| (j.clone(), *v))
        .collect();
    let person = place_person(
        Arc::from(module),
        person_cfg.position.unwrap_or([0.0; 3]),
        person_cfg.rpy.unwrap_or([0.0; 3]),
        &posture,
    )
    .map_err(|e| anyhow!("{file}: person: {e}"))?;
    // Furniture.
    let boxes: Vec<BoxConfig> = if !config.furniture.is_empty() {
        config.furniture
    } else {
        match doc
            .get("simulation")
            .and_then(|s| s.get("obstacles"))
            .cloned()
        {
            Some(v) => v
                .try_into::<Vec<toml::Table>>()
                .map_err(|e| anyhow!("{file}: simulation.obstacles: {e}"))?
                .into_iter()
                .enumerate()
                .filter(|(_, t)| t.get("shape").and_then(|s| s.as_str()) == Some("box"))
                .map(|(i, t)| {
                    let mut t = t;
                    // Keys the simulator reads and the renderer does not need.
                    t.retain(|k, _| {
                        ["name", "shape", "half_extents", "position", "rpy"].contains(&k)
                    });
                    toml::Value::Table(t)
                        .try_into::<BoxConfig>()
                        .map_err(|e| anyhow!("{file}: simulation.obstacles[{i}]: {e}"))
                })
                .collect::<Result<_>>()?,
            None => Vec::new(),
        }
    };
    let furniture: Vec<BoxObstacle> = boxes
        .iter()
        .map(|b| {
            if let Some(s) = b.shape.as_deref().filter(|s| *s != "box") {
                bail!("{file}: furniture `{}`: shape `{s}` is not a box", b.name);
            }
            Ok(BoxObstacle {
                name: b.name.clone(),
                half_extents: b.half_extents,
                pose: Transform::from_xyz_rpy(b.position, b.rpy.unwrap_or([0.0; 3])),
            })
        })
        .collect::<Result<_>>()?;
    let scene = scene_of(&person, &furniture).map_err(|e| anyhow!("{file}: {e}"))?;
    // Sensor and camera.
    let sensor = match config.sensor.as_deref().unwrap_or("nfov_unbinned") {
        "nfov_unbinned" => DepthSensor::azure_nfov_unbinned(),
        "nfov_binned" => DepthSensor::azure_nfov_binned(),
        other => bail!(
            "{file}: perception.sensor: unknown sensor `{other}` (expected nfov_unbinned or \
             nfov_binned)"
        ),
    };
    let cam = config.camera.unwrap_or_default();
    let camera = match (cam.eye, cam.target) {
        (Some(eye), Some(target)) => look_at(eye.into(), target.into()),
        (None, None) => camera_on_robot(&file, &cam, &robots)?,
        _ => bail!("{file}: perception.camera: give both `eye` and `target`, or neither"),
    };
    let seed = args.seed.or(config.seed).unwrap_or(1);

    let t0 = Instant::now();
    let (frame, _truth) = perceive(
        &scene,
        &sensor,
        &NoiseModel::azure(),
        &LikelihoodModel::default(),
        &camera,
        seed,
    );
    let t_perception = t0.elapsed().as_secs_f64() * 1e3;
    let t1 = Instant::now();
    let seg = segment(&frame, &SegmentOptions::default());
    let t_segmentation = t1.elapsed().as_secs_f64() * 1e3;

    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    write_outputs(&args.out, &frame, &seg)?;
    let parts: BTreeMap<&str, [usize; 2]> = Part::ALL
        .iter()
        .map(|p| {
            (
                p.name(),
                [seg.filtered_points[p.index()], seg.clouds.get(*p).len()],
            )
        })
        .collect();
    let summary = serde_json::json!({
        "sensor": {"width": sensor.width, "height": sensor.height, "fx": sensor.fx,
                   "fy": sensor.fy, "cx": sensor.cx, "cy": sensor.cy},
        "camera": {"position": camera.translation.as_slice(),
                   "rotation_columns": camera.rotation.as_slice()},
        "seed": seed,
        "keypoints": frame.keypoints.iter().map(|k| serde_json::json!({
            "kind": format!("{:?}", k.kind), "x": k.x, "y": k.y, "confidence": k.confidence,
        })).collect::<Vec<_>>(),
        "points": parts,
        "time_ms": {"perception": t_perception, "segmentation": t_segmentation},
    });
    let json = args.out.join("perception.json");
    std::fs::write(&json, serde_json::to_string_pretty(&summary)? + "\n")
        .with_context(|| format!("writing {}", json.display()))?;
    let valid = frame.depth_mm.iter().filter(|d| **d != 0).count();
    println!(
        "{}: {} × {} depth image, {valid} pixels with depth; segmentation {:.1} ms",
        args.out.display(),
        sensor.width,
        sensor.height,
        t_segmentation
    );
    for (p, cloud) in seg.clouds.iter() {
        println!(
            "  {:<10} {:>6} points ({} before down-sampling)",
            p.name(),
            cloud.len(),
            seg.filtered_points[p.index()]
        );
    }
    Ok(())
}

/// The camera frame on a `[[robots]]` entry placed as the manifest says (root welded there).
fn camera_on_robot(
    file: &str,
    cam: &CameraConfig,
    robots: &[(String, PersonConfig)],
) -> Result<Transform> {
    let name = cam.robot.as_deref().unwrap_or("pepper");
    let frame = cam.frame.as_deref().unwrap_or("kinect_depth_optical_frame");
    let (_, r) = robots.iter().find(|(n, _)| n == name).ok_or_else(|| {
        anyhow!(
            "{file}: perception.camera: no [[robots]] entry named `{name}` (give `robot`, or \
             `eye` and `target`)"
        )
    })?;
    let module_name = r.module.as_deref().unwrap_or(name);
    let module = tact_framework::plugin::robot_module(module_name)
        .map_err(|e| anyhow!("{file}: perception.camera: {e}"))?;
    let mut robot = Robot::from_module(name, Arc::from(module), Some(RootJoint::Fixed))
        .map_err(|e| anyhow!("{file}: perception.camera: {e}"))?;
    Arc::make_mut(&mut robot.model).placements[0] =
        Transform::from_xyz_rpy(r.position.unwrap_or([0.0; 3]), r.rpy.unwrap_or([0.0; 3]));
    let mut q = robot.q.clone();
    for (joint, value) in r.posture.iter().chain(&cam.posture) {
        let b = robot.joint(joint).ok_or_else(|| {
            anyhow!("{file}: perception.camera.posture: robot `{name}` has no joint `{joint}`")
        })?;
        q[robot.model.joints[b].q_index] = *value;
    }
    robot.set_configuration(&q);
    robot.update_kinematics();
    let f = robot.frame(frame).ok_or_else(|| {
        anyhow!("{file}: perception.camera.frame: robot `{name}` has no frame `{frame}`")
    })?;
    Ok(robot.frame_pose(f))
}

fn write_outputs(dir: &Path, frame: &Frame, seg: &Segmentation) -> Result<()> {
    let (w, h) = (frame.sensor.width as u32, frame.sensor.height as u32);
    let bytes: Vec<u8> = frame
        .depth_mm
        .iter()
        .flat_map(|d| d.to_be_bytes())
        .collect();
    write_png(
        &dir.join("depth.png"),
        w,
        h,
        png::ColorType::Grayscale,
        png::BitDepth::Sixteen,
        &bytes,
    )?;
    let (lo, hi) = frame
        .depth_mm
        .iter()
        .filter(|d| **d != 0)
        .fold((u16::MAX, 0), |(a, b), d| (a.min(*d), b.max(*d)));
    let span = (hi.saturating_sub(lo)).max(1) as f64;
    let view: Vec<u8> = frame
        .depth_mm
        .iter()
        .map(|&d| {
            if d == 0 {
                0
            } else {
                (255.0 - 215.0 * (d - lo) as f64 / span) as u8
            }
        })
        .collect();
    write_png(
        &dir.join("depth_view.png"),
        w,
        h,
        png::ColorType::Grayscale,
        png::BitDepth::Eight,
        &view,
    )?;
    let l = &frame.likelihood;
    for p in Part::ALL {
        let map: Vec<u8> = l.maps[p.index()]
            .iter()
            .map(|v| (v * 255.0).round() as u8)
            .collect();
        write_png(
            &dir.join(format!("likelihood_{}.png", p.name())),
            l.width as u32,
            l.height as u32,
            png::ColorType::Grayscale,
            png::BitDepth::Eight,
            &map,
        )?;
    }
    let rgb: Vec<u8> = seg
        .labels
        .iter()
        .zip(&view)
        .flat_map(|(&lab, &g)| match segmented::part_colour(lab) {
            Some(c) => c,
            None => [g / 2, g / 2, g / 2],
        })
        .collect();
    write_png(
        &dir.join("labels.png"),
        w,
        h,
        png::ColorType::Rgb,
        png::BitDepth::Eight,
        &rgb,
    )?;
    for (p, cloud) in seg.clouds.iter() {
        let path = dir.join(format!("{}.ply", p.name()));
        let mut out = std::io::BufWriter::new(
            std::fs::File::create(&path).with_context(|| format!("writing {}", path.display()))?,
        );
        write!(
            out,
            "ply\nformat ascii 1.0\ncomment tact pg perceive: segmented {} (world frame, m)\n\
             element vertex {}\nproperty double x\nproperty double y\nproperty double z\n\
             end_header\n",
            p.name(),
            cloud.len()
        )?;
        for q in cloud {
            writeln!(out, "{} {} {}", q.x, q.y, q.z)?;
        }
        out.flush()?;
    }
    segmented::draw(&dir.join("segmented.png"), &seg.clouds, &frame.camera)
}

fn write_png(
    path: &Path,
    w: u32,
    h: u32,
    colour: png::ColorType,
    depth: png::BitDepth,
    data: &[u8],
) -> Result<()> {
    let file =
        std::fs::File::create(path).with_context(|| format!("writing {}", path.display()))?;
    let mut enc = png::Encoder::new(std::io::BufWriter::new(file), w, h);
    enc.set_color(colour);
    enc.set_depth(depth);
    enc.write_header()
        .and_then(|mut wr| wr.write_image_data(data))
        .with_context(|| format!("writing {}", path.display()))
}
