//! Multi-contact posture generation on a human point cloud (thesis Ch. 3), the parts done so
//! far: PLY point clouds in ([`ply`]), B-spline/NURBS surfaces and planar curves with first
//! and second derivatives ([`bspline`]), the least-squares surface fit (eq. 3.2, [`fit`]), the
//! closed trimming curve and point-in-trim test (eq. 3.3, [`trim`]), convex hulls of
//! sub-clouds ([`hull`]), voxel down-sampling ([`cloud`]), synthetic depth views of body segments ([`synthetic`]) and the JSON
//! files of `tact pg` ([`format`]). [`fit_cloud`] runs fit and trim together.

pub mod bspline;
pub mod cloud;
pub mod fit;
pub mod format;
pub mod hull;
pub mod parts;
pub mod perception;
pub mod pg;
pub mod ply;
pub mod problem;
pub mod scenario;
pub mod segmentation;
pub mod solve;
pub mod synthetic;
pub mod trim;

use nalgebra::Vector3;

/// A trimmed surface fitted to a cloud: surface, trimming curve and both fits' figures.
#[derive(Debug, Clone)]
pub struct TrimmedFit {
    /// The surface fit (surface, parameters, errors).
    pub surface: fit::SurfaceFit,
    /// The trimming-curve fit.
    pub trim: trim::TrimFit,
}

impl TrimmedFit {
    /// The `tact pg fit-surface` file of this fit.
    pub fn to_file(&self) -> format::SurfaceFile {
        format::SurfaceFile::new(
            &self.surface.surface,
            Some(&self.trim.curve),
            Some(format::FitFigures {
                mse_m2: self.surface.mse_m2,
                max_error_m: self.surface.max_error_m,
                points: self.surface.params.len(),
                trim_mse: Some(self.trim.mse),
            }),
        )
    }
}

/// Fits a surface to `points`, then a trimming curve around the points' parameters.
pub fn fit_cloud(
    points: &[Vector3<f64>],
    surface: &fit::FitOptions,
    trim: &trim::TrimOptions,
) -> Result<TrimmedFit, String> {
    let surface = fit::fit_surface(points, surface).map_err(|e| e.0)?;
    let trim = trim::fit_trim(&surface.params, trim).map_err(|e| e.0)?;
    Ok(TrimmedFit { surface, trim })
}
