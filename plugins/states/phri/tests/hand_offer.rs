//! The person's hand in `examples/phri_init.toml`: it comes to Pepper's right forearm
//! without touching anything else of Pepper, and MakeContactHand feels it only once it is
//! there (the detection is not the residual's drift); a bad `approach` is an error that
//! names it.

mod common;

use tact_framework::runner::{Session, SessionOptions};
use tact_sim::{ContactParty, SimContact, SIM_CONTACTS};

/// The example, its model paths made absolute (the copy is opened from elsewhere).
fn example() -> String {
    let root = common::repo_root();
    std::fs::read_to_string(root.join("examples/phri_init.toml"))
        .unwrap()
        .replace(
            "\"contact_observer/",
            &format!("\"{}/examples/contact_observer/", root.display()),
        )
}

/// Pepper's body touched by the person's right hand, if this contact is one.
fn pepper_body_under_hand(c: &SimContact) -> Option<String> {
    let is_hand = |p: &ContactParty| matches!(p, ContactParty::Robot { robot, body } if robot == "human" && body == "RHandLink");
    let pepper = |p: &ContactParty| match p {
        ContactParty::Robot { robot, body } if robot == "pepper" => Some(body.clone()),
        _ => None,
    };
    if is_hand(&c.first) {
        pepper(&c.second)
    } else if is_hand(&c.second) {
        pepper(&c.first)
    } else {
        None
    }
}

#[test]
fn the_hand_lands_on_the_forearm_and_is_felt_after_it_lands() {
    let mut run = common::Run::open_unlogged(&example(), 0);
    let mut touched: Vec<String> = Vec::new();
    let mut first_touch: Option<f64> = None;
    let mut detected_at: Option<f64> = None;
    let states = run.run(200.0, |s| {
        let ctl = &s.runner.controller;
        if let Ok(cs) = ctl.datastore.get::<Vec<SimContact>>(SIM_CONTACTS) {
            for c in cs.iter().filter(|c| c.force > 0.0) {
                if let Some(b) = pepper_body_under_hand(c) {
                    first_touch.get_or_insert(ctl.time);
                    if !touched.contains(&b) {
                        touched.push(b);
                    }
                }
            }
        }
        let detected = ctl
            .datastore
            .get::<bool>("phri.MakeContactHand.detected")
            .copied()
            .unwrap_or(false);
        if detected && detected_at.is_none() {
            detected_at = Some(ctl.time);
        }
    });
    eprintln!("hand touched {touched:?} from {first_touch:?}, detected at {detected_at:?}");
    assert_eq!(
        common::visit(&states, "MakeContactHand").output.as_deref(),
        Some("OK")
    );
    // Only the forearm's end: the wrist and the forearm link that carries it (the hand is
    // laid across the wrist). Pelvis, Tibia or the base would be the knock on the way.
    assert!(!touched.is_empty(), "the hand never reached Pepper");
    for b in &touched {
        assert!(
            ["r_wrist", "RForeArm"].contains(&b.as_str()),
            "the hand touched {b}"
        );
    }
    // Felt only after it has touched, and after the baseline (the end of the 3 s settle):
    // the hand first rests lightly on the forearm during the settle, then the closing
    // elbow takes more of its weight (2.2 s after the baseline, measured; 4 s fails a
    // detection that waits for Pepper to push much harder).
    let start = common::visit(&states, "MakeContactHand").start;
    let baseline = start + 3.0;
    let (t0, t1) = (first_touch.unwrap(), detected_at.expect("never detected"));
    assert!(
        t1 > t0 && t1 > baseline && t1 - baseline < 4.0,
        "touched at {t0:.2} s, baseline at {baseline:.2} s, felt at {t1:.2} s"
    );
}

#[test]
fn a_zero_approach_direction_is_an_error_naming_the_key() {
    let text = example().replace("approach = [0.0, 0.0, 1.0]", "approach = [0.0, 0.0, 0.0]");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.toml");
    std::fs::write(&path, text).unwrap();
    let err = match Session::open(&path, &SessionOptions::default()) {
        Ok(_) => panic!("a zero approach direction was accepted"),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("approach") && err.contains("zero"), "{err}");
}
