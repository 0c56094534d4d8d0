//! The QP-failure path of `examples/phri_init.toml`: a QP that becomes infeasible in the
//! middle of the navigation ends the run with a safe stop — the robot holds its last
//! configuration with zero velocity, the command sent is finite and inside the limits, the
//! summary names the failure and the state it happened in, and the failed problem is dumped
//! next to the log for `tact qp replay`.

mod common;

use tact_framework::config::typed::{self, bounds, Num};
use tact_framework::config::ConfigError;
use tact_framework::interface::joint_targets;
use tact_framework::qp::constraint::{Constraint, ConstraintRows};
use tact_framework::qp::task::{QpContext, UpdateError};
use tact_framework::runner::Ending;

/// Fault injection: from time `at` on, adds the row 0 · x = 1, which no solver can meet.
struct InfeasibleAfter {
    name: String,
    at: f64,
}

impl Constraint for InfeasibleAfter {
    fn name(&self) -> &str {
        &self.name
    }
    fn type_name(&self) -> &'static str {
        "test_infeasible_after"
    }
    fn update(&mut self, ctx: &QpContext, rows: &mut ConstraintRows) -> Result<(), UpdateError> {
        if ctx.time >= self.at {
            rows.equality(1.0);
        }
        Ok(())
    }
}

/// The fault's table: `at`, the time from which the QP is infeasible.
#[derive(serde::Deserialize)]
#[serde(deny_unknown_fields)]
struct InfeasibleAfterConfig {
    at: Num<bounds::Duration>,
}

fn infeasible_after(name: &str, table: &toml::Table) -> Result<Box<dyn Constraint>, ConfigError> {
    let c: InfeasibleAfterConfig = typed::from_table(&format!("constraint '{name}'"), table)?;
    Ok(Box::new(InfeasibleAfter {
        name: name.into(),
        at: *c.at,
    }))
}

/// This test binary's static registration, as a linked crate makes it.
fn register(r: &mut tact_framework::plugin::Registrar) {
    r.constraint_fn("test_infeasible_after", infeasible_after);
}

tact_framework::register_plugin!(register);

/// The fault time (s): StandStraight takes ~2 s, the navigation runs from there to ~20 s.
const FAULT_AT: f64 = 8.0;

#[test]
fn an_infeasible_qp_during_navigation_is_a_safe_stop() {
    let root = common::repo_root();
    let text = std::fs::read_to_string(root.join("examples/phri_init.toml"))
        .unwrap()
        .replace(
            "\"contact_observer/",
            &format!("\"{}/examples/contact_observer/", root.display()),
        );
    let text = format!(
        "{text}\n[[constraints]]\nname = \"fault\"\ntype = \"test_infeasible_after\"\nat = {FAULT_AT}\n"
    );
    let mut run = common::Run::open(&text, 1);
    let mut moving_before = 0.0f64;
    let states = run.run(60.0, |s| {
        let ctl = &s.runner.controller;
        if ctl.time < FAULT_AT {
            let r = ctl.robot("pepper").unwrap();
            moving_before = moving_before.max(r.v[0].hypot(r.v[1]));
        }
    });
    let runner = &mut run.session.runner;
    let ending = runner.ending().cloned();
    let summary = runner.summary();
    // The failure ended the run, at the first step at or after the fault, in navigation.
    match &ending {
        Some(Ending::SafeStop(m)) => assert!(m.to_lowercase().contains("infeasible"), "{m}"),
        other => panic!("expected a safe stop, got {other:?}"),
    }
    // The first step whose time is ≥ the fault time (8.004 s, a multiple of 12 ms) fails; the
    // failure is stamped with the controller's clock, one period later at most.
    let (t_fail, _) = summary.qp_failures[0];
    assert!(
        (FAULT_AT..=FAULT_AT + 2.0 * 0.012 + 1e-9).contains(&t_fail),
        "failure at {t_fail}"
    );
    let last = states.last().unwrap();
    assert_eq!(last.name, "NavigateToHuman", "{states:?}");
    // The base was driving when the fault hit (so the hold is a real stop), and now every
    // velocity of the command is zero; the joint targets sent are finite and in limits.
    assert!(moving_before > 0.02, "base speed before: {moving_before}");
    let pepper = runner.controller.robot("pepper").unwrap();
    assert!(
        pepper.v.iter().all(|&v| v == 0.0),
        "held velocity {}",
        pepper.v
    );
    let targets = joint_targets(pepper).expect("a held command is a valid command");
    assert!(targets.iter().all(|t| t.is_finite()));
    // The failed problem is kept for `tact qp replay`.
    assert!(run.dir.path().join("log/qp_failure.json").exists());
}
