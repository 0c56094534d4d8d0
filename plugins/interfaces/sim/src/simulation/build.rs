//! Building the simulated world from the `[simulation]` table: plants and their
//! actuators, agents, touches, obstacles, devices and the tracker.
//!
//! The table is read in one step as a [`SimulationConfig`] (every key checked, with its
//! path); each function below builds one part of the world from it.

use super::*;
use crate::settings::{
    triple, DriveName, MotorTable, ObstacleConfig, RobotSimConfig, SimulationConfig, TouchConfig,
    TrackerConfig,
};
use tact_framework::agent::{idle_drive, AgentSetup};
use tact_framework::config::typed;
use tact_framework::plugin::{make_agent, PluginError};

/// A configuration error at `key` (a dotted path in `[simulation]`).
fn error(key: impl Into<String>, message: impl Into<String>) -> ConfigError {
    ConfigError {
        owner: OWNER.into(),
        key: key.into(),
        message: message.into(),
    }
}

/// The index of the robot `name`, or an error at `key` listing the robots.
fn robot_index(ctl: &Controller, key: &str, name: &str) -> Result<usize, ConfigError> {
    ctl.robot_index(name).ok_or_else(|| {
        let names: Vec<&str> = ctl.robots.iter().map(|r| r.name.as_str()).collect();
        error(
            key,
            format!("no robot '{name}' (robots: {})", names.join(", ")),
        )
    })
}

/// The index of `robot`'s frame `name`, or an error at `key`.
fn frame_index(key: &str, robot: &Robot, name: &str) -> Result<usize, ConfigError> {
    robot
        .frame(name)
        .ok_or_else(|| error(key, format!("robot '{}' has no frame '{name}'", robot.name)))
}

/// The motor parameters of one joint from the robot's motor table (`module` or
/// `default`; an error at `key` for a joint the module's table lacks).
fn motor_params(
    table: MotorTable,
    robot: &Robot,
    joint: &str,
    effort: f64,
    key: &str,
) -> Result<MotorParams, ConfigError> {
    if table != MotorTable::Module {
        return Ok(MotorParams::default_for_effort(effort));
    }
    robot
        .module
        .as_ref()
        .and_then(|m| module_params_for_joint(m.as_ref(), joint))
        .ok_or_else(|| {
            error(
                key,
                match &robot.module {
                    Some(m) => format!(
                        "joint '{joint}' of robot '{}' is not in robot module '{}''s motor table",
                        robot.name,
                        m.name()
                    ),
                    None => format!(
                        "robot '{}' has no robot module, hence no motor table",
                        robot.name
                    ),
                },
            )
        })
}

/// The sensors, grippers and device names the robot modules declare.
struct DeclaredDevices {
    sensors: Vec<TouchSensor>,
    grippers: Vec<GripperDevice>,
    names: Vec<Option<Vec<String>>>,
}

impl Simulation {
    /// Builds the simulation of `ctl`'s robots from the manifest's `[simulation]` table.
    ///
    /// Plants start at rest at each robot's current control configuration `q`.
    pub fn from_config(
        table: &toml::Table,
        ctl: &Controller,
        seed: u64,
    ) -> Result<Simulation, ConfigError> {
        let cfg: SimulationConfig = typed::from_table(OWNER, table)?;
        Self::from_settings(&cfg, ctl, seed)
    }

