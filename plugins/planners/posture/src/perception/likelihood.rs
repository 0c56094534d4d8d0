//! OpenPose-like body-part likelihoods and keypoints, simulated from the exact labels.
//!
//! OpenPose's confidence maps and part-affinity fields come out of its network at an
//! 8th of the input's resolution and are blurred at that scale; a part's response spreads
//! over its neighbours' pixels, runs high where two parts meet, leaks a little onto the
//! other side's limb, and fires at places with no person at all. The maps here reproduce
//! each: the exact per-part indicator, box-averaged onto a coarse grid (`stride`), blurred
//! with a Gaussian, scaled by a per-part gain (some parts are detected more confidently
//! than others), plus a boundary term that peaks where a part and a neighbour meet, a
//! mirror term, and seeded spurious blobs. Maps are read at depth-image pixels by bilinear
//! interpolation (the camera SDK registers colour and depth, so the maps are taken as
//! aligned with the depth image).

use super::camera::DepthSensor;
use super::render::{gaussian, rng, stream, GroundTruth};
use super::scene::Scene;
use super::{adjacent_parts, mirror_part};
use crate::parts::Part;
use nalgebra::Vector3;
use rand::Rng;
use tact_framework::spatial::Transform;

/// Settings of the simulated detector.
#[derive(Debug, Clone, PartialEq)]
pub struct LikelihoodModel {
    /// Depth-image pixels per map cell along x and y.
    pub stride: usize,
    /// Standard deviation of the blur (depth-image pixels).
    pub blur_px: f64,
    /// Range of the per-part gain (peak response inside a large part).
    pub gain: (f64, f64),
    /// Weight of the response added where a part meets a neighbour.
    pub boundary_confusion: f64,
    /// Weight of the other side's limb's response.
    pub mirror_confusion: f64,
    /// Number of spurious blobs per frame (spread over random parts).
    pub spurious: usize,
    /// Range of a spurious blob's peak.
    pub spurious_peak: (f64, f64),
    /// Range of a spurious blob's standard deviation (depth-image pixels).
    pub spurious_sigma_px: (f64, f64),
    /// Keypoint position noise, standard deviation (pixels).
    pub keypoint_sigma_px: f64,
    /// Depth margin (m) by which a keypoint may lie behind the surface seen at its pixel and
    /// still count as visible: joint centres are inside the body (up to a limb's radius).
    pub keypoint_depth_margin: f64,
}

impl Default for LikelihoodModel {
    /// Stride 4 (OpenPose's output is at 1/8 of a 368-pixel-high input, ≈ 1/4 of this image
    /// upsampled), blur σ 5 px, gains 0.8–1.0, boundary 0.35, mirror 0.1, 6 spurious blobs
    /// of peak 0.3–0.8 and σ 4–12 px, keypoints ± 3 px, 0.12 m margin (a thigh's radius
    /// and a little more).
    fn default() -> Self {
        LikelihoodModel {
            stride: 4,
            blur_px: 5.0,
            gain: (0.8, 1.0),
            boundary_confusion: 0.35,
            mirror_confusion: 0.1,
            spurious: 6,
            spurious_peak: (0.3, 0.8),
            spurious_sigma_px: (4.0, 12.0),
            keypoint_sigma_px: 3.0,
            keypoint_depth_margin: 0.12,
        }
    }
}

/// The 16 per-part maps on a coarse grid, values in [0, 1].
#[derive(Debug, Clone, PartialEq)]
pub struct LikelihoodMaps {
    /// Depth-image pixels per cell.
    pub stride: usize,
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// One map per part, in [`Part::ALL`] order, row-major.
    pub maps: Vec<Vec<f32>>,
}

impl LikelihoodMaps {
    /// The likelihood of `part` at the centre of depth-image pixel (x, y) (bilinear).
    pub fn at(&self, part: Part, x: usize, y: usize) -> f32 {
        let map = &self.maps[part.index()];
        let s = self.stride as f64;
        // Cell centres are at (i + 0.5) · stride in image pixels.
        let fx = ((x as f64 + 0.5) / s - 0.5).clamp(0.0, (self.width - 1) as f64);
        let fy = ((y as f64 + 0.5) / s - 0.5).clamp(0.0, (self.height - 1) as f64);
        let (x0, y0) = (fx.floor() as usize, fy.floor() as usize);
        let (x1, y1) = ((x0 + 1).min(self.width - 1), (y0 + 1).min(self.height - 1));
        let (ax, ay) = ((fx - x0 as f64) as f32, (fy - y0 as f64) as f32);
        let v = |cx: usize, cy: usize| map[cy * self.width + cx];
        let top = v(x0, y0) * (1.0 - ax) + v(x1, y0) * ax;
        let bottom = v(x0, y1) * (1.0 - ax) + v(x1, y1) * ax;
        top * (1.0 - ay) + bottom * ay
    }
}

