//! The URDF corpus of `tests/fixtures/urdf_corpus/` (written by its `gen.py`): every broken
//! file is refused with the line, column and message of `expected.toml`, every valid edge
//! case loads and means what the URDF says; plus the sizes and depths that once hung or
//! overflowed the stack.

use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use tact_framework::model::JointKind;
use tact_framework::{Model, RootJoint};

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/fixtures/urdf_corpus")
}

fn expected() -> toml::Table {
    let text = std::fs::read_to_string(corpus().join("expected.toml")).unwrap();
    text.parse().unwrap()
}

fn load(stem: &str, root: RootJoint) -> Result<Model, tact_framework::ModelError> {
    Model::from_urdf_file(corpus().join(format!("{stem}.urdf")), root)
}

#[test]
fn every_file_of_the_corpus_is_listed() {
    let e = expected();
    let mut listed: BTreeSet<String> = e["broken"].as_table().unwrap().keys().cloned().collect();
    for v in e["valid"]["files"].as_array().unwrap() {
        assert!(
            listed.insert(v.as_str().unwrap().to_string()),
            "{v} listed twice"
        );
    }
    let on_disk: BTreeSet<String> = std::fs::read_dir(corpus())
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            (p.extension()? == "urdf")
                .then(|| p.file_stem().unwrap().to_string_lossy().into_owned())
        })
        .collect();
    assert_eq!(listed, on_disk);
    // The issue asks for at least 60 broken files.
    assert!(e["broken"].as_table().unwrap().len() >= 60);
}

