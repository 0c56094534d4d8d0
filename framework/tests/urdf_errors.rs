//! Bad URDF input gives an error that names the file and the element at fault, never a panic.

mod common;

use proptest::prelude::*;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use tact_framework::model::ModelErrorKind;
use tact_framework::{Model, RootJoint};

const LINK: &str = r#"<inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial>"#;

fn two_links(joint: &str) -> String {
    format!(
        r#"<robot name="r"><link name="a">{LINK}</link><link name="b">{LINK}</link>{joint}</robot>"#
    )
}

fn revolute(name: &str, parent: &str, child: &str, extra: &str) -> String {
    format!(
        r#"<joint name="{name}" type="revolute"><parent link="{parent}"/><child link="{child}"/><axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>{extra}</joint>"#
    )
}

fn load(xml: &str) -> Result<Model, tact_framework::ModelError> {
    Model::from_urdf_str(xml, RootJoint::Fixed, "bad.urdf")
}

#[test]
fn each_bad_input_names_the_element_at_fault() {
    let inertial = |m: &str, ixx: &str, iyy: &str, izz: &str| {
        format!(
            r#"<robot name="r"><link name="heavy"><inertial><mass value="{m}"/><inertia ixx="{ixx}" ixy="0" ixz="0" iyy="{iyy}" iyz="0" izz="{izz}"/></inertial></link></robot>"#
        )
    };
    // (input, text the message must contain)
    let cases: Vec<(String, &str)> = vec![
        (
            "<robot name=\"r\"><link name=\"a\"></robot>".into(),
            "malformed XML",
        ),
        ("<robot name=\"r\"></robot>".into(), "no link"),
        (
            two_links(&revolute("j", "nowhere", "b", "")),
            "unknown parent link 'nowhere'",
        ),
        (
            two_links(&revolute("j", "a", "ghost", "")),
            "unknown child link 'ghost'",
        ),
        (
            format!(
                r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>{}{}</robot>"#,
                revolute("j1", "a", "c", ""),
                revolute("j2", "b", "c", "")
            ),
            "link 'c' is the child of both joint 'j1' and joint 'j2'",
        ),
        (
            format!(
                r#"<robot name="r"><link name="a"/><link name="b"/>{}{}</robot>"#,
                revolute("j1", "a", "b", ""),
                revolute("j2", "b", "a", "")
            ),
            "cycle",
        ),
        (
            format!(
                r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/><link name="d"/>{}{}{}</robot>"#,
                revolute("j1", "a", "b", ""),
                revolute("j2", "c", "d", ""),
                revolute("j3", "d", "c", "")
            ),
            "cycle through link 'c'",
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="b"/></robot>"#.into(),
            "exactly one root link",
        ),
        (
            r#"<robot name="r"><link name="a"/><link name="a"/></robot>"#.into(),
            "duplicate link name 'a'",
        ),
        (
            format!(
                r#"<robot name="r"><link name="a"/><link name="b"/><link name="c"/>{}{}</robot>"#,
                revolute("j", "a", "b", ""),
                revolute("j", "a", "c", "")
            ),
            "duplicate joint name 'j'",
        ),
        (
            two_links(&revolute("j", "a", "b", r#"<mimic joint="nobody"/>"#)),
            "joint 'j' mimics unknown joint 'nobody'",
        ),
        (
            two_links(&revolute("j", "a", "b", r#"<mimic joint="j"/>"#)),
            "loop",
        ),
        (
            inertial("-2", "0.1", "0.1", "0.1"),
            "link 'heavy' <mass>: the mass is negative",
        ),
        (
            inertial("1", "-0.3", "0.1", "0.1"),
            "link 'heavy' <inertia>: a principal moment is negative",
        ),
        // 0.1 + 0.1 < 0.5: no rigid body has these principal moments.
        (inertial("1", "0.1", "0.1", "0.5"), "triangle inequality"),
        (
            two_links(
                r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>"#,
            ),
            "joint 'j' <axis>: axis 0 0 0 has no direction",
        ),
        (
            two_links(
                r#"<joint name="j" type="revolute"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/><limit lower="1" upper="-1" effort="1" velocity="1"/></joint>"#,
            ),
            "joint 'j' <limit>: lower limit 1 is above upper limit -1",
        ),
        (
            two_links(
                r#"<joint name="j" type="floating"><parent link="a"/><child link="b"/></joint>"#,
            ),
            "joint 'j'",
        ),
        ("<notarobot/>".into(), "expected <robot>"),
    ];
    for (xml, expected) in cases {
        let err = load(&xml).expect_err(&format!("should be rejected: {xml}"));
        let msg = err.to_string();
        assert!(msg.starts_with("bad.urdf:"), "no file name in '{msg}'");
        assert!(
            msg.contains(expected),
            "'{msg}' does not mention '{expected}'"
        );
    }
}

#[test]
fn mimic_of_a_fixed_or_mismatched_joint_is_rejected() {
    let xml = format!(
        r#"<robot name="r"><link name="a"/><link name="b">{LINK}</link><link name="c">{LINK}</link>
        <joint name="weld" type="fixed"><parent link="a"/><child link="b"/></joint>
        {}</robot>"#,
        revolute("j", "b", "c", r#"<mimic joint="weld"/>"#)
    );
    let err = load(&xml).unwrap_err();
    assert!(
        matches!(err.kind, ModelErrorKind::InvalidMimic { .. }),
        "{err}"
    );
    let xml = format!(
        r#"<robot name="r"><link name="a"/><link name="b">{LINK}</link><link name="c">{LINK}</link>
        <joint name="slide" type="prismatic"><parent link="a"/><child link="b"/><axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
        {}</robot>"#,
        revolute("j", "b", "c", r#"<mimic joint="slide"/>"#)
    );
    assert!(load(&xml).unwrap_err().to_string().contains("same kind"));
}

#[test]
fn unknown_root_type_is_an_error() {
    let err = "wheeled".parse::<RootJoint>().unwrap_err();
    assert!(err.to_string().contains("unknown root joint 'wheeled'"));
    for ok in ["fixed", "free-flyer", "planar"] {
        assert_eq!(ok.parse::<RootJoint>().unwrap().as_str(), ok);
    }
}

#[test]
fn missing_file_names_the_path() {
    let err = Model::from_urdf_file("/nonexistent/robot.urdf", RootJoint::Fixed).unwrap_err();
    assert!(err
        .to_string()
        .starts_with("/nonexistent/robot.urdf: cannot read"));
}

/// Mutations of a valid URDF: the loader returns Ok or Err, never panics.
fn mutate(xml: &str, cut: usize, op: u8, byte: u8) -> String {
    let mut b = xml.as_bytes().to_vec();
    let at = cut % b.len().max(1);
    match op % 4 {
        0 => {
            b.truncate(at);
        }
        1 => {
            b.remove(at);
        }
        2 => b.insert(at, byte),
        _ => b[at] = byte,
    }
    String::from_utf8_lossy(&b).into_owned()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(400))]

    #[test]
    fn mutated_urdfs_never_panic(seed in 0u64..1000, cuts in proptest::collection::vec((0usize..100_000, 0u8..4, 32u8..127), 1..4)) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut xml = common::random_tree_urdf(&mut rng, 5, true, true);
        for (cut, op, byte) in cuts {
            xml = mutate(&xml, cut, op, byte);
        }
        for root in [RootJoint::Fixed, RootJoint::FreeFlyer, RootJoint::Planar] {
            if let Err(e) = Model::from_urdf_str(&xml, root, "mutated.urdf") {
                prop_assert!(e.to_string().starts_with("mutated.urdf:"));
            }
        }
    }

    #[test]
    fn random_valid_trees_load_with_consistent_indices(seed in 0u64..10_000, n in 1usize..20) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let xml = common::random_tree_urdf(&mut rng, n, true, true);
        let model = Model::from_urdf_str(&xml, RootJoint::FreeFlyer, "random.urdf").unwrap();
        // Parents come first, every link is a frame, coordinates are dense.
        for (i, &p) in model.parents.iter().enumerate().skip(1) {
            prop_assert!(p < i);
        }
        prop_assert_eq!(model.frames.len(), xml.matches("<link ").count());
        let owned: usize = model.joints.iter().map(|j| j.nv).sum();
        prop_assert_eq!(owned, model.nv);
        prop_assert_eq!(model.nv, 6 + model.actuated_joints().count());
    }
}