    /// Builds the simulation from the `[simulation]` table already read.
    pub fn from_settings(
        cfg: &SimulationConfig,
        ctl: &Controller,
        seed: u64,
    ) -> Result<Simulation, ConfigError> {
        let agents = Self::build_agents(cfg, ctl)?;
        let driver = Self::drivers(&agents, ctl)?;
        let first_driven = agents.iter().find_map(|a| a.driven_robot());
        let (bodies, current_keys) = Self::build_bodies(cfg, ctl, &driver)?;
        let agent_drives: Vec<Vec<DrivenJoint>> = agents
            .iter()
            .map(|a| match a.driven_robot() {
                Some(ri) => idle_drive(&ctl.robots[ri].model, &ctl.robots[ri].q),
                None => Vec::new(),
            })
            .collect();
        let touches = cfg
            .touches
            .iter()
            .enumerate()
            .map(|(i, t)| Self::build_touch(t, &format!("touches[{i}]"), ctl))
            .collect::<Result<Vec<_>, _>>()?;
        let (contacts, obstacle_names) = Self::build_contacts(&cfg.obstacles, ctl)?;
        let devices = Self::declared_devices(ctl, &bodies);
        let tracker = match &cfg.tracker {
            None => None,
            Some(t) => Some(Tracker::new(
                Self::tracker_settings(t, ctl, first_driven, &agents)?,
                ctl.time,
            )),
        };
        let contact_human = first_driven.or(tracker.as_ref().map(|t| t.settings.human));

        Ok(Simulation {
            bodies,
            physics_dt: *cfg.physics_dt,
            time: ctl.time,
            touches,
            contacts,
            law: ContactLaw {
                stiffness: *cfg.contact_stiffness,
                damping: *cfg.contact_damping,
                friction: *cfg.contact_friction,
            },
            touch_threshold: *cfg.touch_threshold,
            tracker,
            sensors: devices.sensors,
            grippers: devices.grippers,
            declared_devices: devices.names,
            events: Vec::new(),
            rng: StdRng::seed_from_u64(seed),
            applied: Vec::new(),
            current_keys,
            agents,
            agent_drives,
            driver,
            agent_contacts: Vec::new(),
            agent_forces: Vec::new(),
            contact_human,
            obstacle_names,
            records: Vec::new(),
            period_human_force: 0.0,
            period_contacts: Vec::new(),
            step_contacts: Vec::new(),
        })
    }

    /// Per robot, the agent driving it; two agents on one robot are refused.
    fn drivers(
        agents: &[Box<dyn SimAgent>],
        ctl: &Controller,
    ) -> Result<Vec<Option<usize>>, ConfigError> {
        let mut driver: Vec<Option<usize>> = vec![None; ctl.robots.len()];
        for (k, a) in agents.iter().enumerate() {
            let Some(ri) = a.driven_robot() else { continue };
            if ri >= ctl.robots.len() {
                return Err(error(
                    "agents",
                    format!(
                        "agent {k} (`{}`) drives robot {ri}, beyond the {} robots",
                        a.type_name(),
                        ctl.robots.len()
                    ),
                ));
            }
            if let Some(first) = driver[ri] {
                return Err(error(
                    "agents",
                    format!(
                        "robot '{}' is driven by two agents ({first} and {k})",
                        ctl.robots[ri].name
                    ),
                ));
            }
            driver[ri] = Some(k);
        }
        Ok(driver)
    }

    /// Every robot's plant body, and the datastore key of its motor currents (empty for a
    /// robot without actuators).
    fn build_bodies(
        cfg: &SimulationConfig,
        ctl: &Controller,
        driver: &[Option<usize>],
    ) -> Result<(Vec<PlantBody>, Vec<String>), ConfigError> {
        for name in cfg.robots.keys() {
            robot_index(ctl, &format!("robots.{name}"), name)?;
        }
        let default = RobotSimConfig::default();
        let mut bodies = Vec::with_capacity(ctl.robots.len());
        let mut current_keys = Vec::new();
        for (ri, robot) in ctl.robots.iter().enumerate() {
            let rcfg = cfg.robots.get(&robot.name).unwrap_or(&default);
            let key = format!("robots.{}", robot.name);
            let driven = driver[ri].is_some();
            let drive = match rcfg.drive {
                None if driven => Drive::Agent,
                None | Some(DriveName::Actuators) => Drive::Actuators,
                Some(DriveName::Passive) => Drive::Passive,
                Some(DriveName::Kinematic) => Drive::Kinematic,
                Some(DriveName::Agent) if driven => Drive::Agent,
                Some(DriveName::Agent) => {
                    return Err(error(
                        format!("{key}.drive"),
                        "\"agent\" needs an agent driving the robot (else actuators, passive \
                         or kinematic)",
                    ))
                }
            };
            // A driven robot takes its drive from its agent only.
            if driven && drive != Drive::Agent {
                return Err(error(
                    format!("{key}.drive"),
                    format!(
                        "robot '{}' is driven by an agent, so its drive is \"agent\"",
                        robot.name
                    ),
                ));
            }
            let module_limits = robot
                .module
                .as_ref()
                .and_then(|m| m.base_limits())
                .unwrap_or(BaseLimits::GENERIC);
            let mut body = PlantBody::new(
                &robot.name,
                robot.model.clone(),
                &robot.q,
                drive,
                module_limits,
            );
            if body.base.is_some() {
                body.base = Some(rcfg.base.limits(module_limits));
                body.bumper_brake = rcfg.base.bumper_brake();
            }
            if drive == Drive::Actuators {
                let global = cfg.effects.over(EffectSwitches::ALL);
                body.set_actuators(Self::build_actuators(robot, rcfg, &key, global)?);
                current_keys.push(format!("{}.motor_currents", robot.name));
            } else {
                current_keys.push(String::new());
            }
            bodies.push(body);
        }
        Ok((bodies, current_keys))
    }