impl LikelihoodMaps {
    /// The map of `part` at every pixel of a `width` × `height` image (bilinear, as [`at`]),
    /// row-major: one pass with the interpolation weights computed once per row and column.
    ///
    /// [`at`]: LikelihoodMaps::at
    pub fn upsample(&self, part: Part, width: usize, height: usize) -> Vec<f32> {
        self.upsample_in(part, width, height, (0, width, 0, height))
    }

    /// [`upsample`](LikelihoodMaps::upsample) inside the pixel box `(x0, x1, y0, y1)` (ends
    /// excluded), 0 outside it.
    pub fn upsample_in(
        &self,
        part: Part,
        width: usize,
        height: usize,
        (bx0, bx1, by0, by1): (usize, usize, usize, usize),
    ) -> Vec<f32> {
        let s = self.stride as f64;
        let axis = |i: usize, n: usize| {
            let f = ((i as f64 + 0.5) / s - 0.5).clamp(0.0, (n - 1) as f64);
            let i0 = f.floor() as usize;
            (i0, (i0 + 1).min(n - 1), (f - i0 as f64) as f32)
        };
        let (bx1, by1) = (bx1.min(width), by1.min(height));
        let xs: Vec<_> = (bx0..bx1).map(|x| axis(x, self.width)).collect();
        let map = &self.maps[part.index()];
        let mut out = vec![0f32; width * height];
        for y in by0..by1 {
            let (y0, y1, ay) = axis(y, self.height);
            let (r0, r1) = (&map[y0 * self.width..], &map[y1 * self.width..]);
            let row = &mut out[y * width + bx0..y * width + bx1];
            for (o, &(x0, x1, ax)) in row.iter_mut().zip(&xs) {
                let top = r0[x0] * (1.0 - ax) + r0[x1] * ax;
                let bottom = r1[x0] * (1.0 - ax) + r1[x1] * ax;
                *o = top * (1.0 - ay) + bottom * ay;
            }
        }
        out
    }
}

/// A detected 2D keypoint.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum KeypointKind {
    /// Centre of the face (OpenPose's nose, taken at the head's centre).
    FaceCentre,
    /// Base of the neck.
    Neck,
    /// Right shoulder joint.
    RShoulder,
    /// Left shoulder joint.
    LShoulder,
    /// Right hip joint.
    RHip,
    /// Left hip joint.
    LHip,
}

/// A keypoint's pixel position and confidence.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Keypoint {
    /// Which keypoint.
    pub kind: KeypointKind,
    /// Pixel x (continuous).
    pub x: f64,
    /// Pixel y (continuous).
    pub y: f64,
    /// Confidence in [0, 1].
    pub confidence: f64,
}

