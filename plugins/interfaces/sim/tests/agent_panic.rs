//! A simulation agent that panics in its step: the simulator's `write` returns an error
//! naming the agent type and the plugin that registered it instead of unwinding (across a
//! library boundary that would abort the process), the agent is never called again, and a
//! whole run ends in a safe stop with that message.

use std::any::Any;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use tact_framework::agent::{AgentError, AgentStep, SimAgent};
use tact_framework::controller::Controller;
use tact_framework::interface::Interface;
use tact_framework::model::{Model, RootJoint};
use tact_framework::plugin::{self, Registrar};
use tact_framework::robot::Robot;
use tact_sim::Simulation;

/// A 1 kg carriage on a prismatic joint: the smallest plant an agent can run beside.
const SLIDER: &str = r#"<robot name="slider"><link name="rail"/>
<link name="carriage"><inertial><mass value="1.0"/>
<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
<joint name="x" type="prismatic"><parent link="rail"/><child link="carriage"/>
<axis xyz="1 0 0"/><limit lower="-1" upper="1" effort="10" velocity="1"/></joint></robot>"#;

/// Physics steps the agent was asked to take, across every test of this file.
static STEPS: AtomicUsize = AtomicUsize::new(0);

/// `test_faulty`: panics in its third physics step.
struct Faulty {
    steps: usize,
}

impl SimAgent for Faulty {
    fn type_name(&self) -> &'static str {
        "test_faulty"
    }
    fn driven_robot(&self) -> Option<usize> {
        None
    }
    fn step(&mut self, _step: &mut AgentStep<'_>) -> Result<(), AgentError> {
        STEPS.fetch_add(1, Ordering::SeqCst);
        self.steps += 1;
        if self.steps == 3 {
            panic!("the faulty agent's index is out of range");
        }
        Ok(())
    }
    fn as_any(&self) -> &dyn Any {
        self
    }
    fn as_any_mut(&mut self) -> &mut dyn Any {
        self
    }
}

fn register(r: &mut Registrar) {
    r.agent_fn("test_faulty", |_, _| Ok(Box::new(Faulty { steps: 0 })));
}

#[test]
fn a_panicking_agent_fails_the_write_with_its_name_and_is_not_called_again() {
    plugin::register_in_process("tests/agent_panic.rs", register).unwrap();
    let m = Model::from_urdf_str(SLIDER, RootJoint::Fixed, "slider").unwrap();
    let mut ctl = Controller::new(0.01);
    ctl.add_robot(Robot::from_model("slider", Arc::new(m)));
    // 10 physics steps of 1 ms per 10 ms control period: the panic (third step) is inside
    // the first period.
    let table: toml::Table =
        toml::from_str("physics_dt = 0.001\n[[agents]]\ntype = \"test_faulty\"\n").unwrap();
    let mut s = Simulation::from_config(&table, &ctl, 0).unwrap();
    s.start(&mut ctl).unwrap();
    let e = s.write(&mut ctl).unwrap_err().to_string();
    for part in [
        "test_faulty",
        "in-process plugin `tests/agent_panic.rs`",
        "panicked in `step`",
        "the faulty agent's index is out of range",
    ] {
        assert!(e.contains(part), "`{part}` missing from: {e}");
    }
    assert_eq!(STEPS.load(Ordering::SeqCst), 3, "stopped at the panic");
    // Poisoned: the next period is refused without calling the agent.
    let e = s.write(&mut ctl).unwrap_err().to_string();
    assert!(e.contains("not called again after it panicked"), "{e}");
    assert_eq!(
        STEPS.load(Ordering::SeqCst),
        3,
        "the agent was called again"
    );
}
