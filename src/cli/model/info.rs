//! `tact model info`: a human-readable (or JSON) report of a model.

use super::json::{finite, joint_axis, joint_type};
use crate::cli::robot_source::{load, parse_root, LoadedRobot, RobotSource};
use clap::Args;
use serde::Serialize;
use std::fmt::Write as _;
use tact_framework::robot::{DeviceKind, RobotModule, ShapeGeometry};
use tact_framework::spatial::Transform;
use tact_framework::{Model, RootJoint};

/// How tact's centre of mass treats a fixed root, printed by `info` (JSON and --help).
const COM_CONVENTION: &str = "Centre of mass: tact's centre of mass and total mass count \
every link. With a fixed root that includes the root link and the links welded to it, which \
Pinocchio's centerOfMass and computeTotalMass leave out (they sit on its universe joint).";

/// Arguments of `tact model info`.
#[derive(Debug, Args)]
#[command(after_help = COM_CONVENTION)]
pub struct InfoArgs {
    /// A registered robot module name (e.g. pepper) or a path to a URDF file.
    #[arg(value_name = "ROBOT_OR_URDF")]
    pub robot: String,
    /// Root joint: fixed, free-flyer or planar (default: the module's, or fixed for a URDF).
    #[arg(long, value_parser = parse_root)]
    pub root: Option<RootJoint>,
    /// Print the report as JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `tact model info`.
pub fn run(args: &InfoArgs) -> anyhow::Result<()> {
    let source = RobotSource::from_name_or_path(&args.robot);
    let robot = load(&source, args.root)?;
    let report = Report::new(&robot, &source);
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        print!("{}", report.to_text());
    }
    Ok(())
}

/// Everything `info` reports; the text form is rendered from it, so both forms agree.
#[derive(Debug, Serialize)]
struct Report {
    name: String,
    source: SourceInfo,
    root: &'static str,
    nq: usize,
    nv: usize,
    nbodies: usize,
    total_mass: f64,
    /// With a fixed root: the mass of the links welded to the world (counted in
    /// `total_mass` and the centre of mass, left out by Pinocchio).
    #[serde(skip_serializing_if = "Option::is_none")]
    welded_mass: Option<f64>,
    com_convention: &'static str,
    bodies: Vec<BodyInfo>,
    joints: Vec<JointInfo>,
    links: Vec<LinkInfo>,
    #[serde(skip_serializing_if = "Option::is_none")]
    module: Option<ModuleInfo>,
}

#[derive(Debug, Serialize)]
struct SourceInfo {
    kind: &'static str,
    name: String,
}

#[derive(Debug, Serialize)]
struct BodyInfo {
    index: usize,
    name: String,
    parent: Option<String>,
    depth: usize,
    joint: String,
    joint_type: &'static str,
    axis: Option<[f64; 3]>,
    mass: f64,
    /// Links merged into this body through fixed joints (the body's own link excluded).
    fixed_links: Vec<String>,
}

#[derive(Debug, Serialize)]
struct JointInfo {
    name: String,
    #[serde(rename = "type")]
    kind: &'static str,
    body: String,
    q_index: usize,
    v_index: usize,
    nq: usize,
    nv: usize,
    lower: Option<f64>,
    upper: Option<f64>,
    velocity_limit: Option<f64>,
    effort_limit: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    mimic: Option<MimicInfo>,
}

#[derive(Debug, Serialize)]
struct MimicInfo {
    master: String,
    multiplier: f64,
    offset: f64,
}

#[derive(Debug, Serialize)]
struct LinkInfo {
    name: String,
    body: String,
    body_index: usize,
    mass: f64,
    translation_in_body: [f64; 3],
}

#[derive(Debug, Serialize)]
struct ModuleInfo {
    default_root: &'static str,
    control_period: f64,
    reference_joint_order: Vec<String>,
    stance: Vec<StanceEntry>,
    surfaces: Vec<SurfaceInfo>,
    collision_shapes: Vec<ShapeInfo>,
    self_collision_pairs: Vec<PairInfo>,
    devices: Vec<DeviceInfo>,
}

#[derive(Debug, Serialize)]
struct StanceEntry {
    joint: String,
    position: f64,
}

