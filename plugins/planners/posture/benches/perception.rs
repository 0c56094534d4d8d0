//! Time of the segmentation of one perceived frame (thesis §3.3.2: masks, dilation, head
//! ellipse, torso polygon, back-projection, outlier filter, down-sampling) and of rendering
//! it. Issue 16's target for the whole pipeline (segmentation, fit, hulls, posture
//! generation; rendering excluded) is 100 ms.

use nalgebra::Vector3;
use std::sync::Arc;
use tact_posture_generation::perception::setup::{
    phri_chair, place_person, scene_of, seated_posture,
};
use tact_posture_generation::perception::{
    look_at, perceive, DepthSensor, LikelihoodModel, NoiseModel, Scene,
};
use tact_posture_generation::segmentation::{segment, SegmentOptions};

fn main() {
    divan::main();
}

/// examples/phri_init.toml's seated person and chair.
fn scene() -> Scene {
    let person = place_person(
        Arc::new(tact_human::Human),
        [1.2, 0.0, 0.68],
        [0.0, 0.0, std::f64::consts::PI],
        &seated_posture(),
    )
    .unwrap();
    scene_of(&person, &phri_chair(1.2, 0.0)).unwrap()
}

/// The camera of tests/perc_segmentation.rs: Pepper's head height, ≈ 1 m from the left arm.
fn camera() -> tact_framework::spatial::Transform {
    look_at(
        Vector3::new(0.35, -0.45, 1.25),
        Vector3::new(1.15, -0.1, 0.85),
    )
}

/// Segmentation of one 640 × 576 frame into 16 down-sampled sub-clouds.
#[divan::bench(sample_count = 10)]
fn segment_frame(bencher: divan::Bencher) {
    let scene = scene();
    let (frame, _) = perceive(
        &scene,
        &DepthSensor::azure_nfov_unbinned(),
        &NoiseModel::azure(),
        &LikelihoodModel::default(),
        &camera(),
        1,
    );
    let options = SegmentOptions::default();
    bencher.bench(|| segment(&frame, &options));
}

/// Rendering (ray casting, noise, likelihood maps, keypoints) of one frame.
#[divan::bench(sample_count = 5)]
fn perceive_frame(bencher: divan::Bencher) {
    let scene = scene();
    let cam = camera();
    bencher.bench(|| {
        perceive(
            &scene,
            &DepthSensor::azure_nfov_unbinned(),
            &NoiseModel::azure(),
            &LikelihoodModel::default(),
            &cam,
            1,
        )
    });
}