/// The maps of one frame from its exact labels.
pub fn likelihood_maps(
    truth: &GroundTruth,
    sensor: &DepthSensor,
    model: &LikelihoodModel,
    seed: u64,
) -> LikelihoodMaps {
    let s = model.stride.max(1);
    let (cw, ch) = (sensor.width.div_ceil(s), sensor.height.div_ceil(s));
    // The exact indicator of each part, averaged over each cell.
    let mut indicator = vec![vec![0f32; cw * ch]; Part::COUNT];
    let area = (s * s) as f32;
    for y in 0..truth.height {
        for x in 0..truth.width {
            let code = truth.label(x, y) as usize;
            if code < Part::COUNT {
                indicator[code][(y / s) * cw + x / s] += 1.0 / area;
            }
        }
    }
    let sigma = model.blur_px / s as f64;
    let blurred: Vec<Vec<f32>> = indicator.iter().map(|m| blur(m, cw, ch, sigma)).collect();
    let mut r = rng(seed, stream::LIKELIHOOD);
    let mut maps = Vec::with_capacity(Part::COUNT);
    for part in Part::ALL {
        let gain = r.random_range(model.gain.0..=model.gain.1) as f32;
        let b = &blurred[part.index()];
        let mut m: Vec<f32> = b.iter().map(|v| gain * v).collect();
        for q in adjacent_parts(part) {
            let bq = &blurred[q.index()];
            for (i, v) in m.iter_mut().enumerate() {
                // 4 b_p b_q is 1 on the boundary (both at ½) and 0 away from it.
                *v += model.boundary_confusion as f32 * 4.0 * b[i] * bq[i];
            }
        }
        if let Some(o) = mirror_part(part) {
            for (v, bo) in m.iter_mut().zip(&blurred[o.index()]) {
                *v += model.mirror_confusion as f32 * bo;
            }
        }
        maps.push(m);
    }
    for _ in 0..model.spurious {
        let part = Part::ALL[r.random_range(0..Part::COUNT)];
        let (px, py) = (
            r.random_range(0.0..sensor.width as f64),
            r.random_range(0.0..sensor.height as f64),
        );
        let peak = r.random_range(model.spurious_peak.0..=model.spurious_peak.1);
        let sd = r.random_range(model.spurious_sigma_px.0..=model.spurious_sigma_px.1) / s as f64;
        let (cx, cy) = (px / s as f64, py / s as f64);
        let m = &mut maps[part.index()];
        for y in 0..ch {
            for x in 0..cw {
                let d2 = (x as f64 + 0.5 - cx).powi(2) + (y as f64 + 0.5 - cy).powi(2);
                m[y * cw + x] += (peak * (-d2 / (2.0 * sd * sd)).exp()) as f32;
            }
        }
    }
    for m in &mut maps {
        for v in m.iter_mut() {
            *v = v.clamp(0.0, 1.0);
        }
    }
    LikelihoodMaps {
        stride: s,
        width: cw,
        height: ch,
        maps,
    }
}

/// Separable Gaussian blur of a `w` × `h` map (σ in cells, kernel cut at 3σ, edges clamped).
fn blur(m: &[f32], w: usize, h: usize, sigma: f64) -> Vec<f32> {
    if sigma <= 0.0 {
        return m.to_vec();
    }
    let r = (3.0 * sigma).ceil() as isize;
    let mut k: Vec<f32> = (-r..=r)
        .map(|i| (-(i * i) as f64 / (2.0 * sigma * sigma)).exp() as f32)
        .collect();
    let sum: f32 = k.iter().sum();
    k.iter_mut().for_each(|v| *v /= sum);
    let clamp = |i: isize, n: usize| i.clamp(0, n as isize - 1) as usize;
    let mut tmp = vec![0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            tmp[y * w + x] = (-r..=r)
                .map(|i| k[(i + r) as usize] * m[y * w + clamp(x as isize + i, w)])
                .sum();
        }
    }
    let mut out = vec![0f32; w * h];
    for y in 0..h {
        for x in 0..w {
            out[y * w + x] = (-r..=r)
                .map(|i| k[(i + r) as usize] * tmp[clamp(y as isize + i, h) * w + x])
                .sum();
        }
    }
    out
}

/// The keypoints of the person in `scene` seen from `camera`: projected, with pixel noise;
/// confidence 0.9 where the point is visible, 0.2 where something lies in front of it
/// (OpenPose still guesses occluded joints, with low confidence); none outside the image.
pub fn keypoints(
    scene: &Scene,
    truth: &GroundTruth,
    sensor: &DepthSensor,
    camera: &Transform,
    model: &LikelihoodModel,
    seed: u64,
) -> Vec<Keypoint> {
    let mut r = rng(seed, stream::KEYPOINTS);
    let mut out = Vec::new();
    for (kind, world) in &scene.keypoints {
        let (nx, ny) = (gaussian(&mut r), gaussian(&mut r));
        let local: Vector3<f64> = camera.inverse_transform_point(world);
        let Some((u, v)) = sensor.project(&local) else {
            continue;
        };
        if u < 0.0 || v < 0.0 || u >= sensor.width as f64 || v >= sensor.height as f64 {
            continue;
        }
        let seen = truth.depth[v as usize * sensor.width + u as usize] as f64;
        let visible = seen == 0.0 || seen + model.keypoint_depth_margin >= local.z;
        out.push(Keypoint {
            kind: *kind,
            x: (u + model.keypoint_sigma_px * nx).clamp(0.0, sensor.width as f64 - 1.0),
            y: (v + model.keypoint_sigma_px * ny).clamp(0.0, sensor.height as f64 - 1.0),
            confidence: if visible { 0.9 } else { 0.2 },
        });
    }
    out
}
