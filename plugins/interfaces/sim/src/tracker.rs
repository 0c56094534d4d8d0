//! The simulated body tracker: the human's pelvis and head seen from a robot camera.
//!
//! Captures happen at `rate` Hz on the physics clock (at the first physics tick at or after
//! each capture instant), from the true plant states. Each capture is lost when the pelvis
//! is closer to the camera than `min_range`, farther than `max_range` or outside the
//! camera's field of view (optical frame: +z forward), and dropped at random with
//! `dropout_probability`, and every capture inside a scripted occlusion window (someone
//! walks between the camera and the person) is lost; otherwise both poses get Gaussian noise (per-axis position
//! `noise_position` m, rotation vector `noise_angle` rad). The result is published
//! `latency` seconds after the capture, that is at the first control-step read at or after
//! that time. Published into the datastore (the core's body-tracking sensor,
//! [`tact_framework::devices::tracker`]):
//! - [`TRACKER_PELVIS`], [`TRACKER_HEAD`]: the latest detection, a [`TrackedFrame`] each
//!   (kept when a later capture is lost, so its timestamps show its age);
//! - [`TRACKER_VISIBLE`]: `bool`, whether the latest published capture saw the person.

use nalgebra::Vector3;
use rand::rngs::StdRng;
use rand::Rng;
use tact_framework::spatial::{axis_angle, Transform};

pub use tact_framework::devices::tracker::{
    LossReason, TrackedFrame, TrackerSample, TRACKER_HEAD, TRACKER_PELVIS, TRACKER_VISIBLE,
};

/// Tracker settings (see the module documentation for each).
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct TrackerSettings {
    /// Robot carrying the camera.
    pub robot: usize,
    /// Camera frame index on that robot.
    pub camera_frame: usize,
    /// The human robot.
    pub human: usize,
    /// Pelvis frame index on the human.
    pub pelvis_frame: usize,
    /// Head frame index on the human.
    pub head_frame: usize,
    /// Capture rate (Hz).
    pub rate: f64,
    /// Capture-to-publication latency (s).
    pub latency: f64,
    /// Position noise standard deviation per axis (m).
    pub noise_position: f64,
    /// Rotation noise standard deviation per axis of the rotation vector (rad).
    pub noise_angle: f64,
    /// Probability that a capture is dropped.
    pub dropout_probability: f64,
    /// Closest detectable pelvis distance (m).
    pub min_range: f64,
    /// Farthest detectable pelvis distance (m).
    pub max_range: f64,
    /// Full field-of-view angle (rad) of a cone about the optical axis.
    pub field_of_view: f64,
    /// Occlusion windows `[start, end)` (s): every capture inside is lost.
    pub occlusions: Vec<(f64, f64)>,
}

/// The tracker's state.
#[derive(Clone, Debug)]
pub(crate) struct Tracker {
    /// Settings.
    pub settings: TrackerSettings,
    /// Index of the next capture (capture `k` is due at `k / rate`).
    next: u64,
    /// Every capture so far.
    pub log: Vec<TrackerSample>,
    /// Index in `log` of the first unpublished capture.
    unpublished: usize,
}

/// A standard normal sample (Box–Muller; `1 − u` keeps the logarithm finite).
fn gaussian(rng: &mut StdRng) -> f64 {
    let u1: f64 = rng.random();
    let u2: f64 = rng.random();
    (-2.0 * (1.0 - u1).ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

impl Tracker {
    /// A tracker whose first capture is at `t0`.
    pub fn new(settings: TrackerSettings, t0: f64) -> Self {
        let next = (t0 * settings.rate).ceil().max(0.0) as u64;
        Self {
            settings,
            next,
            log: Vec::new(),
            unpublished: 0,
        }
    }

    /// Whether a capture is due at physics time `t`.
    pub fn due(&self, t: f64) -> bool {
        // A 1 µs tolerance: capture instants k / rate are not multiples of the step.
        t + 1e-6 >= self.next as f64 / self.settings.rate
    }

    /// Captures at time `t` from the camera's and the human frames' world poses.
    pub fn capture(
        &mut self,
        t: f64,
        camera: &Transform,
        pelvis: &Transform,
        head: &Transform,
        rng: &mut StdRng,
    ) {
        let s = &self.settings;
        self.next += 1;
        let in_camera = |x: &Transform| camera.inverse().compose(x);
        let (p, h) = (in_camera(pelvis), in_camera(head));
        // Draw every random number of a capture, whether it is used or not, so that the
        // stream (hence the run) does not depend on which branch a capture takes.
        let drop: f64 = rng.random();
        let mut noise = [0.0; 12];
        for x in &mut noise {
            *x = gaussian(rng);
        }
        let range = p.translation.norm();
        let off_axis = if range > 0.0 {
            (p.translation.z / range).clamp(-1.0, 1.0).acos()
        } else {
            0.0
        };
        let occluded = s.occlusions.iter().any(|&(a, b)| t >= a && t < b);
        let detection = if occluded {
            Err(LossReason::Occluded)
        } else if range < s.min_range {
            Err(LossReason::TooClose)
        } else if range > s.max_range {
            Err(LossReason::TooFar)
        } else if off_axis > 0.5 * s.field_of_view {
            Err(LossReason::OutOfView)
        } else if drop < s.dropout_probability {
            Err(LossReason::Dropout)
        } else {
            let noisy = |x: &Transform, n: &[f64]| {
                let dp = Vector3::new(n[0], n[1], n[2]) * s.noise_position;
                let rv = Vector3::new(n[3], n[4], n[5]) * s.noise_angle;
                let angle = rv.norm();
                let rot = if angle > 0.0 {
                    axis_angle(&(rv / angle), angle)
                } else {
                    nalgebra::Matrix3::identity()
                };
                Transform::new(rot * x.rotation, x.translation + dp)
            };
            Ok((noisy(&p, &noise[0..6]), noisy(&h, &noise[6..12])))
        };
        self.log.push(TrackerSample {
            captured_at: t,
            published_at: None,
            detection,
        });
    }

    /// The captures whose latency has elapsed at time `now`, marked published at `now`.
    pub fn publish(&mut self, now: f64) -> &[TrackerSample] {
        let start = self.unpublished;
        while self.unpublished < self.log.len() {
            let sample = &mut self.log[self.unpublished];
            if sample.captured_at + self.settings.latency > now + 1e-9 {
                break;
            }
            sample.published_at = Some(now);
            self.unpublished += 1;
        }
        &self.log[start..self.unpublished]
    }
}
