//! Simulated perception of a person (thesis §3.3.2's input): what a depth camera on Pepper's
//! head sees of the scene, and OpenPose-like body-part likelihoods on the same pixels.
//!
//! - [`scene`]: the geometry: the human model's collision shapes placed by the framework's
//!   forward kinematics in the person's posture (plus a neck the model has no shape for),
//!   boxes for a chair or bed, and the floor; each body carries a label only the renderer
//!   and the tests read.
//! - [`camera`]: the depth sensor (resolution, pinhole intrinsics, range) and its noise.
//! - [`render`]: ray casting with parry, one ray per pixel, then the noise model: σ = k z²
//!   Gaussian depth noise, 1 mm quantisation, no depth at grazing incidence, pixels at depth
//!   edges invalidated or mixed into "flying pixels", random dropouts; seeded.
//! - [`likelihood`]: 16 per-part likelihood maps at the network's output stride (blurred,
//!   confused at part boundaries and between left and right, with spurious blobs) and 2D
//!   keypoints (face centre, shoulders, hips) with pixel noise; seeded.
//!
//! Downstream code (segmentation, fit, posture generation) sees only a [`Frame`]: the
//! depth image, the intrinsics, the camera's pose, the likelihood maps and the keypoints.
//! The [`GroundTruth`] beside it is for measurements in tests.
//!
//! The sensor is the Azure Kinect DK on top of the thesis' Pepper prototype (Ch. 4 and
//! A.4 name it as the camera used for human perception; Ch. 3 says only "a single RGBD
//! camera" on the robot), in its narrow-field unbinned mode, at the URDF frame
//! `kinect_depth_optical_frame`. Pepper's own CameraTop is a 2D camera.

pub mod camera;
pub mod likelihood;
pub mod render;
pub mod scene;
pub mod setup;

pub use camera::{look_at, DepthSensor, NoiseModel};
pub use likelihood::{Keypoint, KeypointKind, LikelihoodMaps, LikelihoodModel};
pub use render::{render, GroundTruth};
pub use scene::{Label, Scene};

use crate::parts::Part;
use tact_framework::spatial::Transform;

/// Why a scene could not be built or perceived.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{0}")]
pub struct PerceptionError(pub String);

/// One perceived frame: all that segmentation may read.
#[derive(Debug, Clone)]
pub struct Frame {
    /// The sensor (resolution, intrinsics, range).
    pub sensor: DepthSensor,
    /// Camera optical frame (z forward, x right, y down) → world.
    pub camera: Transform,
    /// Depth along the optical axis per pixel, row-major, millimetres; 0 = no measurement.
    pub depth_mm: Vec<u16>,
    /// Per-part likelihood maps registered to the depth image.
    pub likelihood: LikelihoodMaps,
    /// Detected 2D keypoints (pixel coordinates of the depth image).
    pub keypoints: Vec<Keypoint>,
}

impl Frame {
    /// Depth of pixel (x, y) in metres, `None` where the sensor gave none.
    pub fn depth_m(&self, x: usize, y: usize) -> Option<f64> {
        match self.depth_mm[y * self.sensor.width + x] {
            0 => None,
            d => Some(d as f64 * 1e-3),
        }
    }

    /// The keypoint of this kind, if detected.
    pub fn keypoint(&self, kind: KeypointKind) -> Option<&Keypoint> {
        self.keypoints.iter().find(|k| k.kind == kind)
    }
}

/// Renders `scene` from `camera` (optical frame → world) and simulates the likelihoods:
/// the frame segmentation reads and the ground truth only tests read.
pub fn perceive(
    scene: &Scene,
    sensor: &DepthSensor,
    noise: &NoiseModel,
    likelihood: &LikelihoodModel,
    camera: &Transform,
    seed: u64,
) -> (Frame, GroundTruth) {
    let (depth_mm, truth) = render(scene, sensor, noise, camera, seed);
    let maps = likelihood::likelihood_maps(&truth, sensor, likelihood, seed);
    let keypoints = likelihood::keypoints(scene, &truth, sensor, camera, likelihood, seed);
    (
        Frame {
            sensor: sensor.clone(),
            camera: *camera,
            depth_mm,
            likelihood: maps,
            keypoints,
        },
        truth,
    )
}

/// Neighbouring parts along the body (where OpenPose's responses run into each other).
pub fn adjacent_parts(part: Part) -> &'static [Part] {
    use Part::*;
    match part {
        Head => &[Neck],
        Neck => &[Head, Torso],
        Torso => &[Neck, Pelvis, RUpperArm, LUpperArm],
        Pelvis => &[Torso, RThigh, LThigh],
        RUpperArm => &[Torso, RForearm],
        RForearm => &[RUpperArm, RHand],
        RHand => &[RForearm],
        LUpperArm => &[Torso, LForearm],
        LForearm => &[LUpperArm, LHand],
        LHand => &[LForearm],
        RThigh => &[Pelvis, RLowerLeg],
        RLowerLeg => &[RThigh, RFoot],
        RFoot => &[RLowerLeg],
        LThigh => &[Pelvis, LLowerLeg],
        LLowerLeg => &[LThigh, LFoot],
        LFoot => &[LLowerLeg],
    }
}

/// The same part on the other side (OpenPose's left/right swaps), `None` on the midline.
pub fn mirror_part(part: Part) -> Option<Part> {
    use Part::*;
    Some(match part {
        RUpperArm => LUpperArm,
        RForearm => LForearm,
        RHand => LHand,
        LUpperArm => RUpperArm,
        LForearm => RForearm,
        LHand => RHand,
        RThigh => LThigh,
        RLowerLeg => LLowerLeg,
        RFoot => LFoot,
        LThigh => RThigh,
        LLowerLeg => RLowerLeg,
        LFoot => RFoot,
        Head | Neck | Torso | Pelvis => return None,
    })
}
