//! What the simulated person does of their own accord: looks at a robot frame, offers a
//! hand, shifts slightly (SPEC §6; thesis §4.4–4.5 and A.4).
//!
//! Every behaviour acts only through the hold targets of the person's drive
//! (the `drive` module): the joints stay compliant springs about a moving posture, so the
//! robot can still push the person and feels the person push back.
//!
//! - **Gaze** (`look_at`): during a window of `duration` s starting `delay` s after the
//!   robot's first display command (or after the start), the head joints' targets approach,
//!   first-order with time constant `time_constant`, the angles that point the head frame's
//!   +x axis (the gaze direction of the human model, which faces +x at q = 0) at the robot
//!   frame, recomputed every control period from the current poses (a damped least-squares
//!   pointing IK on the head joints, within their limits). Outside the window the targets
//!   return, with the same time constant, to the initial posture: the person looks straight
//!   ahead again.
//! - **Hand offer** (`hand_offer`): `delay` s after a speaker of the robot says a text that
//!   contains `when_said` (case-insensitive), the hand frame's target is the robot frame's
//!   position at that instant (plus `offset`, robot-frame axes), solved once by a
//!   damped least-squares IK of the arm (the joints between the hand frame and the trunk,
//!   projected on their limits each iteration), with a second solution `standoff` m short
//!   of it: back towards the hand, or along `approach` (a world direction, e.g. `[0, 0, 1]`
//!   to come down onto the target from above, clear of the robot's body below it). The
//!   arm's targets follow a minimum-jerk profile to the
//!   short solution over `duration` s (through `via`, a point in the person's `base_link`
//!   frame reached at half time, when the straight way from the rest pose would sweep
//!   the hand past the robot's body), then the hand is placed: the targets move on
//!   towards the full solution at `approach_speed` (the hand arrives after
//!   `duration + standoff / approach_speed`), and once the arm touches the robot the
//!   progress is regulated so that the contact force settles on `press_force` (the person
//!   rests the hand on the robot's rather than pushing through it; with the target inside
//!   the robot's shapes the hold springs alone would press with tens of newtons). A touch
//!   during the fast reach ends it: with an `approach` the hand goes to the standoff point
//!   and is placed from there (backing off along that path then always frees it), without
//!   one it is placed from where it touched. The
//!   regulation acts on the force low-passed over 0.1 s and moves the hand
//!   back no faster than it comes, so the penalty contact's bounce does not set up a
//!   limit cycle. Touching
//!   during the fast reach stops it where the hand is and starts the placing from there.
//!   The hand stays, compliant, for `hold` s (default for ever), then returns over
//!   `duration` s to the rest posture.
//! - **Sway** (`sway`): `amplitude · sin(2π (t − t₀) / period + phase)` is added to a
//!   joint's target.

use super::config::{triple, After, Hand, SeatedPersonConfig};
use super::drive::PersonDrive;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use std::sync::Arc;
use tact_framework::agent::{BodyContact, ContactSide, SceneView};
use tact_framework::config::ConfigError;
use tact_framework::controller::Controller;
use tact_framework::dynamics::{self, Data};
use tact_framework::model::Model;
use tact_framework::robot::Robot;

/// What starts the gaze window.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum LookTrigger {
    /// The robot's first display command.
    Display,
    /// The start of the simulation.
    Start,
}

/// One joint of a kinematic chain of the human.
#[derive(Clone, Copy, Debug)]
struct ChainJoint {
    /// Index into the human drive's joints (and `Behaviour::base`).
    drive: usize,
    /// Configuration index.
    q_index: usize,
    /// Velocity column.
    v_index: usize,
    /// Position limits (rad).
    lower: f64,
    upper: f64,
}

/// The gaze behaviour.
#[derive(Clone, Debug)]
struct LookAt {
    robot: usize,
    frame: usize,
    head_frame: usize,
    delay: f64,
    duration: f64,
    trigger: LookTrigger,
    retrigger: bool,
    time_constant: f64,
    joints: Vec<ChainJoint>,
    /// Start of the current (or next) window.
    start: Option<f64>,
    /// Head angles that point at the frame, per joint (updated every control period).
    desired: Vec<f64>,
    /// Every window scheduled so far.
    windows: Vec<(f64, f64)>,
}

