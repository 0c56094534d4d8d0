//! Simulator parameters are checked where they are read: finite and in a documented range,
//! with an error that names the key.

use std::sync::Arc;

use tact_framework::controller::Controller;
use tact_framework::model::{Model, RootJoint};
use tact_framework::robot::Robot;
use tact_sim::Simulation;
use toml::Table;

fn table(text: &str) -> Table {
    toml::from_str(text).unwrap_or_else(|e| panic!("{e}\n{text}"))
}

/// A two-joint pendulum `arm` (joints j0, j1 about y, 1 kg links 0.5 m long, limits
/// ±10 rad, effort 100 N·m so the default motor sizing applies).
fn controller() -> Controller {
    let link = |i: usize| {
        format!(
            "<link name=\"l{i}\"><inertial><origin xyz=\"0 0 -0.25\"/><mass value=\"1\"/>\
             <inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>"
        )
    };
    let joint = |i: usize, parent: &str, z: f64| {
        format!(
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"0 0 {z}\"/><axis xyz=\"0 1 0\"/>\
             <limit lower=\"-10\" upper=\"10\" effort=\"100\" velocity=\"10\"/></joint>"
        )
    };
    let urdf = format!(
        "<robot name=\"pendulum\"><link name=\"base\"/>{}{}{}{}</robot>",
        link(0),
        joint(0, "base", 0.0),
        link(1),
        joint(1, "l0", -0.5)
    );
    let model = Model::from_urdf_str(&urdf, RootJoint::Fixed, "arm").unwrap();
    let mut ctl = Controller::new(0.005);
    ctl.add_robot(Robot::from_model("arm", Arc::new(model)));
    ctl
}

#[test]
fn simulation_parameters_out_of_range_are_refused_with_the_key() {
    let ctl = controller();
    for (text, key) in [
        // A 1 s physics step resolves no contact.
        ("physics_dt = 1.0", "physics_dt"),
        // A zero threshold reports every touch sensor pressed.
        ("touch_threshold = 0", "touch_threshold"),
        ("contact_friction = 1e3", "contact_friction"),
        ("contact_stiffness = 1e12", "contact_stiffness"),
        (
            "[[touches]]\nrobot = \"arm\"\nframe = \"l1\"\nforce = [0, 0, nan]",
            "touches[0].force[2]",
        ),
        (
            "[[touches]]\nrobot = \"arm\"\nframe = \"l1\"\nforce = [0, 0, 1]\nduration = nan",
            "touches[0].duration",
        ),
        (
            "[[obstacles]]\nshape = \"sphere\"\nradius = inf",
            "obstacles[0].radius",
        ),
        (
            "[robots.arm.joints.j0]\nkp = 1e9",
            "robots.arm.joints.j0.kp",
        ),
        (
            "[robots.arm.joints.j0]\nbacklash = 1.0",
            "robots.arm.joints.j0.backlash",
        ),
    ] {
        let e = Simulation::from_config(&table(text), &ctl, 0)
            .err()
            .unwrap_or_else(|| panic!("{text}: accepted"));
        assert_eq!(e.key, key, "{text}: {e}");
    }
    Simulation::from_config(&table("physics_dt = 0.001\ntouch_threshold = 0.5"), &ctl, 0).unwrap();
}
