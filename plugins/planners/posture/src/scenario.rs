//! The person of a scenario as body-part primitives (seated on a chair or lying on a bed) and
//! the synthetic depth view of it that stands in for perception + segmentation until the
//! simulated camera pipeline lands: each pixel's hit primitive gives its part label.
//!
//! Sizes: segment lengths of the bundled human model (plugins/robots/human/README.md), radii
//! from average adult girths (upper arm 28 cm, forearm 22 cm, thigh 44 cm, calf 31 cm).

use crate::parts::{Part, PartClouds};
use crate::synthetic::{render, CameraPose, DepthCamera, Primitive};
use nalgebra::{Matrix3, Rotation3, Vector3};
use rand::SeedableRng;

/// The body parts of a person in `posture` (`seated` or `lying`), pelvis at `position` in
/// the floor plane, facing `yaw` (seated: the front faces +x at yaw 0; lying: head towards +x).
pub fn human(posture: &str, position: [f64; 2], yaw: f64) -> Vec<(Part, Primitive)> {
    let local = match posture {
        "lying" => lying(),
        _ => seated(),
    };
    let r = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw).into_inner();
    let t = Vector3::new(position[0], position[1], 0.0);
    let place = |p: Vector3<f64>| r * p + t;
    local
        .into_iter()
        .map(|(part, prim)| {
            let prim = match prim {
                Primitive::Cylinder { a, b, radius } => Primitive::Cylinder {
                    a: place(a),
                    b: place(b),
                    radius,
                },
                Primitive::Ellipsoid {
                    centre,
                    rotation,
                    semi_axes,
                } => Primitive::Ellipsoid {
                    centre: place(centre),
                    rotation: r * rotation,
                    semi_axes,
                },
            };
            (part, prim)
        })
        .collect()
}

fn v(x: f64, y: f64, z: f64) -> Vector3<f64> {
    Vector3::new(x, y, z)
}

fn cyl(a: Vector3<f64>, b: Vector3<f64>, radius: f64) -> Primitive {
    Primitive::Cylinder { a, b, radius }
}

fn ell(centre: Vector3<f64>, semi: Vector3<f64>) -> Primitive {
    Primitive::Ellipsoid {
        centre,
        rotation: Matrix3::identity(),
        semi_axes: semi,
    }
}

/// Seated on a 0.44 m seat, front towards +x, left side towards +y, forearms forward.
fn seated() -> Vec<(Part, Primitive)> {
    let mut out = vec![
        (Part::Pelvis, ell(v(-0.02, 0.0, 0.52), v(0.10, 0.16, 0.08))),
        (Part::Torso, ell(v(-0.04, 0.0, 0.82), v(0.10, 0.16, 0.22))),
        (
            Part::Neck,
            cyl(v(-0.04, 0.0, 1.02), v(-0.04, 0.0, 1.10), 0.05),
        ),
        (Part::Head, ell(v(-0.03, 0.0, 1.20), v(0.09, 0.075, 0.11))),
    ];
    for (s, y) in [(1.0, 1.0), (-1.0, -1.0)] {
        let left = s > 0.0;
        let pick = |l: Part, r: Part| if left { l } else { r };
        let shoulder = v(-0.04, y * 0.205, 1.0);
        let elbow = v(0.0, y * 0.225, 0.75);
        let wrist = v(0.27, y * 0.20, 0.72);
        let hip = v(0.0, y * 0.09, 0.52);
        let knee = v(0.42, y * 0.09, 0.52);
        let ankle = v(0.44, y * 0.09, 0.09);
        out.extend([
            (
                pick(Part::LUpperArm, Part::RUpperArm),
                cyl(shoulder, elbow, 0.045),
            ),
            (
                pick(Part::LForearm, Part::RForearm),
                cyl(elbow, wrist, 0.035),
            ),
            (
                pick(Part::LHand, Part::RHand),
                ell(v(0.34, y * 0.20, 0.71), v(0.07, 0.04, 0.02)),
            ),
            (pick(Part::LThigh, Part::RThigh), cyl(hip, knee, 0.07)),
            (
                pick(Part::LLowerLeg, Part::RLowerLeg),
                cyl(knee, ankle, 0.05),
            ),
            (
                pick(Part::LFoot, Part::RFoot),
                ell(v(0.50, y * 0.09, 0.04), v(0.12, 0.045, 0.04)),
            ),
        ]);
    }
    out
}