    /// The actuators of a robot from its `[simulation.robots.<name>]` table (at `key`).
    fn build_actuators(
        robot: &Robot,
        rcfg: &RobotSimConfig,
        key: &str,
        global: EffectSwitches,
    ) -> Result<Vec<JointActuator>, ConfigError> {
        let effects = rcfg.effects.over(global);
        let table = match rcfg.motors {
            // The module's table when it covers every actuated joint, else sized from
            // each joint's effort limit.
            MotorTable::Auto => {
                let covered = robot.module.as_ref().is_some_and(|m| {
                    robot
                        .model
                        .actuated_joints()
                        .all(|j| module_params_for_joint(m.as_ref(), &j.name).is_some())
                });
                if covered {
                    MotorTable::Module
                } else {
                    MotorTable::Default
                }
            }
            t => t,
        };
        for name in rcfg.joints.keys() {
            if robot.joint(name).is_none() {
                return Err(error(
                    format!("{key}.joints.{name}"),
                    format!("robot '{}' has no joint '{name}'", robot.name),
                ));
            }
        }
        let mut out = Vec::new();
        for j in robot.model.actuated_joints() {
            let mut p = motor_params(
                table,
                robot,
                &j.name,
                j.effort_limit,
                &format!("{key}.motors"),
            )?
            .with_effects(effects);
            if let Some(fb) = rcfg.feedback {
                p.feedback = fb.servo();
            }
            if let Some(jt) = rcfg.joints.get(&j.name) {
                p.kp = jt.kp.map_or(p.kp, |x| x.get());
                p.kd = jt.kd.map_or(p.kd, |x| x.get());
                p.backlash = jt.backlash.map_or(p.backlash, |x| x.get());
            }
            let q0 = robot.q[j.q_index];
            let actuator = Actuator::new(p, q0)
                .map_err(|e| error(format!("{key}.joints"), format!("joint '{}': {e}", j.name)))?;
            let b = robot.joint(&j.name).unwrap_or(usize::MAX);
            out.push(JointActuator {
                name: j.name.clone(),
                q_index: j.q_index,
                v_index: j.v_index,
                ref_slot: robot.reference_joints.iter().position(|&r| r == b),
                friction: actuator.link_friction(),
                actuator,
                target: q0.clamp(j.lower, j.upper),
                override_target: None,
            });
        }
        Ok(out)
    }

    /// A scripted touch (`[[simulation.touches]]`, at `key`).
    fn build_touch(t: &TouchConfig, key: &str, ctl: &Controller) -> Result<Touch, ConfigError> {
        let ri = robot_index(ctl, &format!("{key}.robot"), &t.robot)?;
        let robot = &ctl.robots[ri];
        let frame = frame_index(&format!("{key}.frame"), robot, &t.frame)?;
        let force = t.force.map(|f| f.get());
        Ok(Touch {
            robot: ri,
            body: robot.model.frames[frame].body,
            frame,
            point: Vector3::from(triple(&t.point)),
            force: Vector3::from(force),
            start: *t.start,
            // Unset: the touch lasts for ever.
            duration: t.duration.map_or(f64::INFINITY, |d| d.get()),
            ramp: *t.ramp,
        })
    }

