//! Body tracking: frames of a person detected by a camera, as a sensor type of the core.
//!
//! A body tracker (a simulated one, or a real skeleton tracker behind an interface)
//! publishes into the datastore, once per control step at most:
//! - [`TRACKER_PELVIS`], [`TRACKER_HEAD`]: the latest detection, a [`TrackedFrame`] each
//!   (kept when a later capture is lost, so its timestamps show its age);
//! - [`TRACKER_VISIBLE`]: `bool`, whether the latest published capture saw the person.
//!
//! States read these keys only, so they run unchanged on any interface that fills them.

use crate::spatial::Transform;

/// Datastore name of the pelvis detection ([`TrackedFrame`]).
pub const TRACKER_PELVIS: &str = "tracker.pelvis";
/// Datastore name of the head detection ([`TrackedFrame`]).
pub const TRACKER_HEAD: &str = "tracker.head";
/// Datastore name of the visibility flag (`bool`).
pub const TRACKER_VISIBLE: &str = "tracker.visible";

/// A body frame detected by the tracker.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackedFrame {
    /// Pose of the body frame in the camera frame (noisy).
    pub pose: Transform,
    /// Time of the image it was detected in (s, controller clock).
    pub captured_at: f64,
    /// Time at which the controller received it (s), at or after `captured_at`.
    pub published_at: f64,
}

/// Why a capture has no detection.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LossReason {
    /// Random dropout.
    Dropout,
    /// Closer than the minimum range.
    TooClose,
    /// Farther than the maximum range.
    TooFar,
    /// Outside the field of view.
    OutOfView,
    /// Something stood between the camera and the person.
    Occluded,
}

/// One capture of a tracker, as an interface logs it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerSample {
    /// Capture time (s).
    pub captured_at: f64,
    /// Time the controller received it (s); `None` until published.
    pub published_at: Option<f64>,
    /// The detections (pelvis, head), or why there are none.
    pub detection: Result<(Transform, Transform), LossReason>,
}