/// Where a hand offer is in its course.
#[derive(Clone, Debug, PartialEq)]
enum OfferPhase {
    Waiting,
    Triggered {
        at: f64,
    },
    /// Minimum jerk from `from` to `pre` (short of the target), from `start`.
    Reaching {
        start: f64,
    },
    /// Placing the hand on the robot and holding it there, from `since`: along
    /// `from → to` at the approach speed, held back by the press regulation.
    Placing {
        since: f64,
    },
    /// Minimum jerk through the return legs back to the rest posture, from `start`.
    Returning {
        start: f64,
    },
    Done,
}

/// A hand offer.
#[derive(Clone, Debug)]
struct HandOffer {
    when_said: String,
    robot: usize,
    frame: usize,
    hand_frame: usize,
    offset: Vector3<f64>,
    delay: f64,
    duration: f64,
    hold: f64,
    stiffness: Option<f64>,
    joints: Vec<ChainJoint>,
    /// The arm's bodies (the subtree of its first joint): its contacts with the robot
    /// are the pressure the person feels.
    arm_bodies: Vec<usize>,
    /// Contact force (N) the person presses with at most, by holding the arm back.
    press_force: f64,
    /// Distance (m) short of the target at which the fast reach ends.
    standoff: f64,
    /// World direction (unit) from the target to the end of the fast reach; `None`: back
    /// towards where the hand starts.
    approach: Option<Vector3<f64>>,
    /// Point in the person's base frame the fast reach passes through at half time.
    via: Option<Vector3<f64>>,
    /// The person's base frame (for `via`).
    base_frame: usize,
    /// The arm's contact force with the robot, low-passed (N).
    pressure: f64,
    /// Speed (m/s) of the final, placing approach.
    approach_speed: f64,
    /// Progress (0 to 1) along the placing path `from → to`.
    reach: f64,
    /// Hand travel (m) of the placing path, for its progress rate.
    path_length: f64,
    /// Joint targets: start of the current motion, end of the fast reach, on the target.
    from: Vec<f64>,
    pre: Vec<f64>,
    to: Vec<f64>,
    /// Joint targets at `via` (empty without one).
    mid: Vec<f64>,
    /// Postures of the return, first to last (the rest posture): back up the placing path
    /// to the standoff point with an `approach`, through `via`, then to rest.
    legs: Vec<Vec<f64>>,
    phase: OfferPhase,
    status: HandOfferStatus,
}

/// Rate (1/(N·s)) at which the placing progress falls per newton of excess pressure
/// (rises per newton short of it, up to the approach speed): the last few centimetres of
/// the path against the series of the arm's hold springs and the contact (≈ 800 N/m) give
/// ≈ 30 N per unit of progress, so the pressure settles with a time constant of ≈ 0.3 s.
const PRESS_GAIN: f64 = 0.1;

/// Time constant (s) of the low-pass on the contact force the press regulation acts on:
/// the penalty contact's bounce (a hand landing at a few cm/s rings at ≈ 5 Hz between a
/// few and 15 N) averaged out, still well under the regulation's ≈ 0.3 s.
const PRESS_FILTER: f64 = 0.1;

/// What a hand offer has done so far (for tests and reports).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HandOfferStatus {
    /// Time of the matching speech (s).
    pub triggered_at: Option<f64>,
    /// Time the hand started to move (s): when the target was computed.
    pub started_at: Option<f64>,
    /// The hand frame's target position, world frame (m).
    pub target: Option<Vector3<f64>>,
    /// Distance (m) between the IK solution's hand position and the target.
    pub ik_residual: Option<f64>,
    /// The arm joints' targets from the IK, `(joint name, rad)`.
    pub joint_targets: Vec<(String, f64)>,
    /// Progress (0 to 1) of the placing approach from where the fast reach ended (or the
    /// hand first touched the robot) to the IK targets; below 1 while the hand would press
    /// harder than `press_force`.
    pub reach: f64,
}

/// A slow sinusoidal shift of one joint's target.
#[derive(Clone, Copy, Debug)]
struct Sway {
    drive: usize,
    amplitude: f64,
    period: f64,
    phase: f64,
}

