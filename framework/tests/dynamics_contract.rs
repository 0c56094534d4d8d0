//! The dynamics functions check their argument sizes at entry and name the function, the
//! argument and both sizes (the old code read past or short of the vectors silently: a `q`
//! one entry too long was accepted).

mod common;

use nalgebra::DVector;
use std::panic::{catch_unwind, AssertUnwindSafe};
use tact_framework::dynamics::{self, Data};
use tact_framework::model::{Model, RootJoint};

/// The panic message of `f`, which must panic.
fn panic_message(f: impl FnOnce()) -> String {
    let e = catch_unwind(AssertUnwindSafe(f)).expect_err("must panic");
    e.downcast_ref::<String>()
        .cloned()
        .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
        .unwrap_or_default()
}

#[test]
fn wrong_sizes_are_refused_with_the_expected_and_found_sizes() {
    // Two links: nq = nv = 2.
    let urdf = common::pendulum_urdf(&[1.0, 1.0], &[0.5, 0.5], &[0.25, 0.25], &[0.01, 0.01]);
    let model = Model::from_urdf_str(&urdf, RootJoint::Fixed, "two").unwrap();
    let mut data = Data::new(&model);
    let (q2, q3) = (DVector::zeros(2), DVector::zeros(3));
    let m = panic_message(|| {
        dynamics::rnea(&model, &mut data, &q3, &q2, &q2);
    });
    assert!(
        m.contains("rnea") && m.contains("`q` has 3") && m.contains("nq = 2"),
        "{m}"
    );
    let m = panic_message(|| {
        dynamics::aba(&model, &mut data, &q2, &q3, &q2);
    });
    assert!(
        m.contains("aba") && m.contains("`v` has 3") && m.contains("nv = 2"),
        "{m}"
    );
    let m = panic_message(|| {
        dynamics::forward_kinematics(&model, &mut data, &DVector::zeros(1));
    });
    assert!(
        m.contains("forward_kinematics") && m.contains("`q` has 1"),
        "{m}"
    );
    // Data of another model (one link).
    let one = common::pendulum_urdf(&[1.0], &[0.5], &[0.25], &[0.01]);
    let other = Model::from_urdf_str(&one, RootJoint::Fixed, "one").unwrap();
    let mut wrong = Data::new(&other);
    let m = panic_message(|| {
        dynamics::gravity(&model, &mut wrong, &q2);
    });
    assert!(
        m.contains("gravity") && m.contains("`data`") && m.contains("nv = 1"),
        "{m}"
    );
    // The right sizes pass.
    dynamics::rnea(&model, &mut data, &q2, &q2, &q2);
}
