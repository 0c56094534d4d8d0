//! tact-person: the simulated person of tact's scenes, as the simulation agent type
//! `seated_person` (`[[simulation.agents]] type = "seated_person"`, or the shorthand
//! `[simulation.human]`).
//!
//! - [`drive`]: the person's joint torques — every actuated joint a spring–damper about
//!   the initial posture with gravity compensation (`mode = "hold"`), or scripted torque
//!   profiles of time on some joints (`mode = "torque_profile"`);
//! - [`behaviour`]: what the person does of their own accord — looks at a robot frame
//!   (`look_at`), offers a hand when a robot asks (`hand_offer`), shifts slightly (`sway`).
//!
//! # Keys (the agent's table)
//! | key | default | meaning |
//! |---|---|---|
//! | `robot` | required | the robot (the human model) the person drives |
//! | `mode` | `"hold"` | `"hold"` / `"torque_profile"` |
//! | `stiffness` | 100 N·m/rad | joint spring of the posture hold |
//! | `damping` | 10 N·m·s/rad | joint damping of the posture hold |
//! | `gravity_compensation` | true | add each held joint's `c(q, v)` |
//! | `profile_damping` | 0.5 N·m·s/rad | damping of profile-driven joints |
//! | `[[profile]]` | | `{ joint, times [..] s, torques [..] N·m }` (needs `torque_profile`) |
//! | `head_frame` | `"HeadLink"` | the gaze frame, +x = gaze direction; the tracker's head |
//! | `pelvis_frame` | `"base_link"` | the tracker's pelvis |
//! | `[look_at]`, `[[hand_offer]]`, `[[sway]]` | none | see [`behaviour`] and the README |
//!
//! The link and joint names default to the bundled human model's (`HeadLink`,
//! `base_link`, `Head_0..2`, `r_gripper`/`l_gripper`); a person built on another model
//! names its own.

pub mod behaviour;
pub mod config;
pub mod drive;

use behaviour::Behaviour;
pub use behaviour::HandOfferStatus;
use config::{Mode, SeatedPersonConfig};
pub use drive::TorqueProfile;
use drive::{checked_profile, PersonDrive, PersonJoint};
use std::any::Any;
use tact_framework::agent::{AgentError, AgentSetup, AgentStep, SceneEvent, SimAgent};
use tact_framework::config::{typed, ConfigError};
use tact_framework::plugin::AgentType;

/// The registered type name.
pub const SEATED_PERSON: &str = "seated_person";

/// The simulated person: a joint drive and, optionally, a behaviour; see the crate docs.
pub struct SeatedPerson {
    robot: usize,
    drive: PersonDrive,
    behaviour: Option<Behaviour>,
    tracked: Option<(usize, usize)>,
}

impl std::fmt::Debug for SeatedPerson {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("SeatedPerson")
            .field("robot", &self.robot)
            .finish()
    }
}

impl SeatedPerson {
    /// The person from its table (see the crate docs), read on behalf of `setup.owner`.
    pub fn from_table(table: &toml::Table, setup: &AgentSetup<'_>) -> Result<Self, ConfigError> {
        let config = typed::read::<SeatedPersonConfig>(setup.owner, table)?;
        Self::build(config, setup)
    }

    /// The person from its configuration, for the scene `setup` describes.
    fn from_settings(h: &SeatedPersonConfig, setup: &AgentSetup<'_>) -> Result<Self, ConfigError> {
        let ctl = setup.ctl;
        let error = |key: &str, message: String| ConfigError {
            owner: setup.owner.to_string(),
            key: key.to_string(),
            message,
        };
        let hi = ctl.robot_index(&h.robot).ok_or_else(|| {
            let names: Vec<&str> = ctl.robots.iter().map(|r| r.name.as_str()).collect();
            error(
                "robot",
                format!("no robot '{}' (robots: {})", h.robot, names.join(", ")),
            )
        })?;
        let (stiffness, damping, gc) = (*h.stiffness, *h.damping, h.gravity_compensation);
        let robot = &ctl.robots[hi];
        let mut joints: Vec<(String, PersonJoint)> = robot
            .model
            .actuated_joints()
            .map(|j| {
                (
                    j.name.clone(),
                    PersonJoint {
                        q_index: j.q_index,
                        v_index: j.v_index,
                        hold: robot.q[j.q_index],
                        stiffness,
                        damping,
                        gravity_compensation: gc,
                        profile: None,
                    },
                )
            })
            .collect();
        if h.mode == Mode::Hold && !h.profile.is_empty() {
            return Err(error(
                "profile",
                "a profile needs mode = \"torque_profile\"".into(),
            ));
        }
        for (i, p) in h.profile.iter().enumerate() {
            let slot = joints
                .iter_mut()
                .find(|(n, _)| *n == p.joint)
                .ok_or_else(|| {
                    error(
                        &format!("profile[{i}].joint"),
                        format!("robot '{}' has no actuated joint '{}'", robot.name, p.joint),
                    )
                })?;
            let times = p.times.iter().map(|x| x.get()).collect();
            let torques = p.torques.iter().map(|x| x.get()).collect();
            let profile = checked_profile(times, torques)
                .map_err(|m| error(&format!("profile[{i}].times"), m))?;
            slot.1.profile = Some(profile);
            slot.1.stiffness = 0.0;
            slot.1.damping = *h.profile_damping;
            slot.1.gravity_compensation = false;
        }
        let drive = PersonDrive::new(joints.into_iter().map(|j| j.1).collect());
        let behaviour = Behaviour::from_config(h, setup.owner, ctl, hi, &drive)?;
        // The tracker's frames, when the model has them (a missing one is an error only
        // where it is used: by a tracker without frames of its own, or the gaze).
        let head = robot.frame(&h.head_frame);
        let pelvis = robot.frame(&h.pelvis_frame);
        Ok(SeatedPerson {
            robot: hi,
            drive,
            behaviour,
            tracked: pelvis.zip(head),
        })
    }