    /// The contact world (every robot shape, then the obstacles) and the obstacles' names.
    fn build_contacts(
        obstacles: &[ObstacleConfig],
        ctl: &Controller,
    ) -> Result<(ContactWorld, Vec<String>), ConfigError> {
        let mut shapes = Vec::new();
        for (ri, robot) in ctl.robots.iter().enumerate() {
            for s in &robot.shapes {
                shapes.push(ContactShape {
                    owner: Owner::Robot {
                        robot: ri,
                        body: robot.model.frames[s.frame].body,
                        frame: s.frame,
                    },
                    placement: s.placement,
                    radius: bounding_radius(&s.shape),
                    shape: s.shape.clone(),
                });
            }
        }
        let mut names = Vec::new();
        for (i, o) in obstacles.iter().enumerate() {
            let key = format!("obstacles[{i}]");
            let name = o.name.clone().unwrap_or_else(|| format!("obstacle{i}"));
            let geometry = o.geometry().map_err(|missing| {
                error(
                    format!("{key}.{missing}"),
                    format!(
                        "missing (a {} needs `{missing}`)",
                        format!("{:?}", o.shape).to_lowercase()
                    ),
                )
            })?;
            let shape = Shape::new(&name, &geometry)
                .map_err(|e| error(format!("{key}.shape"), e.to_string()))?;
            shapes.push(ContactShape {
                owner: Owner::Obstacle(names.len()),
                placement: o.pose(),
                radius: bounding_radius(&shape),
                shape,
            });
            names.push(name);
        }
        Ok((ContactWorld::new(shapes), names))
    }

    /// The devices the robot modules declare: touch sensors, grippers (on an actuated
    /// joint) and every device name.
    fn declared_devices(ctl: &Controller, bodies: &[PlantBody]) -> DeclaredDevices {
        let mut out = DeclaredDevices {
            sensors: Vec::new(),
            grippers: Vec::new(),
            names: Vec::new(),
        };
        for (ri, robot) in ctl.robots.iter().enumerate() {
            let Some(module) = &robot.module else {
                out.names.push(None);
                continue;
            };
            let decls = module.devices();
            out.names
                .push(Some(decls.iter().map(|d| d.name.clone()).collect()));
            for d in decls {
                let Some(frame) = robot.frame(&d.link) else {
                    continue;
                };
                match &d.kind {
                    DeviceKind::TouchSensor => out.sensors.push(TouchSensor {
                        robot: ri,
                        key: format!("{}.touch.{}", robot.name, d.name),
                        device: d.name.clone(),
                        body: robot.model.frames[frame].body,
                        peak_force: 0.0,
                        pressed: false,
                        bumper: BumperSector::from_name(&d.name),
                    }),
                    DeviceKind::Gripper { joint } => {
                        let found = bodies[ri].actuators.iter().position(|a| &a.name == joint);
                        if let (Some(actuator), Some(b)) = (found, robot.joint(joint)) {
                            let j = &robot.model.joints[b];
                            out.grippers.push(GripperDevice {
                                robot: ri,
                                device: d.name.clone(),
                                actuator,
                                lower: j.lower,
                                upper: j.upper,
                            });
                        }
                    }
                    _ => {}
                }
            }
        }
        out
    }