/// The person's behaviour; see the module documentation.
#[derive(Clone, Debug)]
pub(crate) struct Behaviour {
    human: usize,
    model: Arc<Model>,
    data: Data,
    jac: DMatrix<f64>,
    q_work: DVector<f64>,
    /// Joint names of the drive joints.
    names: Vec<String>,
    /// Initial hold targets (the posture the person returns to).
    rest: Vec<f64>,
    /// Current targets before sway.
    base: Vec<f64>,
    /// The drive joints' own stiffnesses (N·m/rad).
    rest_stiffness: Vec<f64>,
    t0: f64,
    look: Option<LookAt>,
    offers: Vec<HandOffer>,
    sways: Vec<Sway>,
}

/// Minimum-jerk profile `10 s³ − 15 s⁴ + 6 s⁵` of the normalised time, clamped to [0, 1].
pub(crate) fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 + s * (-15.0 + 6.0 * s))
}

impl Behaviour {
    /// The behaviour from the person's configuration (`h`, read on behalf of `owner`), or
    /// `None` when it configures none.
    pub fn from_config(
        h: &SeatedPersonConfig,
        owner: &str,
        ctl: &Controller,
        human: usize,
        drive: &PersonDrive,
    ) -> Result<Option<Behaviour>, ConfigError> {
        if h.look_at.is_none() && h.hand_offer.items.is_empty() && h.sway.is_empty() {
            return Ok(None);
        }
        let error = |key: &str, message: String| ConfigError {
            owner: owner.to_string(),
            key: key.to_string(),
            message,
        };
        let robot = &ctl.robots[human];
        let model = Arc::clone(&robot.model);
        let names: Vec<String> = drive
            .joints()
            .iter()
            .map(|j| {
                model
                    .actuated_joints()
                    .find(|a| a.q_index == j.q_index)
                    .map_or_else(String::new, |a| a.name.clone())
            })
            .collect();
        let rest: Vec<f64> = drive.joints().iter().map(|j| j.hold).collect();
        let chain_of = |key: &str, joint: &str| -> Result<ChainJoint, ConfigError> {
            let i = names.iter().position(|n| n == joint).ok_or_else(|| {
                error(
                    key,
                    format!("robot '{}' has no actuated joint '{joint}'", robot.name),
                )
            })?;
            let b = model.joint_index(joint).unwrap_or(0);
            let j = &model.joints[b];
            Ok(ChainJoint {
                drive: i,
                q_index: j.q_index,
                v_index: j.v_index,
                lower: j.lower,
                upper: j.upper,
            })
        };
        let robot_of = |key: &str, name: &str| -> Result<usize, ConfigError> {
            ctl.robot_index(name).ok_or_else(|| {
                let all: Vec<&str> = ctl.robots.iter().map(|r| r.name.as_str()).collect();
                error(
                    key,
                    format!("no robot '{name}' (robots: {})", all.join(", ")),
                )
            })
        };
        let frame_of = |key: &str, r: &Robot, name: &str| {
            r.frame(name)
                .ok_or_else(|| error(key, format!("robot '{}' has no frame '{name}'", r.name)))
        };
        let head_name = h.head_frame.as_str();
        // Needed by the gaze and the hand offers (the arm is what moves the hand but not
        // the head), not by sway alone.
        let head = frame_of("head_frame", robot, head_name);

        let look = match &h.look_at {
            None => None,
            Some(l) => {
                let head_frame = head.clone()?;
                let ri = robot_of("look_at.robot", &l.robot)?;
                let frame = frame_of("look_at.frame", &ctl.robots[ri], &l.frame)?;
                let trigger = match l.after {
                    After::Display => LookTrigger::Display,
                    After::Start => LookTrigger::Start,
                };
                let mut joints = Vec::new();
                for n in &l.joints {
                    let c = chain_of("look_at.joints", n)?;
                    let moves_head = model
                        .joint_index(n)
                        .is_some_and(|j| model.is_ancestor(j, model.frames[head_frame].body));
                    if !moves_head {
                        return Err(error(
                            "look_at.joints",
                            format!("joint '{n}' does not move the head frame '{head_name}'"),
                        ));
                    }
                    joints.push(c);
                }
                let delay = *l.delay;
                let start = (trigger == LookTrigger::Start).then_some(ctl.time + delay);
                let duration = *l.duration;
                Some(LookAt {
                    robot: ri,
                    frame,
                    head_frame,
                    delay,
                    duration,
                    trigger,
                    retrigger: l.retrigger,
                    time_constant: *l.time_constant,
                    desired: joints.iter().map(|j| rest[j.drive]).collect(),
                    joints,
                    start,
                    windows: start.map(|s| vec![(s, s + duration)]).unwrap_or_default(),
                })
            }
        };

        let mut offers = Vec::new();
        for (i, o) in h.hand_offer.items.iter().enumerate() {
            let at = h.hand_offer.key("hand_offer", i);
            let k = |key: &str| format!("{at}.{key}");
            let when_said = o.when_said.to_lowercase();
            if when_said.is_empty() {
                return Err(error(&k("when_said"), "must not be empty".into()));
            }
            let ri = robot_of(&k("robot"), &o.robot)?;
            let frame = frame_of(&k("frame"), &ctl.robots[ri], &o.frame)?;
            let default_hand = match o.hand {
                Hand::Left => "l_gripper",
                Hand::Right => "r_gripper",
            };
            let hand_name = o.hand_frame.as_deref().unwrap_or(default_hand);
            let key = if o.hand_frame.is_some() {
                k("hand_frame")
            } else {
                k("hand")
            };
            let hand_frame = frame_of(&key, robot, hand_name)?;
            // The arm: the joints that move the hand but not the head (the trunk moves both).
            let hand_body = model.frames[hand_frame].body;
            let head_body = model.frames[head.clone()?].body;
            let mut joints = Vec::new();
            for b in model.supports(hand_body) {
                if model.is_ancestor(b, head_body) {
                    continue;
                }
                let name = &model.joints[b].name;
                if let Some(i) = names.iter().position(|n| n == name) {
                    joints.push(chain_of(&key, &names[i])?);
                }
            }
            if joints.is_empty() {
                return Err(error(
                    &key,
                    format!("no arm joint moves '{hand_name}' apart from the head"),
                ));
            }
            let approach = match &o.approach {
                None => None,
                Some(a) => {
                    let a = Vector3::from(triple(a));
                    if a.norm() <= 1e-9 {
                        return Err(error(&k("approach"), "must not be the zero vector".into()));
                    }
                    Some(a.normalize())
                }
            };
            let first = model.joint_index(&names[joints[0].drive]).unwrap_or(0);
            offers.push(HandOffer {
                arm_bodies: model.subtree(first).collect(),
                press_force: *o.press_force,
                standoff: *o.standoff,
                approach,
                pressure: 0.0,
                via: o.via.as_ref().map(|v| Vector3::from(triple(v))),
                base_frame: match o.via {
                    Some(_) => frame_of(&k("via"), robot, "base_link")?,
                    None => 0,
                },
                mid: Vec::new(),
                legs: Vec::new(),
                approach_speed: *o.approach_speed,
                reach: 0.0,
                path_length: 0.0,
                from: Vec::new(),
                pre: Vec::new(),
                to: Vec::new(),
                when_said,
                robot: ri,
                frame,
                hand_frame,
                offset: Vector3::from(triple(&o.offset)),
                delay: *o.delay,
                duration: *o.duration,
                // Unset: held until the robot lets go.
                hold: o.hold.map_or(f64::INFINITY, |x| x.get()),
                stiffness: o.stiffness.map(|x| x.get()),
                joints,
                phase: OfferPhase::Waiting,
                status: HandOfferStatus::default(),
            });
        }

        let mut sways = Vec::new();
        for (i, s) in h.sway.iter().enumerate() {
            let c = chain_of(&format!("sway[{i}].joint"), &s.joint)?;
            sways.push(Sway {
                drive: c.drive,
                amplitude: *s.amplitude,
                period: *s.period,
                phase: *s.phase,
            });
        }

        let nv = model.nv;
        Ok(Some(Behaviour {
            human,
            data: Data::new(&model),
            jac: DMatrix::zeros(6, nv),
            q_work: robot.q.clone(),
            names,
            base: rest.clone(),
            rest,
            rest_stiffness: drive.joints().iter().map(|j| j.stiffness).collect(),
            t0: ctl.time,
            look,
            offers,
            sways,
            model,
        }))
    }