/// Supine on a bed whose top is at 0.45 m, head towards +x, left side towards +y.
fn lying() -> Vec<(Part, Primitive)> {
    let z = 0.45;
    let mut out = vec![
        (
            Part::Pelvis,
            ell(v(0.0, 0.0, z + 0.09), v(0.09, 0.16, 0.09)),
        ),
        (
            Part::Torso,
            ell(v(0.32, 0.0, z + 0.10), v(0.22, 0.16, 0.10)),
        ),
        (
            Part::Neck,
            cyl(v(0.54, 0.0, z + 0.08), v(0.62, 0.0, z + 0.08), 0.05),
        ),
        (
            Part::Head,
            ell(v(0.72, 0.0, z + 0.09), v(0.11, 0.075, 0.09)),
        ),
    ];
    for (s, y) in [(1.0, 1.0), (-1.0, -1.0)] {
        let left = s > 0.0;
        let pick = |l: Part, r: Part| if left { l } else { r };
        // Arms slightly abducted (about 10°), clear of the trunk.
        let shoulder = v(0.50, y * 0.22, z + 0.06);
        let elbow = v(0.25, y * 0.27, z + 0.05);
        let wrist = v(-0.03, y * 0.28, z + 0.04);
        let hip = v(0.0, y * 0.09, z + 0.08);
        let knee = v(-0.42, y * 0.09, z + 0.08);
        let ankle = v(-0.84, y * 0.09, z + 0.06);
        out.extend([
            (
                pick(Part::LUpperArm, Part::RUpperArm),
                cyl(shoulder, elbow, 0.045),
            ),
            (
                pick(Part::LForearm, Part::RForearm),
                cyl(elbow, wrist, 0.035),
            ),
            (
                pick(Part::LHand, Part::RHand),
                ell(v(-0.10, y * 0.28, z + 0.03), v(0.07, 0.04, 0.02)),
            ),
            (pick(Part::LThigh, Part::RThigh), cyl(hip, knee, 0.07)),
            (
                pick(Part::LLowerLeg, Part::RLowerLeg),
                cyl(knee, ankle, 0.05),
            ),
            (
                pick(Part::LFoot, Part::RFoot),
                ell(v(-0.90, y * 0.09, z + 0.10), v(0.04, 0.045, 0.11)),
            ),
        ]);
    }
    out
}

/// The labelled depth view of `body` from `pose`: every measured point goes to the cloud of
/// the part its ray hit (what a perfect segmentation would give).
pub fn synthetic_part_clouds(
    camera: &DepthCamera,
    pose: &CameraPose,
    body: &[(Part, Primitive)],
    seed: u64,
) -> PartClouds {
    let prims: Vec<Primitive> = body.iter().map(|(_, p)| p.clone()).collect();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mut clouds = PartClouds::new();
    for p in render(camera, pose, &prims, &mut rng) {
        clouds[body[p.part].0].push(p.point);
    }
    clouds
}

/// Mean of the part's primitive centre(s): the point the camera of the guess looks at.
pub fn part_centre(body: &[(Part, Primitive)], part: Part) -> Option<Vector3<f64>> {
    body.iter()
        .find(|(p, _)| *p == part)
        .map(|(_, prim)| match prim {
            Primitive::Cylinder { a, b, .. } => (a + b) / 2.0,
            Primitive::Ellipsoid { centre, .. } => *centre,
        })
}
