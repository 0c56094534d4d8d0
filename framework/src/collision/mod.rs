//! Convex shapes and the distances between them.
//!
//! parry3d-f64 does the geometry; it is kept behind this module so that the rest of tact sees
//! only nalgebra types and [`Transform`](crate::spatial::Transform) poses. All conversions to
//! parry's glam types live in the private `convert` module.

mod bound;
mod convert;
mod distance;
mod shape;

pub use bound::{distance_lower_bound, max_displacement};
pub use distance::{distance, Proximity};
pub use shape::{Shape, ShapeError};