#[derive(Debug, Serialize)]
struct PoseInfo {
    translation: [f64; 3],
    rotation: [[f64; 3]; 3],
}

impl From<&Transform> for PoseInfo {
    fn from(t: &Transform) -> Self {
        let r = &t.rotation;
        PoseInfo {
            translation: [t.translation.x, t.translation.y, t.translation.z],
            rotation: std::array::from_fn(|i| std::array::from_fn(|j| r[(i, j)])),
        }
    }
}

#[derive(Debug, Serialize)]
struct SurfaceInfo {
    name: String,
    link: String,
    placement: PoseInfo,
    polygon: Vec<[f64; 2]>,
}

#[derive(Debug, Serialize)]
struct ShapeInfo {
    name: String,
    link: String,
    placement: PoseInfo,
    geometry: GeometryInfo,
}

#[derive(Debug, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
enum GeometryInfo {
    Sphere { radius: f64 },
    Capsule { radius: f64, half_length: f64 },
    Box { half_extents: [f64; 3] },
    Cylinder { radius: f64, half_length: f64 },
    ConvexHull { points: usize },
}

impl GeometryInfo {
    fn summary(&self) -> String {
        match self {
            GeometryInfo::Sphere { radius } => format!("sphere r={radius}"),
            GeometryInfo::Capsule {
                radius,
                half_length,
            } => format!("capsule r={radius} half_length={half_length}"),
            GeometryInfo::Box { half_extents: h } => {
                format!("box half_extents=({}, {}, {})", h[0], h[1], h[2])
            }
            GeometryInfo::Cylinder {
                radius,
                half_length,
            } => format!("cylinder r={radius} half_length={half_length}"),
            GeometryInfo::ConvexHull { points } => format!("convex hull of {points} points"),
        }
    }
}

#[derive(Debug, Serialize)]
struct PairInfo {
    first: String,
    second: String,
    interaction_distance: f64,
    security_distance: f64,
}

#[derive(Debug, Serialize)]
struct DeviceInfo {
    name: String,
    link: String,
    kind: &'static str,
    #[serde(skip_serializing_if = "Option::is_none")]
    joint: Option<String>,
}

impl Report {
    fn new(robot: &LoadedRobot, source: &RobotSource) -> Report {
        let m = &robot.model;
        let source = match source {
            RobotSource::Module(n) => SourceInfo {
                kind: "module",
                name: n.clone(),
            },
            RobotSource::Urdf(p) => SourceInfo {
                kind: "urdf",
                name: p.display().to_string(),
            },
        };
        Report {
            name: m.name.clone(),
            source,
            root: m.root().as_str(),
            nq: m.nq,
            nv: m.nv,
            nbodies: m.nbodies(),
            total_mass: m.total_mass(),
            welded_mass: (m.root() == RootJoint::Fixed).then(|| m.inertias[0].mass),
            com_convention: COM_CONVENTION,
            bodies: bodies(m),
            joints: (0..m.nbodies()).map(|b| joint_info(m, b)).collect(),
            links: m
                .frames
                .iter()
                .map(|f| LinkInfo {
                    name: f.name.clone(),
                    body: m.body_names[f.body].clone(),
                    body_index: f.body,
                    mass: f.link_mass,
                    translation_in_body: f.placement.translation.into(),
                })
                .collect(),
            module: robot.module.as_deref().map(module_info),
        }
    }

    fn to_text(&self) -> String {
        let mut s = String::new();
        // Writing into a String cannot fail: the `fmt::Result`s below are discarded.
        let _ = self.write_text(&mut s);
        s
    }