    /// A robot's display showed something at time `t`.
    pub fn on_display(&mut self, robot: usize, t: f64) {
        let Some(l) = &mut self.look else { return };
        if l.trigger != LookTrigger::Display || l.robot != robot {
            return;
        }
        let free = match l.start {
            None => true,
            Some(s) => l.retrigger && t >= s + l.duration,
        };
        if free {
            let s = t + l.delay;
            l.start = Some(s);
            l.windows.push((s, s + l.duration));
        }
    }

    /// A robot's speaker said `text` at time `t`.
    pub fn on_say(&mut self, robot: usize, text: &str, t: f64) {
        let lower = text.to_lowercase();
        for o in &mut self.offers {
            if o.phase == OfferPhase::Waiting && o.robot == robot && lower.contains(&o.when_said) {
                o.phase = OfferPhase::Triggered { at: t };
                o.status.triggered_at = Some(t);
            }
        }
    }

    /// The gaze windows scheduled so far, `(start, end)` in s.
    pub fn gaze_windows(&self) -> &[(f64, f64)] {
        self.look.as_ref().map_or(&[], |l| &l.windows)
    }

    /// The hand offers' statuses, in manifest order.
    pub fn offer_statuses(&self) -> Vec<HandOfferStatus> {
        self.offers.iter().map(|o| o.status.clone()).collect()
    }

