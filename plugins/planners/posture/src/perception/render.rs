//! Depth rendering: one parry ray cast per pixel, then the sensor's noise model.

use super::camera::{DepthSensor, NoiseModel};
use super::scene::{Scene, NOTHING};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use tact_framework::spatial::Transform;

/// What each pixel really sees (for tests and measurements; segmentation never reads it).
#[derive(Debug, Clone, PartialEq)]
pub struct GroundTruth {
    /// Image width (pixels).
    pub width: usize,
    /// Image height (pixels).
    pub height: usize,
    /// Per pixel: [`super::Label::code`] of the body seen, [`NOTHING`] if none.
    pub labels: Vec<u8>,
    /// Per pixel: exact depth along the optical axis (m), 0 where nothing is seen.
    pub depth: Vec<f32>,
}

impl GroundTruth {
    /// The label code of pixel (x, y).
    pub fn label(&self, x: usize, y: usize) -> u8 {
        self.labels[y * self.width + x]
    }
}

/// The RNG stream of each simulated process, so that changing one leaves the others' draws.
pub(crate) mod stream {
    /// Depth noise and dropouts.
    pub const DEPTH: u64 = 1;
    /// Likelihood-map gains and spurious blobs.
    pub const LIKELIHOOD: u64 = 2;
    /// Keypoint pixel noise.
    pub const KEYPOINTS: u64 = 3;
}

/// A seeded generator for one process.
pub(crate) fn rng(seed: u64, stream: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(stream);
    r
}

/// A standard normal sample (Box–Muller).
pub(crate) fn gaussian(rng: &mut impl Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>(); // in (0, 1]
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// Renders the depth image (millimetres, 0 = none) of `scene` seen from `camera` (optical
/// frame → world) and the exact labels and depths behind it.
pub fn render(
    scene: &Scene,
    sensor: &DepthSensor,
    noise: &NoiseModel,
    camera: &Transform,
    seed: u64,
) -> (Vec<u16>, GroundTruth) {
    let (w, h) = (sensor.width, sensor.height);
    let mut labels = vec![NOTHING; w * h];
    let mut depth = vec![0f32; w * h];
    // cos of the angle between ray and normal, per pixel (1 = head-on).
    let mut incidence = vec![0f32; w * h];
    // The ray is cast out to the farthest depth the sensor reads, along the pixel's direction.
    for y in 0..h {
        for x in 0..w {
            let ray = sensor.ray(x, y);
            let norm = ray.norm();
            let dir = camera.rotation * (ray / norm);
            if let Some(hit) = scene.cast(&camera.translation, &dir, sensor.max_range * norm) {
                let i = y * w + x;
                labels[i] = scene.bodies[hit.body].label.code();
                depth[i] = (hit.distance / norm) as f32;
                incidence[i] = (-dir.dot(&hit.normal)) as f32;
            }
        }
    }
    let truth = GroundTruth {
        width: w,
        height: h,
        labels,
        depth,
    };
    (measure(&truth, &incidence, sensor, noise, seed), truth)
}

/// The noisy measurement of exact depths (see [`NoiseModel`]).
fn measure(
    truth: &GroundTruth,
    incidence: &[f32],
    sensor: &DepthSensor,
    noise: &NoiseModel,
    seed: u64,
) -> Vec<u16> {
    let (w, h) = (truth.width, truth.height);
    let cos_max = noise.max_incidence_deg.to_radians().cos();
    let mut rng = rng(seed, stream::DEPTH);
    let mut out = vec![0u16; w * h];
    for y in 0..h {
        for x in 0..w {
            let i = y * w + x;
            let z = truth.depth[i] as f64;
            // Draw for every pixel, seen or not, so one pixel's fate does not shift the next's.
            let (u_edge, u_mix, u_drop, n) = (
                rng.random::<f64>(),
                rng.random::<f64>(),
                rng.random::<f64>(),
                gaussian(&mut rng),
            );
            if z == 0.0 || (incidence[i] as f64) < cos_max {
                continue;
            }
            // The farthest-jumping 4-neighbour (none seen counts as an infinite jump).
            let mut other: Option<f64> = None;
            let mut jump = 0.0f64;
            for (nx, ny) in [
                (x.wrapping_sub(1), y),
                (x + 1, y),
                (x, y.wrapping_sub(1)),
                (x, y + 1),
            ] {
                if nx >= w || ny >= h {
                    continue;
                }
                let zn = truth.depth[ny * w + nx] as f64;
                let (d, o) = if zn == 0.0 {
                    (f64::INFINITY, None)
                } else {
                    ((zn - z).abs(), Some(zn))
                };
                if d > jump {
                    jump = d;
                    other = o;
                }
            }
            let mut z_meas = z;
            if jump > noise.edge_jump {
                match other {
                    Some(zn) if u_edge >= noise.edge_invalid => z_meas = z + (zn - z) * u_mix,
                    _ => continue,
                }
            }
            if u_drop < noise.dropout {
                continue;
            }
            z_meas += noise.sigma(z_meas) * n;
            if z_meas < sensor.min_range || z_meas > sensor.max_range {
                continue;
            }
            out[i] = (z_meas * 1000.0).round().clamp(1.0, u16::MAX as f64) as u16;
        }
    }
    out
}