    fn write_text(&self, s: &mut String) -> std::fmt::Result {
        writeln!(
            s,
            "robot        {} ({} {})",
            self.name, self.source.kind, self.source.name
        )?;
        writeln!(s, "root joint   {}", self.root)?;
        writeln!(s, "nq / nv      {} / {}", self.nq, self.nv)?;
        writeln!(s, "bodies       {}", self.nbodies)?;
        writeln!(s, "total mass   {:.6} kg", self.total_mass)?;
        if let Some(w) = self.welded_mass {
            writeln!(
                s,
                "             of which {w:.6} kg welded to the world by the fixed root: tact's \
                 centre of mass counts it, Pinocchio's leaves it out"
            )?;
        }

        writeln!(
            s,
            "\nbody tree (body  <- joint [type, axis in body frame]  mass):"
        )?;
        for b in &self.bodies {
            let axis = b
                .axis
                .map(|a| format!(", axis ({}, {}, {})", a[0], a[1], a[2]))
                .unwrap_or_default();
            write!(
                s,
                "  {}{}  <- {} [{}{}]  {:.6} kg",
                "  ".repeat(b.depth),
                b.name,
                b.joint,
                b.joint_type,
                axis,
                b.mass
            )?;
            if !b.fixed_links.is_empty() {
                write!(s, "  + fixed links: {}", b.fixed_links.join(", "))?;
            }
            writeln!(s)?;
        }

        writeln!(
            s,
            "\njoints (q/v index, limits: lower upper [rad or m], velocity, effort):"
        )?;
        let lim = |x: Option<f64>, inf: &str| x.map_or(inf.to_string(), |v| format!("{v}"));
        for j in &self.joints {
            write!(
                s,
                "  {:<24} {:<11} q{:<3} v{:<3} nq={} nv={}",
                j.name, j.kind, j.q_index, j.v_index, j.nq, j.nv
            )?;
            if j.kind != "fixed" && j.kind != "free-flyer" && j.kind != "planar" {
                write!(
                    s,
                    "  lower={} upper={} velocity={} effort={}",
                    lim(j.lower, "-inf"),
                    lim(j.upper, "inf"),
                    lim(j.velocity_limit, "none"),
                    lim(j.effort_limit, "none")
                )?;
            }
            if let Some(mm) = &j.mimic {
                write!(
                    s,
                    "  mimic {} x {} + {}",
                    mm.master, mm.multiplier, mm.offset
                )?;
            }
            writeln!(s)?;
        }

        writeln!(s, "\nlinks (frame -> body, link mass):")?;
        for l in &self.links {
            writeln!(s, "  {:<28} -> {:<24} {:.6} kg", l.name, l.body, l.mass)?;
        }
        writeln!(s, "  total mass {:.6} kg", self.total_mass)?;

        if let Some(m) = &self.module {
            m.write_text(s)?;
        }
        Ok(())
    }
}

impl ModuleInfo {
    fn write_text(&self, s: &mut String) -> std::fmt::Result {
        writeln!(s, "\nmodule")?;
        writeln!(s, "  default root     {}", self.default_root)?;
        writeln!(s, "  control period   {} s", self.control_period)?;
        writeln!(
            s,
            "  reference joint order ({}): {}",
            self.reference_joint_order.len(),
            self.reference_joint_order.join(", ")
        )?;
        let stance: Vec<String> = self
            .stance
            .iter()
            .map(|e| format!("{}={}", e.joint, e.position))
            .collect();
        writeln!(s, "  stance: {}", stance.join(", "))?;
        writeln!(s, "\nsurfaces ({}):", self.surfaces.len())?;
        for f in &self.surfaces {
            let t = f.placement.translation;
            writeln!(
                s,
                "  {:<20} on {:<20} at ({}, {}, {}), polygon of {} vertices",
                f.name,
                f.link,
                t[0],
                t[1],
                t[2],
                f.polygon.len()
            )?;
        }
        writeln!(s, "\ncollision shapes ({}):", self.collision_shapes.len())?;
        for c in &self.collision_shapes {
            let t = c.placement.translation;
            writeln!(
                s,
                "  {:<20} on {:<20} at ({:.4}, {:.4}, {:.4}): {}",
                c.name,
                c.link,
                t[0],
                t[1],
                t[2],
                c.geometry.summary()
            )?;
        }
        writeln!(
            s,
            "\nself-collision pairs ({}):",
            self.self_collision_pairs.len()
        )?;
        for p in &self.self_collision_pairs {
            writeln!(
                s,
                "  {} <-> {}  interaction {} m, security {} m",
                p.first, p.second, p.interaction_distance, p.security_distance
            )?;
        }
        writeln!(s, "\ndevices ({}):", self.devices.len())?;
        for d in &self.devices {
            let joint = d
                .joint
                .as_ref()
                .map(|j| format!(" (joint {j})"))
                .unwrap_or_default();
            writeln!(s, "  {:<20} {:<12} on {}{}", d.name, d.kind, d.link, joint)?;
        }
        Ok(())
    }
}