    /// The gaze windows of `look_at` scheduled so far, `(start, end)` (s).
    pub fn gaze_windows(&self) -> &[(f64, f64)] {
        self.behaviour.as_ref().map_or(&[], |b| b.gaze_windows())
    }

    /// What each `hand_offer` has done so far, in manifest order.
    pub fn hand_offers(&self) -> Vec<HandOfferStatus> {
        self.behaviour
            .as_ref()
            .map_or_else(Vec::new, |b| b.offer_statuses())
    }

    /// Drives `joint` by `profile` from now on (as in `torque_profile` mode).
    pub fn set_torque_profile(
        &mut self,
        model: &tact_framework::model::Model,
        joint: &str,
        profile: TorqueProfile,
    ) -> Result<(), String> {
        let b = model
            .joint_index(joint)
            .ok_or_else(|| format!("the person has no joint '{joint}'"))?;
        let v_index = model.joints[b].v_index;
        let profile = checked_profile(profile.times, profile.torques)?;
        let j = self
            .drive
            .joints_mut()
            .iter_mut()
            .find(|j| j.v_index == v_index)
            .ok_or_else(|| format!("joint '{joint}' is not actuated"))?;
        j.profile = Some(profile);
        j.stiffness = 0.0;
        j.gravity_compensation = false;
        Ok(())
    }
}

impl SimAgent for SeatedPerson {
    fn type_name(&self) -> &'static str {
        SEATED_PERSON
    }

    fn driven_robot(&self) -> Option<usize> {
        Some(self.robot)
    }

    fn tracked_frames(&self) -> Option<(usize, usize)> {
        self.tracked
    }

    fn on_event(&mut self, time: f64, event: &SceneEvent<'_>) {
        if let Some(b) = &mut self.behaviour {
            match *event {
                SceneEvent::Said { robot, text } => b.on_say(robot, text, time),
                SceneEvent::Shown { robot, .. } => b.on_display(robot, time),
            }
        }
    }

    fn step(&mut self, step: &mut AgentStep<'_>) -> Result<(), AgentError> {
        if let Some(b) = &mut self.behaviour {
            b.step(
                step.time,
                step.dt,
                step.scene,
                step.period_start,
                step.contacts,
                &mut self.drive,
            );
        }
        self.drive.write(step.time, step.drive);
        Ok(())
    }

    fn as_any(&self) -> &dyn Any {
        self
    }

    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

impl AgentType for SeatedPerson {
    const TYPE_NAME: &'static str = SEATED_PERSON;
    type Config = SeatedPersonConfig;

    fn build(config: SeatedPersonConfig, setup: &AgentSetup<'_>) -> Result<Self, ConfigError> {
        Self::from_settings(&config, setup)
    }
}

/// The first `seated_person` among `agents` (a simulator's), if any.
pub fn find_person(agents: &[Box<dyn SimAgent>]) -> Option<&SeatedPerson> {
    agents
        .iter()
        .find_map(|a| a.as_any().downcast_ref::<SeatedPerson>())
}

/// The first `seated_person` among `agents`, mutably.
pub fn find_person_mut(agents: &mut [Box<dyn SimAgent>]) -> Option<&mut SeatedPerson> {
    agents
        .iter_mut()
        .find_map(|a| a.as_any_mut().downcast_mut::<SeatedPerson>())
}

/// Registers the agent type `seated_person`.
fn register(r: &mut tact_framework::plugin::Registrar) {
    r.agent::<SeatedPerson>();
}

tact_framework::register_plugin!(register);
