//! The 16 body parts of the segmented human cloud (thesis §3.3.2: OpenPose keypoints and
//! part-affinity fields merged into 16 masks) and [`PartClouds`], one point cloud per part:
//! what perception + segmentation hand to the posture generator.

use nalgebra::Vector3;
use std::fmt;
use std::str::FromStr;

/// One of the 16 segmented body parts (names in OpenPose's style: side first, `R` or `L`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Part {
    /// Head (augmented by an ellipse around the face centre).
    Head,
    /// Neck, between head and shoulders.
    Neck,
    /// Torso, shoulders to hips (a polygon on the torso keypoints, occluders subtracted).
    Torso,
    /// Pelvis and hips.
    Pelvis,
    /// Right upper arm, shoulder to elbow.
    RUpperArm,
    /// Right forearm, elbow to wrist.
    RForearm,
    /// Right hand.
    RHand,
    /// Left upper arm, shoulder to elbow.
    LUpperArm,
    /// Left forearm, elbow to wrist.
    LForearm,
    /// Left hand.
    LHand,
    /// Right thigh, hip to knee.
    RThigh,
    /// Right lower leg, knee to ankle.
    RLowerLeg,
    /// Right foot.
    RFoot,
    /// Left thigh, hip to knee.
    LThigh,
    /// Left lower leg, knee to ankle.
    LLowerLeg,
    /// Left foot.
    LFoot,
}

impl Part {
    /// Number of parts.
    pub const COUNT: usize = 16;

    /// Every part, in index order.
    pub const ALL: [Part; Part::COUNT] = [
        Part::Head,
        Part::Neck,
        Part::Torso,
        Part::Pelvis,
        Part::RUpperArm,
        Part::RForearm,
        Part::RHand,
        Part::LUpperArm,
        Part::LForearm,
        Part::LHand,
        Part::RThigh,
        Part::RLowerLeg,
        Part::RFoot,
        Part::LThigh,
        Part::LLowerLeg,
        Part::LFoot,
    ];

    /// The part's index in [`Part::ALL`] (0..16).
    pub fn index(self) -> usize {
        self as usize
    }

    /// The part's name as written in manifests and result files (e.g. `LUpperArm`).
    pub fn name(self) -> &'static str {
        match self {
            Part::Head => "Head",
            Part::Neck => "Neck",
            Part::Torso => "Torso",
            Part::Pelvis => "Pelvis",
            Part::RUpperArm => "RUpperArm",
            Part::RForearm => "RForearm",
            Part::RHand => "RHand",
            Part::LUpperArm => "LUpperArm",
            Part::LForearm => "LForearm",
            Part::LHand => "LHand",
            Part::RThigh => "RThigh",
            Part::RLowerLeg => "RLowerLeg",
            Part::RFoot => "RFoot",
            Part::LThigh => "LThigh",
            Part::LLowerLeg => "LLowerLeg",
            Part::LFoot => "LFoot",
        }
    }
}

impl fmt::Display for Part {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Part {
    type Err = String;

    fn from_str(s: &str) -> Result<Part, String> {
        Part::ALL
            .into_iter()
            .find(|p| p.name() == s)
            .ok_or_else(|| {
                let names: Vec<&str> = Part::ALL.iter().map(|p| p.name()).collect();
                format!(
                    "unknown body part `{s}` (expected one of {})",
                    names.join(", ")
                )
            })
    }
}

/// One point cloud per body part (world frame, metres); a part not seen has an empty cloud.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PartClouds {
    clouds: [Vec<Vector3<f64>>; Part::COUNT],
}

impl PartClouds {
    /// Sixteen empty clouds.
    pub fn new() -> PartClouds {
        PartClouds::default()
    }

    /// The cloud of `part`.
    pub fn get(&self, part: Part) -> &[Vector3<f64>] {
        &self.clouds[part.index()]
    }

    /// The cloud of `part`, to fill.
    pub fn get_mut(&mut self, part: Part) -> &mut Vec<Vector3<f64>> {
        &mut self.clouds[part.index()]
    }

    /// Replaces the cloud of `part`.
    pub fn set(&mut self, part: Part, points: Vec<Vector3<f64>>) {
        self.clouds[part.index()] = points;
    }

    /// The parts with at least one point and their clouds, in index order.
    pub fn iter(&self) -> impl Iterator<Item = (Part, &[Vector3<f64>])> {
        Part::ALL
            .into_iter()
            .map(|p| (p, self.get(p)))
            .filter(|(_, c)| !c.is_empty())
    }

    /// Total number of points over all parts.
    pub fn len(&self) -> usize {
        self.clouds.iter().map(Vec::len).sum()
    }

    /// True when no part has a point.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

impl std::ops::Index<Part> for PartClouds {
    type Output = Vec<Vector3<f64>>;
    fn index(&self, part: Part) -> &Vec<Vector3<f64>> {
        &self.clouds[part.index()]
    }
}

impl std::ops::IndexMut<Part> for PartClouds {
    fn index_mut(&mut self, part: Part) -> &mut Vec<Vector3<f64>> {
        &mut self.clouds[part.index()]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_indices_follow_all() {
        for (i, p) in Part::ALL.into_iter().enumerate() {
            assert_eq!(p.index(), i);
            assert_eq!(p.name().parse::<Part>().unwrap(), p);
        }
        let err = "LeftArm".parse::<Part>().unwrap_err();
        assert!(
            err.contains("LeftArm") && err.contains("LUpperArm"),
            "{err}"
        );
    }

    #[test]
    fn clouds_are_kept_per_part() {
        let mut c = PartClouds::new();
        c.set(Part::LUpperArm, vec![Vector3::x(), Vector3::y()]);
        c[Part::Head].push(Vector3::z());
        assert_eq!(c.len(), 3);
        assert_eq!(c.get(Part::LUpperArm).len(), 2);
        let seen: Vec<Part> = c.iter().map(|(p, _)| p).collect();
        assert_eq!(seen, vec![Part::Head, Part::LUpperArm]);
    }
}