fn bodies(m: &Model) -> Vec<BodyInfo> {
    (0..m.nbodies())
        .map(|b| {
            let j = &m.joints[b];
            let parent = m.parents[b];
            BodyInfo {
                index: b,
                name: m.body_names[b].clone(),
                parent: (parent != usize::MAX).then(|| m.body_names[parent].clone()),
                depth: m.depth[b],
                joint: j.name.clone(),
                joint_type: joint_type(j),
                axis: joint_axis(j),
                mass: m.inertias[b].mass,
                fixed_links: m
                    .frames
                    .iter()
                    .filter(|f| f.body == b && f.name != m.body_names[b])
                    .map(|f| f.name.clone())
                    .collect(),
            }
        })
        .collect()
}

fn joint_info(m: &Model, b: usize) -> JointInfo {
    let j = &m.joints[b];
    JointInfo {
        name: j.name.clone(),
        kind: joint_type(j),
        body: m.body_names[b].clone(),
        q_index: j.q_index,
        v_index: j.v_index,
        nq: j.nq,
        nv: j.nv,
        lower: finite(j.lower),
        upper: finite(j.upper),
        velocity_limit: finite(j.velocity_limit),
        effort_limit: finite(j.effort_limit),
        mimic: j.mimic.as_ref().map(|mm| MimicInfo {
            master: mm.master.clone(),
            multiplier: mm.multiplier,
            offset: mm.offset,
        }),
    }
}

fn module_info(module: &dyn RobotModule) -> ModuleInfo {
    ModuleInfo {
        default_root: module.default_root().as_str(),
        control_period: module.control_period(),
        reference_joint_order: module.reference_joint_order(),
        stance: module
            .stance()
            .into_iter()
            .map(|(joint, position)| StanceEntry { joint, position })
            .collect(),
        surfaces: module
            .surfaces()
            .into_iter()
            .map(|f| SurfaceInfo {
                placement: PoseInfo::from(&f.placement),
                polygon: f.polygon.iter().map(|p| [p.x, p.y]).collect(),
                name: f.name,
                link: f.link,
            })
            .collect(),
        collision_shapes: module
            .collision_shapes()
            .into_iter()
            .map(|c| ShapeInfo {
                placement: PoseInfo::from(&c.placement),
                geometry: match c.geometry {
                    ShapeGeometry::Sphere { radius } => GeometryInfo::Sphere { radius },
                    ShapeGeometry::Capsule {
                        radius,
                        half_length,
                    } => GeometryInfo::Capsule {
                        radius,
                        half_length,
                    },
                    ShapeGeometry::Box { half_extents } => GeometryInfo::Box { half_extents },
                    ShapeGeometry::Cylinder {
                        radius,
                        half_length,
                    } => GeometryInfo::Cylinder {
                        radius,
                        half_length,
                    },
                    ShapeGeometry::ConvexHull { points } => GeometryInfo::ConvexHull {
                        points: points.len(),
                    },
                },
                name: c.name,
                link: c.link,
            })
            .collect(),
        self_collision_pairs: module
            .self_collision_pairs()
            .into_iter()
            .map(|p| PairInfo {
                first: p.first,
                second: p.second,
                interaction_distance: p.interaction_distance,
                security_distance: p.security_distance,
            })
            .collect(),
        devices: module
            .devices()
            .into_iter()
            .map(|d| {
                let (kind, joint) = match d.kind {
                    DeviceKind::Speaker => ("speaker", None),
                    DeviceKind::Display => ("display", None),
                    DeviceKind::TouchSensor => ("touch_sensor", None),
                    DeviceKind::Gripper { joint } => ("gripper", Some(joint)),
                    DeviceKind::Led => ("led", None),
                    DeviceKind::Camera => ("camera", None),
                };
                DeviceInfo {
                    name: d.name,
                    link: d.link,
                    kind,
                    joint,
                }
            })
            .collect(),
    }
}