#[test]
fn each_broken_file_is_refused_at_its_place_with_its_message() {
    let mut failures = Vec::new();
    for (stem, want) in expected()["broken"].as_table().unwrap() {
        let path = corpus().join(format!("{stem}.urdf"));
        let line = want["line"].as_integer().unwrap();
        let column = want["column"].as_integer().unwrap();
        let message = want["message"].as_str().unwrap();
        let prefix = if line == 0 {
            format!("{}: ", path.display())
        } else {
            format!("{}:{line}:{column}: ", path.display())
        };
        // Every root joint reads the file the same way.
        for root in [RootJoint::Fixed, RootJoint::FreeFlyer, RootJoint::Planar] {
            match load(stem, root) {
                Ok(_) => failures.push(format!("{stem}: loaded")),
                Err(e) => {
                    let got = e.to_string();
                    if std::env::var_os("URDF_CORPUS_PRINT").is_some() {
                        println!("{got}");
                    }
                    if !got.starts_with(&prefix) || !got[prefix.len()..].contains(message) {
                        failures.push(format!(
                            "{stem}: got\n    {got}\n  expected\n    {prefix}…{message}…"
                        ));
                    }
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn each_valid_file_loads() {
    for v in expected()["valid"]["files"].as_array().unwrap() {
        let stem = v.as_str().unwrap();
        for root in [RootJoint::Fixed, RootJoint::FreeFlyer, RootJoint::Planar] {
            load(stem, root).unwrap_or_else(|e| panic!("{stem} ({root}): {e}"));
        }
    }
}

/// The valid edge cases mean what the URDF says.
#[test]
fn valid_edge_cases_keep_their_meaning() {
    let fixed = |stem| load(stem, RootJoint::Fixed).unwrap();
    let body_of = |m: &Model, link: &str| m.frames[m.frame_index(link).unwrap()].body;

    // A zero-mass link welded to `a` (1 kg) adds nothing.
    let m = fixed("valid_zero_mass");
    assert_eq!(m.total_mass(), 1.0);
    assert_eq!(m.frames[m.frame_index("b").unwrap()].link_mass, 0.0);
    assert_eq!(m.nbodies(), 1);

    // A 0.2 kg point mass 0.1 m along x of `b`: no moments about its centre, so about the
    // joint axis (z) it has m d² = 0.2 · 0.01 = 0.002 kg·m².
    let m = fixed("valid_point_mass");
    let y = &m.inertias[body_of(&m, "b")];
    assert_eq!(y.mass, 0.2);
    // (Moving the mass to its centre leaves round-off of 1e-35, not a moment.)
    assert!(y.inertia_com.norm() < 1e-30, "{}", y.inertia_com);
    assert!((y.inertia_origin()[(2, 2)] - 0.002).abs() < 1e-15);

    // A massless link with moments keeps them (as Pinocchio does): bolt's feet.
    let m = fixed("valid_massless_with_moments");
    let y = &m.inertias[body_of(&m, "b")];
    assert_eq!(y.mass, 0.0);
    assert_eq!(
        y.inertia_com.diagonal(),
        nalgebra::Vector3::new(5.7e-7, 8.4e-7, 5.3e-7)
    );

    // jc mimics jb (×2, +0.1) which mimics ja (×3, +0.2): q_c = 6 q_a + 0.5.
    let m = fixed("valid_mimic_chain");
    let jc = &m.joints[m.joint_index("jc").unwrap()];
    let mimic = jc.mimic.as_ref().unwrap();
    assert_eq!(mimic.master, "ja");
    assert_eq!(mimic.multiplier, 6.0);
    assert!((mimic.offset - 0.5).abs() < 1e-15);
    assert_eq!(m.nv, 1);

    // A continuous joint without <limit> is unbounded in position, speed and effort.
    let m = fixed("valid_continuous_without_limit");
    let j = &m.joints[m.joint_index("j").unwrap()];
    assert_eq!((j.lower, j.upper), (f64::NEG_INFINITY, f64::INFINITY));
    assert_eq!(
        (j.velocity_limit, j.effort_limit),
        (f64::INFINITY, f64::INFINITY)
    );

    // Only fixed joints: one body, no coordinate with a fixed root, 3 links of 1 kg.
    let m = fixed("valid_fixed_only");
    assert_eq!((m.nbodies(), m.nq, m.nv), (1, 0, 0));
    assert_eq!(m.total_mass(), 3.0);
    assert_eq!(m.frames.len(), 3);

    // The specification's defaults: axis 1 0 0, lower = upper = 0, identity origin.
    let m = fixed("valid_defaults");
    let b = m.joint_index("j").unwrap();
    let j = &m.joints[b];
    assert_eq!(
        j.kind,
        JointKind::Revolute {
            axis: nalgebra::Vector3::x()
        }
    );
    assert_eq!(
        (j.lower, j.upper, j.effort_limit, j.velocity_limit),
        (0.0, 0.0, 1.0, 1.0)
    );
    assert_eq!(m.placements[b].translation, nalgebra::Vector3::zeros());

    let m = fixed("valid_single_link");
    assert_eq!((m.nbodies(), m.nv, m.total_mass()), (1, 0, 1.0));
}

/// `n` links in a chain of revolute joints.
fn chain(n: usize) -> String {
    let mut s = String::from("<robot name=\"chain\">\n");
    for i in 0..n {
        s += &format!(
            "<link name=\"l{i}\"><inertial><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" \
             ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\n"
        );
        if i > 0 {
            s += &format!(
                "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"l{}\"/><child \
                 link=\"l{i}\"/><origin xyz=\"0 0 0.1\"/><axis xyz=\"0 1 0\"/><limit \
                 lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>\n",
                i - 1
            );
        }
    }
    s + "</robot>\n"
}

/// A 20 000-link chain loads (the old loader took 27 s for 4 000: a path per body and a
/// subtree test through those paths, O(n³)). Its speed is measured in
/// `benches/urdf.rs`; here: the supports and subtrees it describes are right.
#[test]
fn a_long_chain_loads_with_linear_supports_and_subtrees() {
    let n = 20_000;
    let m = Model::from_urdf_str(&chain(n), RootJoint::Fixed, "chain.urdf").unwrap();
    assert_eq!((m.nbodies(), m.nv), (n, n - 1));
    // Body b of a chain has every body below it in its subtree and b + 1 supports.
    assert_eq!(m.subtree(0), 0..n);
    assert_eq!(m.subtree(n / 2), n / 2..n);
    assert_eq!(m.depth[n - 1], n - 1);
    assert!(m.supports(n - 1).eq(0..n));
    assert!(m.is_ancestor(3, n - 1) && !m.is_ancestor(n - 1, 3));
}

/// XML nested 100 000 deep inside a link is refused before it is parsed (roxmltree parses
/// by recursion; the old serde-based reader overflowed): on a normal test thread, 2 MiB of
/// stack. Nesting up to 500 deep, tinyxml2's limit (urdfdom's reader), loads.
#[test]
fn deeply_nested_xml_is_refused_without_overflowing_the_stack() {
    let head = "<robot name=\"deep\"><link name=\"a\">";
    let nested = |depth: usize, closed: bool| {
        let close = if closed {
            "</a>".repeat(depth) + "</link></robot>"
        } else {
            String::new()
        };
        format!("{head}{}{close}", "<a>".repeat(depth))
    };
    // <robot> and <link> are levels 1 and 2, so the 499th <a> is the 501st level.
    let column = head.len() + 498 * "<a>".len() + 1;
    for closed in [true, false] {
        let e = Model::from_urdf_str(&nested(100_000, closed), RootJoint::Fixed, "deep.urdf")
            .unwrap_err();
        assert_eq!(
            e.to_string(),
            format!(
                "deep.urdf:1:{column}: malformed XML: elements nested more than 500 deep \
                 (tinyxml2, the XML reader of urdfdom and Pinocchio, stops there too)"
            )
        );
    }
    let m = Model::from_urdf_str(&nested(498, true), RootJoint::Fixed, "deep.urdf").unwrap();
    assert_eq!(m.frames.len(), 1);
    // Nesting inside comments, CDATA and attribute values is not nesting.
    let text = format!(
        "{head}<!--{}--><![CDATA[{}]]><x v=\"{}\"/></link></robot>",
        "<a>".repeat(1000),
        "<a>".repeat(1000),
        "/>".repeat(1000)
    );
    Model::from_urdf_str(&text, RootJoint::Fixed, "deep.urdf").unwrap();
}

/// Supports and subtrees of a branching tree agree with a walk through the parents.
#[test]
fn supports_and_subtrees_agree_with_the_parents() {
    let m = Model::from_urdf_file(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../plugins/robots/pepper/urdf/pepper.urdf"),
        RootJoint::Planar,
    )
    .unwrap();
    let n = m.nbodies();
    for b in 0..n {
        let mut path = vec![b];
        while let Some(&p) = path.last().filter(|&&p| m.parents[p] != usize::MAX) {
            path.push(m.parents[p]);
        }
        path.reverse();
        assert!(
            m.supports(b).eq(path.iter().copied()),
            "supports of body {b}"
        );
        assert_eq!(m.supports(b).len(), path.len());
        assert_eq!(m.depth[b] + 1, path.len());
        for d in 0..n {
            let below = {
                let mut x = d;
                while x != usize::MAX && x != b {
                    x = m.parents[x];
                }
                x == b
            };
            assert_eq!(m.subtree(b).contains(&d), below, "subtree of {b}, body {d}");
            assert_eq!(m.is_ancestor(b, d), below);
        }
    }
}