    /// Advances the behaviour over one physics step `[t, t + h)` and writes the drive's
    /// hold targets; `new_period` on the first step of a control period (when the gaze
    /// angles are recomputed). The bodies' kinematics must be current.
    pub fn step(
        &mut self,
        t: f64,
        h: f64,
        scene: &dyn SceneView,
        new_period: bool,
        contacts: &[BodyContact],
        drive: &mut PersonDrive,
    ) {
        self.step_look(t, h, scene, new_period);
        self.step_offers(t, h, scene, contacts);
        for (i, j) in drive.joints_mut().iter_mut().enumerate() {
            j.hold = self.base[i];
        }
        // An offered arm may be held softer or firmer than the rest of the body while the
        // hand is out (moving there or resting on the robot).
        for o in &self.offers {
            let out = matches!(
                o.phase,
                OfferPhase::Reaching { .. } | OfferPhase::Placing { .. }
            );
            if let Some(k) = o.stiffness {
                for j in &o.joints {
                    drive.joints_mut()[j.drive].stiffness =
                        if out { k } else { self.rest_stiffness[j.drive] };
                }
            }
        }
        for s in &self.sways {
            let phase = std::f64::consts::TAU * (t - self.t0) / s.period + s.phase;
            drive.joints_mut()[s.drive].hold += s.amplitude * phase.sin();
        }
    }

    fn step_look(&mut self, t: f64, h: f64, scene: &dyn SceneView, new_period: bool) {
        let Some(l) = &self.look else { return };
        let active = l.start.is_some_and(|s| t >= s && t < s + l.duration);
        if active && new_period {
            let target = scene.frame_placement(l.robot, l.frame).translation;
            let (joints, head_frame) = (l.joints.clone(), l.head_frame);
            let start: Vec<f64> = self
                .look
                .as_ref()
                .map_or_else(Vec::new, |l| l.desired.clone());
            let q = scene.q(self.human);
            let desired = self.point_head(q, &joints, head_frame, &target, &start);
            if let Some(l) = &mut self.look {
                l.desired = desired;
            }
        }
        let Some(l) = &self.look else { return };
        let alpha = 1.0 - (-h / l.time_constant).exp();
        for (k, j) in l.joints.iter().enumerate() {
            let goal = if active {
                l.desired[k]
            } else {
                self.rest[j.drive]
            };
            self.base[j.drive] += alpha * (goal - self.base[j.drive]);
        }
    }

    /// Contact force (N) between the arm of offer `k` and its robot at the last step.
    fn arm_pressure(&self, k: usize, contacts: &[BodyContact]) -> f64 {
        let o = &self.offers[k];
        let arm = |x: ContactSide| {
            matches!(x, ContactSide::Robot { robot, body }
                if robot == self.human && o.arm_bodies.contains(&body))
        };
        let other =
            |x: ContactSide| matches!(x, ContactSide::Robot { robot, .. } if robot == o.robot);
        contacts
            .iter()
            .filter(|c| (arm(c.a) && other(c.b)) || (arm(c.b) && other(c.a)))
            .map(|c| c.force)
            .sum()
    }

