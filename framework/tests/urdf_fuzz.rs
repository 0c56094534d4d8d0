//! Property test: the bundled URDFs (Pepper, NAO, the human), mutated the ways a broken
//! or hostile file differs from a good one — attributes and elements deleted, duplicated
//! or given other values, NaN, infinities, huge numbers, text cut short, stray bytes — load
//! or are refused with an error that names the file, and never panic or hang.
//!
//! 3 × 3 400 cases per run (`mutated_bundled_urdfs_load_or_are_refused`); the long run,
//! 3 × 100 000 cases, is
//! `cargo test --release -p tact-framework --test urdf_fuzz -- --ignored`.

use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError, TestRunner};
use std::path::Path;
use std::sync::mpsc;
use std::time::Duration;
use tact_framework::dynamics::{self, Data};
use tact_framework::{Model, RootJoint};

/// The bundled robots' URDFs, read once.
fn bundled() -> Vec<(&'static str, String)> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../plugins/robots");
    ["pepper", "nao", "human"]
        .into_iter()
        .map(|r| {
            let p = root.join(r).join("urdf").join(format!("{r}.urdf"));
            (r, std::fs::read_to_string(&p).unwrap())
        })
        .collect()
}

/// Values that break a number: not finite, out of range, not numbers, wrong counts.
const BAD_VALUES: &[&str] = &[
    "NaN",
    "nan",
    "inf",
    "-inf",
    "infinity",
    "1e999",
    "-1e999",
    "1e308",
    "-1e308",
    "1e-320",
    "0",
    "-0",
    "-1",
    "-1e9",
    "",
    " ",
    "abc",
    "1 2",
    "1 2 3 4",
    "0x10",
    "1,5",
    "--1",
    "1e",
    "revolute",
    "fixed",
    "floating",
    "prismatic",
    "continuous",
    "root_joint",
    "\u{e9}",
];

/// Byte ranges of every `name="value"` attribute value, and of every element
/// (`<tag .../>` or `<tag ...>...</tag>` without nesting of the same tag).
fn attribute_values(xml: &str) -> Vec<(usize, usize)> {
    let b = xml.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(k) = xml[i..].find("=\"") {
        let start = i + k + 2;
        let Some(len) = xml[start..].find('"') else {
            break;
        };
        out.push((start, start + len));
        i = start + len + 1;
        if i >= b.len() {
            break;
        }
    }
    out
}

fn elements(xml: &str) -> Vec<(usize, usize)> {
    let mut out = Vec::new();
    let mut i = 0;
    while let Some(k) = xml[i..].find('<') {
        let start = i + k;
        i = start + 1;
        let rest = &xml[start + 1..];
        let name_len = rest
            .find(|c: char| !(c.is_ascii_alphanumeric() || c == '_'))
            .unwrap_or(rest.len());
        if name_len == 0 {
            continue;
        }
        let name = &rest[..name_len];
        let Some(gt) = xml[start..].find('>') else {
            break;
        };
        let open_end = start + gt + 1;
        if xml[..open_end].ends_with("/>") {
            out.push((start, open_end));
        } else if let Some(c) = xml[open_end..].find(&format!("</{name}>")) {
            out.push((start, open_end + c + name.len() + 3));
        }
    }
    out
}

/// One edit of the text; `a`, `b`, `c` pick where and what.
fn mutate(xml: &mut String, op: u8, a: usize, b: usize, c: usize) {
    let attrs = attribute_values(xml);
    let elems = elements(xml);
    match op % 9 {
        // A value replaced by a bad one.
        0 if !attrs.is_empty() => {
            let (s, e) = attrs[a % attrs.len()];
            xml.replace_range(s..e, BAD_VALUES[b % BAD_VALUES.len()]);
        }
        // A value replaced by another attribute's value (names become other names).
        1 if attrs.len() > 1 => {
            let (s, e) = attrs[a % attrs.len()];
            let (s2, e2) = attrs[b % attrs.len()];
            let other = xml[s2..e2].to_string();
            xml.replace_range(s..e, &other);
        }
        // A whole attribute deleted: from the space before its name to its closing quote.
        2 if !attrs.is_empty() => {
            let (s, e) = attrs[a % attrs.len()];
            let name_start = xml[..s].rfind(' ').unwrap_or(s);
            xml.replace_range(name_start..e + 1, "");
        }
        // An element deleted.
        3 if !elems.is_empty() => {
            let (s, e) = elems[a % elems.len()];
            xml.replace_range(s..e, "");
        }
        // An element duplicated.
        4 if !elems.is_empty() => {
            let (s, e) = elems[a % elems.len()];
            let copy = xml[s..e].to_string();
            xml.insert_str(e, &copy);
        }
        // An element moved elsewhere (into another element, or out of its parent).
        5 if elems.len() > 1 => {
            let (s, e) = elems[a % elems.len()];
            let piece = xml[s..e].to_string();
            xml.replace_range(s..e, "");
            let (t, _) = elements(xml)
                .get(b % elems.len().max(1))
                .copied()
                .unwrap_or((0, 0));
            xml.insert_str(t.min(xml.len()), &piece);
        }
        // A number inside a value scaled to huge or tiny, keeping the rest.
        6 if !attrs.is_empty() => {
            let (s, e) = attrs[a % attrs.len()];
            let scaled = xml[s..e]
                .split_whitespace()
                .map(|w| match w.parse::<f64>() {
                    Ok(v) => format!("{:e}", v * [1e300, -1e300, 1e-300, 1e15][b % 4]),
                    Err(_) => w.to_string(),
                })
                .collect::<Vec<_>>()
                .join(" ");
            xml.replace_range(s..e, &scaled);
        }
        // Cut short.
        7 => {
            let mut at = a % (xml.len() + 1);
            while !xml.is_char_boundary(at) {
                at -= 1;
            }
            xml.truncate(at);
        }
        // A stray character (markup, quote, entity, non-ASCII).
        _ => {
            let mut at = a % (xml.len() + 1);
            while !xml.is_char_boundary(at) {
                at -= 1;
            }
            let stray = [
                "<", ">", "\"", "&", "&amp;", "/", "=", "<a>", "]]>", "\u{0}", "\u{fffd}",
            ];
            xml.insert_str(at, stray[c % stray.len()]);
        }
    }
}

