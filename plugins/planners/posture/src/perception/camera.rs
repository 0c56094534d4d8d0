//! The depth sensor: resolution, pinhole intrinsics, range, and its noise model.

use nalgebra::Vector3;

/// A pinhole depth sensor (no lens distortion: the image is taken as rectified).
#[derive(Debug, Clone, PartialEq)]
pub struct DepthSensor {
    /// Image width (pixels).
    pub width: usize,
    /// Image height (pixels).
    pub height: usize,
    /// Focal length in x (pixels).
    pub fx: f64,
    /// Focal length in y (pixels).
    pub fy: f64,
    /// Principal point x (pixels).
    pub cx: f64,
    /// Principal point y (pixels).
    pub cy: f64,
    /// Nearest depth the sensor measures (m).
    pub min_range: f64,
    /// Farthest depth the sensor measures (m).
    pub max_range: f64,
}

impl DepthSensor {
    /// The Azure Kinect's narrow-field unbinned depth mode (robot-facts/azure_kinect.toml:
    /// 640 × 576 pixels, 75° × 65° field of view, 0.5–3.86 m), focal lengths from the field of
    /// view, principal point at the image centre.
    pub fn azure_nfov_unbinned() -> DepthSensor {
        DepthSensor::from_fov(640, 576, 75.0, 65.0, 0.5, 3.86)
    }

    /// The Azure Kinect's narrow-field 2 × 2 binned mode (320 × 288, 75° × 65°, 0.5–5.46 m).
    pub fn azure_nfov_binned() -> DepthSensor {
        DepthSensor::from_fov(320, 288, 75.0, 65.0, 0.5, 5.46)
    }

    /// A sensor of `width` × `height` pixels with the given full fields of view (degrees).
    pub fn from_fov(
        width: usize,
        height: usize,
        fov_x_deg: f64,
        fov_y_deg: f64,
        min_range: f64,
        max_range: f64,
    ) -> DepthSensor {
        let (cx, cy) = (width as f64 / 2.0, height as f64 / 2.0);
        DepthSensor {
            width,
            height,
            fx: cx / (fov_x_deg.to_radians() / 2.0).tan(),
            fy: cy / (fov_y_deg.to_radians() / 2.0).tan(),
            cx,
            cy,
            min_range,
            max_range,
        }
    }

    /// The ray through the centre of pixel (x, y) in the optical frame, scaled to z = 1.
    pub fn ray(&self, x: usize, y: usize) -> Vector3<f64> {
        Vector3::new(
            (x as f64 + 0.5 - self.cx) / self.fx,
            (y as f64 + 0.5 - self.cy) / self.fy,
            1.0,
        )
    }

    /// The point of pixel (x, y) at depth `z` (m) in the optical frame (back-projection).
    pub fn back_project(&self, x: usize, y: usize, z: f64) -> Vector3<f64> {
        self.ray(x, y) * z
    }

    /// The pixel coordinates (continuous, pixel centres at +0.5) of an optical-frame point in
    /// front of the camera, `None` behind it.
    pub fn project(&self, p: &Vector3<f64>) -> Option<(f64, f64)> {
        (p.z > 1e-6).then(|| (self.fx * p.x / p.z + self.cx, self.fy * p.y / p.z + self.cy))
    }

    /// Number of pixels.
    pub fn pixels(&self) -> usize {
        self.width * self.height
    }
}

/// How the measured depth departs from the true one (besides the image's 1 mm steps).
#[derive(Debug, Clone, PartialEq)]
pub struct NoiseModel {
    /// Standard deviation of the depth noise at 1 m (m); it grows as z².
    pub sigma_at_1m: f64,
    /// Largest angle between the ray and the surface normal that still returns depth (deg).
    pub max_incidence_deg: f64,
    /// A pixel whose true depth differs from a 4-neighbour's by more than this (m) straddles
    /// a depth edge: its return mixes both surfaces.
    pub edge_jump: f64,
    /// Probability that such an edge pixel is invalidated; otherwise it becomes a flying
    /// pixel, its depth drawn uniformly between the two surfaces'.
    pub edge_invalid: f64,
    /// Probability that any other pixel returns nothing (low reflectance, multipath).
    pub dropout: f64,
}

impl NoiseModel {
    /// The Azure Kinect as simulated here: σ = 1 mm at 1 m (the manufacturer bounds the random
    /// error by 17 mm over the whole range; about 1 mm at 1 m is what independent evaluations
    /// measure), no return beyond 80° incidence, edges at 3 cm jumps with 80 % of
    /// them invalidated (the SDK drops most mixed pixels), 0.2 % random dropouts.
    pub fn azure() -> NoiseModel {
        NoiseModel {
            sigma_at_1m: 0.001,
            max_incidence_deg: 80.0,
            edge_jump: 0.03,
            edge_invalid: 0.8,
            dropout: 0.002,
        }
    }

    /// No noise at all: exact depth (still in the image's 1 mm steps), nothing dropped.
    pub fn exact() -> NoiseModel {
        NoiseModel {
            sigma_at_1m: 0.0,
            max_incidence_deg: 90.0,
            edge_jump: f64::INFINITY,
            edge_invalid: 0.0,
            dropout: 0.0,
        }
    }

    /// Depth noise standard deviation at depth `z` (m).
    pub fn sigma(&self, z: f64) -> f64 {
        self.sigma_at_1m * z * z
    }
}

/// The optical frame (z forward, x right, y down) → world of a camera at `eye` looking at
/// `target`, its image rows horizontal (world z up; `target` must not be straight above or
/// below `eye`).
pub fn look_at(eye: Vector3<f64>, target: Vector3<f64>) -> tact_framework::spatial::Transform {
    let z = (target - eye).normalize();
    let x = z.cross(&Vector3::z()).normalize();
    let y = z.cross(&x);
    tact_framework::spatial::Transform::new(nalgebra::Matrix3::from_columns(&[x, y, z]), eye)
}