    fn step_offers(&mut self, t: f64, h: f64, scene: &dyn SceneView, contacts: &[BodyContact]) {
        for k in 0..self.offers.len() {
            match self.offers[k].phase.clone() {
                OfferPhase::Waiting | OfferPhase::Done => continue,
                OfferPhase::Triggered { at } => {
                    if t + 1e-9 >= at + self.offers[k].delay {
                        self.start_offer(k, t, scene);
                    }
                }
                OfferPhase::Reaching { start } => {
                    let q = scene.q(self.human);
                    let o = &mut self.offers[k];
                    let done = t - start >= o.duration;
                    let u = (t - start) / o.duration;
                    // Through the via point: two minimum-jerk halves, at rest in between.
                    let (a, b, s) = match o.mid.is_empty() {
                        true => (&o.from, &o.pre, min_jerk(u)),
                        false if u < 0.5 => (&o.from, &o.mid, min_jerk(2.0 * u)),
                        false => (&o.mid, &o.pre, min_jerk(2.0 * u - 1.0)),
                    };
                    for (i, j) in o.joints.iter().enumerate() {
                        self.base[j.drive] = a[i] + s * (b[i] - a[i]);
                    }
                    // Feeling the robot before the end of the reach: with an `approach`
                    // the person goes to the standoff point (clear of the robot on the
                    // approach side) and places the hand from there, so that backing off
                    // along the placing path always frees it; without, they stop where
                    // the hand is and place it from there.
                    let touched = self.arm_pressure(k, contacts) > 0.0;
                    let o = &mut self.offers[k];
                    if touched && o.approach.is_none() {
                        o.from = o.joints.iter().map(|j| q[j.q_index]).collect();
                        o.path_length = o.path_length.min(o.standoff).max(0.01);
                    } else if touched || done {
                        o.from.clone_from(&o.pre);
                    }
                    if touched || done {
                        o.phase = OfferPhase::Placing { since: t };
                        o.reach = 0.0;
                        o.pressure = 0.0;
                    }
                }
                OfferPhase::Placing { since } => {
                    let f = self.arm_pressure(k, contacts);
                    let o = &mut self.offers[k];
                    o.pressure += (1.0 - (-h / PRESS_FILTER).exp()) * (f - o.pressure);
                    let creep = o.approach_speed / o.path_length.max(1e-3);
                    // Free (no contact yet) the hand creeps on at the approach speed; in
                    // contact it goes on or back by the filtered pressure, never faster.
                    let rate = if o.press_force.is_finite() && (f > 0.0 || o.pressure > 0.05) {
                        (PRESS_GAIN * (o.press_force - o.pressure)).clamp(-creep, creep)
                    } else {
                        creep
                    };
                    o.reach = (o.reach + rate * h).clamp(0.0, 1.0);
                    o.status.reach = o.reach;
                    for (i, j) in o.joints.iter().enumerate() {
                        self.base[j.drive] = o.from[i] + o.reach * (o.to[i] - o.from[i]);
                    }
                    if t - since >= o.hold {
                        let mut legs = vec![o.joints.iter().map(|j| self.base[j.drive]).collect()];
                        if o.approach.is_some() {
                            legs.push(o.pre.clone());
                        }
                        if !o.mid.is_empty() {
                            legs.push(o.mid.clone());
                        }
                        legs.push(o.joints.iter().map(|j| self.rest[j.drive]).collect());
                        o.legs = legs;
                        o.phase = OfferPhase::Returning { start: t };
                    }
                }
                OfferPhase::Returning { start } => {
                    let o = &mut self.offers[k];
                    // Each leg a minimum-jerk move over an equal share of `duration`.
                    let n = o.legs.len() - 1;
                    let u = ((t - start) / o.duration).clamp(0.0, 1.0) * n as f64;
                    let leg = (u.floor() as usize).min(n - 1);
                    let s = min_jerk(u - leg as f64);
                    let (a, b) = (&o.legs[leg], &o.legs[leg + 1]);
                    for (i, j) in o.joints.iter().enumerate() {
                        self.base[j.drive] = a[i] + s * (b[i] - a[i]);
                    }
                    if t - start >= o.duration {
                        o.phase = OfferPhase::Done;
                    }
                }
            }
        }
    }