/// Loads one mutated text; a model that loads also gets kinematics and dynamics at rest.
fn check(robot: &str, xml: &str, root: RootJoint) -> Result<(), TestCaseError> {
    let source = format!("{robot}-mutated.urdf");
    match Model::from_urdf_str(xml, root, &source) {
        Ok(model) => {
            let mut data = Data::new(&model);
            let q = model.neutral();
            let v = nalgebra::DVector::zeros(model.nv);
            dynamics::forward_kinematics(&model, &mut data, &q);
            dynamics::rnea(&model, &mut data, &q, &v, &v);
        }
        Err(e) => {
            let msg = e.to_string();
            prop_assert!(
                msg.starts_with(&format!("{source}:")),
                "no file name: {msg}"
            );
        }
    }
    Ok(())
}

/// Runs `cases` mutated loads per bundled robot on a worker thread; fails if one panics,
/// and if the whole run has not finished after `deadline` (a hang: a healthy run takes a
/// small fraction of it).
fn run(cases: u32, deadline: Duration) {
    let (done, finished) = mpsc::channel();
    std::thread::spawn(move || {
        for (robot, xml) in bundled() {
            let mut runner = TestRunner::new(Config {
                cases,
                failure_persistence: None,
                ..Config::default()
            });
            let edits = proptest::collection::vec(
                (any::<u8>(), any::<usize>(), any::<usize>(), any::<usize>()),
                1..4,
            );
            let result = runner.run(&(edits, 0u8..3), |(edits, root)| {
                let mut text = xml.clone();
                for (op, a, b, c) in edits {
                    mutate(&mut text, op, a, b, c);
                }
                let root =
                    [RootJoint::Fixed, RootJoint::FreeFlyer, RootJoint::Planar][root as usize];
                check(robot, &text, root)
            });
            if let Err(e) = result {
                done.send(Err(format!("{robot}: {e}"))).unwrap();
                return;
            }
        }
        done.send(Ok(())).unwrap();
    });
    match finished.recv_timeout(deadline) {
        Ok(r) => r.unwrap(),
        Err(mpsc::RecvTimeoutError::Timeout) => {
            panic!("the loader hung: not done after {deadline:?}")
        }
        Err(mpsc::RecvTimeoutError::Disconnected) => panic!("the worker panicked"),
    }
}

#[test]
fn mutated_bundled_urdfs_load_or_are_refused() {
    // 3 robots × 3 400 = 10 200 cases (the issue asks for ≥ 10⁴ per run).
    run(3_400, Duration::from_secs(600));
}

#[test]
#[ignore = "long run: cargo test --release -p tact-framework --test urdf_fuzz -- --ignored"]
fn mutated_bundled_urdfs_load_or_are_refused_long() {
    run(100_000, Duration::from_secs(6 * 3600));
}

#[test]
fn the_mutations_reach_the_elements_and_attributes() {
    // Guards against a helper that finds nothing, which would make the property vacuous.
    for (robot, xml) in bundled() {
        let attrs = attribute_values(&xml);
        let elems = elements(&xml);
        assert!(
            attrs.len() > 500,
            "{robot}: {} attribute values",
            attrs.len()
        );
        assert!(
            elems
                .iter()
                .any(|&(s, _)| xml[s..].starts_with("<inertia ")),
            "{robot}"
        );
        assert!(
            elems.iter().any(|&(s, _)| xml[s..].starts_with("<joint ")),
            "{robot}"
        );
        // Deleting the first <limit> refuses the file, naming the joint.
        let mut text = xml.clone();
        let i = elems
            .iter()
            .position(|&(s, _)| xml[s..].starts_with("<limit "))
            .unwrap();
        mutate(&mut text, 3, i, 0, 0);
        let e = Model::from_urdf_str(&text, RootJoint::Fixed, "x.urdf").unwrap_err();
        assert!(e.to_string().contains("needs a <limit>"), "{robot}: {e}");
    }
}