    /// The tracker's settings from `[simulation.tracker]`.
    fn tracker_settings(
        t: &TrackerConfig,
        ctl: &Controller,
        human: Option<usize>,
        agents: &[Box<dyn SimAgent>],
    ) -> Result<TrackerSettings, ConfigError> {
        let key = |k: &str| format!("tracker.{k}");
        let human = match &t.human {
            Some(n) => robot_index(ctl, &key("human"), n)?,
            None => {
                human.ok_or_else(|| error(key("human"), "missing (and no agent drives a robot)"))?
            }
        };
        let robot = match &t.robot {
            Some(n) => robot_index(ctl, &key("robot"), n)?,
            None => (0..ctl.robots.len())
                .find(|&i| i != human)
                .ok_or_else(|| error(key("robot"), "missing (no robot besides the tracked one)"))?,
        };
        let r = &ctl.robots[robot];
        let camera_name = match &t.camera_frame {
            Some(c) => c.clone(),
            None => r
                .module
                .as_ref()
                .and_then(|m| {
                    m.devices()
                        .into_iter()
                        .find(|d| d.kind == DeviceKind::Camera)
                        .map(|d| d.link)
                })
                .ok_or_else(|| {
                    error(
                        key("camera_frame"),
                        "missing (the robot declares no camera)",
                    )
                })?,
        };
        let h = &ctl.robots[human];
        // The frames the agent driving the tracked robot follows, if it names them.
        let agent_frames = agents
            .iter()
            .filter(|a| a.driven_robot() == Some(human))
            .find_map(|a| a.tracked_frames());
        let no_frames = format!(
            "missing (and no agent driving robot '{}' names the frames to track)",
            h.name
        );
        let tracked = |k: &str, given: &Option<String>, from_agent: Option<usize>| match given {
            Some(n) => frame_index(&key(k), h, n),
            None => from_agent.ok_or_else(|| error(key(k), no_frames.as_str())),
        };
        Ok(TrackerSettings {
            robot,
            camera_frame: frame_index(&key("camera_frame"), r, &camera_name)?,
            human,
            pelvis_frame: tracked("pelvis_frame", &t.pelvis_frame, agent_frames.map(|f| f.0))?,
            head_frame: tracked("head_frame", &t.head_frame, agent_frames.map(|f| f.1))?,
            rate: *t.rate,
            latency: *t.latency,
            noise_position: *t.noise_position,
            noise_angle: *t.noise_angle,
            dropout_probability: *t.dropout_probability,
            min_range: *t.min_range,
            // Unset: no far limit.
            max_range: t.max_range.map_or(f64::INFINITY, |m| m.get()),
            field_of_view: t.field_of_view_deg.to_radians(),
            occlusions: t
                .occlusions
                .iter()
                .map(|o| (*o.start, *o.start + *o.duration))
                .collect(),
        })
    }
}

/// The agent type `[simulation.human]` is shorthand for: the tables written before
/// agents were a plugin kind.
const HUMAN_SHORTHAND_TYPE: &str = "seated_person";

impl Simulation {
    /// The agents of `[simulation.human]` (first) and `[[simulation.agents]]`, built by
    /// their registered types.
    fn build_agents(
        cfg: &SimulationConfig,
        ctl: &Controller,
    ) -> Result<Vec<Box<dyn SimAgent>>, ConfigError> {
        let mut tables: Vec<(String, String, &toml::Table)> = Vec::new();
        if let Some(h) = &cfg.human {
            let owner = format!("{OWNER} `human`");
            tables.push((owner, HUMAN_SHORTHAND_TYPE.to_string(), &h.0));
        }
        for (i, a) in cfg.agents.iter().enumerate() {
            let owner = format!("{OWNER} `agents[{i}]`");
            let ty = match a.0.get("type") {
                Some(toml::Value::String(s)) => s.clone(),
                Some(v) => {
                    return Err(ConfigError {
                        owner,
                        key: "type".into(),
                        message: format!("expected a string, found {}", v.type_str()),
                    })
                }
                None => {
                    return Err(ConfigError {
                        owner,
                        key: "type".into(),
                        message: "missing (expected a string)".into(),
                    })
                }
            };
            tables.push((owner, ty, &a.0));
        }
        let mut agents = Vec::with_capacity(tables.len());
        for (owner, ty, table) in tables {
            let setup = AgentSetup { ctl, owner: &owner };
            let agent = make_agent(&ty, table, &setup).map_err(|e| match e {
                PluginError::Config(c) => c,
                other => ConfigError {
                    owner: owner.clone(),
                    key: "type".into(),
                    message: other.to_string(),
                },
            })?;
            agents.push(agent);
        }
        Ok(agents)
    }
}