    /// Solves offer `k`'s targets at time `t` and starts its reach: the IK on the robot
    /// frame's current position, and a second one `standoff` short of it, back towards
    /// where the hand is.
    fn start_offer(&mut self, k: usize, t: f64, scene: &dyn SceneView) {
        let o = &self.offers[k];
        let target = scene
            .frame_placement(o.robot, o.frame)
            .transform_point(&o.offset);
        let (joints, hand, standoff) = (o.joints.clone(), o.hand_frame, o.standoff);
        let (approach, via, base_frame) = (o.approach, o.via, o.base_frame);
        let q = scene.q(self.human).clone();
        dynamics::forward_kinematics(&self.model, &mut self.data, &q);
        let via_point = via.map(|v| {
            dynamics::frame_placement(&self.model, &self.data, base_frame).transform_point(&v)
        });
        let now = dynamics::frame_placement(&self.model, &self.data, hand).translation;
        let back = via_point.unwrap_or(now) - target;
        let pre_point = match approach {
            Some(a) => target + a * standoff,
            None if back.norm() > standoff => target + back.normalize() * standoff,
            None => now,
        };
        let (mid, q_start) = match via_point {
            None => (Vec::new(), q.clone()),
            Some(p) => {
                let (mid, _) = self.reach(&q, &joints, hand, &p);
                let mut q_mid = q.clone();
                for (j, &x) in joints.iter().zip(&mid) {
                    q_mid[j.q_index] = x;
                }
                (mid, q_mid)
            }
        };
        let (pre, _) = self.reach(&q_start, &joints, hand, &pre_point);
        let mut q_pre = q.clone();
        for (j, &x) in joints.iter().zip(&pre) {
            q_pre[j.q_index] = x;
        }
        let (to, residual) = self.reach(&q_pre, &joints, hand, &target);
        let from: Vec<f64> = joints.iter().map(|j| self.base[j.drive]).collect();
        let o = &mut self.offers[k];
        o.status.started_at = Some(t);
        o.status.target = Some(target);
        o.status.ik_residual = Some(residual);
        o.status.joint_targets = joints
            .iter()
            .zip(&to)
            .map(|(j, &x)| (self.names[j.drive].clone(), x))
            .collect();
        o.path_length = (pre_point - target).norm();
        o.from = from;
        o.pre = pre;
        o.mid = mid;
        o.to = to;
        o.phase = OfferPhase::Reaching { start: t };
    }

    /// Joint angles of `joints` (starting from `start`, the rest of the body at `q`) that
    /// point the head frame's +x axis at `target`, within the joints' limits.
    fn point_head(
        &mut self,
        q: &DVector<f64>,
        joints: &[ChainJoint],
        head_frame: usize,
        target: &Vector3<f64>,
        start: &[f64],
    ) -> Vec<f64> {
        self.q_work.copy_from(q);
        for (j, &x) in joints.iter().zip(start) {
            self.q_work[j.q_index] = x.clamp(j.lower, j.upper);
        }
        // Damping 0.05: small against the unit-scale angular Jacobian columns, enough to
        // keep the steps bounded when the target is behind the head.
        for _ in 0..30 {
            dynamics::forward_kinematics(&self.model, &mut self.data, &self.q_work);
            let pose = dynamics::frame_placement(&self.model, &self.data, head_frame);
            let to = target - pose.translation;
            if to.norm() < 1e-9 {
                break;
            }
            let d = to.normalize();
            let x = pose.rotation.column(0).into_owned();
            let c = x.cross(&d);
            let s = c.norm();
            let angle = s.atan2(x.dot(&d));
            if angle < 1e-6 {
                break;
            }
            let axis = if s > 1e-12 {
                c / s
            } else {
                pose.rotation.column(2).into_owned()
            };
            let e = axis * angle;
            dynamics::compute_joint_jacobians(&self.model, &mut self.data);
            dynamics::frame_jacobian(&self.model, &self.data, head_frame, &mut self.jac);
            let rows = |m: &DMatrix<f64>, j: &ChainJoint| {
                Vector3::new(m[(3, j.v_index)], m[(4, j.v_index)], m[(5, j.v_index)])
            };
            let dq = dls(joints, &self.jac, rows, &e, 0.05);
            for (j, dx) in joints.iter().zip(dq) {
                let v = self.q_work[j.q_index] + dx;
                self.q_work[j.q_index] = v.clamp(j.lower, j.upper);
            }
        }
        joints.iter().map(|j| self.q_work[j.q_index]).collect()
    }

    /// Joint angles of `joints` (from the plant posture `q`) that put the origin of
    /// `hand_frame` at `target`, within the joints' limits, and the distance left (m).
    fn reach(
        &mut self,
        q: &DVector<f64>,
        joints: &[ChainJoint],
        hand_frame: usize,
        target: &Vector3<f64>,
    ) -> (Vec<f64>, f64) {
        self.q_work.copy_from(q);
        for j in joints {
            self.q_work[j.q_index] = self.q_work[j.q_index].clamp(j.lower, j.upper);
        }
        let mut residual = f64::INFINITY;
        // Damping 0.03 m: well below the arm's 0.6 m reach, so the steps stay nearly
        // Gauss–Newton away from singularities and bounded next to them (a stretched arm).
        for _ in 0..300 {
            dynamics::forward_kinematics(&self.model, &mut self.data, &self.q_work);
            let p = dynamics::frame_placement(&self.model, &self.data, hand_frame).translation;
            let e = target - p;
            residual = e.norm();
            if residual < 1e-5 {
                break;
            }
            // Steps of at most 5 cm keep the linearisation honest.
            let e = if residual > 0.05 {
                e * (0.05 / residual)
            } else {
                e
            };
            dynamics::compute_joint_jacobians(&self.model, &mut self.data);
            dynamics::frame_jacobian(&self.model, &self.data, hand_frame, &mut self.jac);
            let rows = |m: &DMatrix<f64>, j: &ChainJoint| {
                Vector3::new(m[(0, j.v_index)], m[(1, j.v_index)], m[(2, j.v_index)])
            };
            let dq = dls(joints, &self.jac, rows, &e, 0.03);
            for (j, dx) in joints.iter().zip(dq) {
                let v = self.q_work[j.q_index] + dx;
                self.q_work[j.q_index] = v.clamp(j.lower, j.upper);
            }
        }
        dynamics::forward_kinematics(&self.model, &mut self.data, &self.q_work);
        let p = dynamics::frame_placement(&self.model, &self.data, hand_frame).translation;
        residual = residual.min((target - p).norm());
        (
            joints.iter().map(|j| self.q_work[j.q_index]).collect(),
            residual,
        )
    }
}

/// One damped least-squares step `Jᵀ (J Jᵀ + λ² I)⁻¹ e` on the 3-row Jacobian whose
/// column for each joint `rows` extracts from `jac`.
fn dls(
    joints: &[ChainJoint],
    jac: &DMatrix<f64>,
    rows: impl Fn(&DMatrix<f64>, &ChainJoint) -> Vector3<f64>,
    e: &Vector3<f64>,
    lambda: f64,
) -> Vec<f64> {
    let cols: Vec<Vector3<f64>> = joints.iter().map(|j| rows(jac, j)).collect();
    let mut jjt = Matrix3::identity() * (lambda * lambda);
    for c in &cols {
        jjt += c * c.transpose();
    }
    let y = jjt.try_inverse().map_or_else(Vector3::zeros, |inv| inv * e);
    cols.iter().map(|c| c.dot(&y)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn min_jerk_starts_and_ends_at_rest() {
        assert_eq!(min_jerk(0.0), 0.0);
        assert_eq!(min_jerk(1.0), 1.0);
        assert!((min_jerk(0.5) - 0.5).abs() < 1e-12);
        // Zero slope at both ends: finite differences vanish to first order.
        assert!(min_jerk(1e-3) < 1e-8 && 1.0 - min_jerk(1.0 - 1e-3) < 1e-8);
        assert_eq!(min_jerk(-1.0), 0.0);
        assert_eq!(min_jerk(2.0), 1.0);
    }
}
