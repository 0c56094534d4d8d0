//! The FSM core against a toy context: transitions, inheritance, built-in states, the
//! datastore, history and failure handling.

use std::sync::Arc;

use tact_framework::config::typed;
use tact_framework::datastore::{DataStore, DataStoreError};
use tact_framework::fsm::{
    pause_steps, FactoryError, Fsm, FsmConfig, FsmContext, FsmError, FsmStatus, Outcome, State,
    StateConfig, StateError, StateErrorKind, StateFactory, Transition,
};
use toml::Table;

/// The toy context: a period, a datastore, and a log of lifecycle calls tagged by step.
struct Toy {
    dt: f64,
    step: u64,
    store: DataStore,
    log: Vec<String>,
}

impl Toy {
    fn new(dt: f64) -> Self {
        Self {
            dt,
            step: 0,
            store: DataStore::new(),
            log: Vec::new(),
        }
    }

    fn logged(&self, entry: &str) -> bool {
        self.log.iter().any(|l| l == entry)
    }

    fn count(&self, prefix: &str) -> usize {
        self.log.iter().filter(|l| l.starts_with(prefix)).count()
    }
}

impl FsmContext for Toy {
    fn dt(&self) -> f64 {
        self.dt
    }
    fn datastore(&mut self) -> &mut DataStore {
        &mut self.store
    }
}

/// A scriptable test state's keys; any other key is accepted (stored so tests can inspect
/// the merged config).
#[derive(Default, serde::Deserialize)]
#[serde(crate = "tact_framework::config::typed::serde")]
struct ScriptConfig {
    /// Runs until done (default 1).
    #[serde(default)]
    steps: Option<i64>,
    /// The output (default "OK").
    #[serde(default)]
    output: Option<String>,
    /// Run index (from 1) that fails / panics.
    #[serde(default)]
    fail_at: Option<i64>,
    #[serde(default)]
    panic_at: Option<i64>,
    /// Fail in `start`.
    #[serde(default)]
    fail_start: bool,
}

/// A scriptable test state (keys: [`ScriptConfig`]).
struct Script {
    name: String,
    config: StateConfig,
    runs: i64,
}

impl Script {
    fn keys(&self) -> Result<ScriptConfig, StateError> {
        typed::from_table(&self.name, self.config.table())
            .map_err(|e| StateError::config(&self.name, e.key, e.message))
    }
}

impl State<Toy> for Script {
    fn name(&self) -> &str {
        &self.name
    }

    fn configure(&mut self, config: &Table) -> Result<(), StateError> {
        self.config.merge(config);
        Ok(())
    }

    fn start(&mut self, ctx: &mut Toy) -> Result<(), StateError> {
        ctx.log.push(format!("start:{}@{}", self.name, ctx.step));
        let table = self.config.table().clone();
        ctx.datastore()
            .insert(format!("config/{}", self.name), table);
        if self.keys()?.fail_start {
            return Err(StateError::failed(&self.name, "cannot start"));
        }
        Ok(())
    }

    fn run(&mut self, ctx: &mut Toy) -> Result<Option<String>, StateError> {
        self.runs += 1;
        ctx.log.push(format!("run:{}@{}", self.name, ctx.step));
        let k = self.keys()?;
        if k.fail_at == Some(self.runs) {
            return Err(StateError::failed(&self.name, "boom"));
        }
        if k.panic_at == Some(self.runs) {
            panic!("kaboom at run {}", self.runs);
        }
        let steps = k.steps.unwrap_or(1);
        let output = k.output.unwrap_or_else(|| "OK".into());
        Ok((self.runs >= steps).then_some(output))
    }

    fn teardown(&mut self, ctx: &mut Toy) {
        ctx.log.push(format!("teardown:{}@{}", self.name, ctx.step));
    }

    fn stop(&mut self, ctx: &mut Toy) {
        ctx.log.push(format!("stop:{}@{}", self.name, ctx.step));
    }
}

fn factory() -> StateFactory<Toy> {
    let mut f = StateFactory::with_builtins();
    f.register("Script", |spec| {
        Ok(Box::new(Script {
            name: spec.name.clone(),
            config: StateConfig::new(&spec.name),
            runs: 0,
        }) as Box<dyn State<Toy>>)
    })
    .unwrap();
    f
}

fn table(text: &str) -> Table {
    toml::from_str(text).unwrap()
}

/// A factory with the `[states]` of `manifest` defined and validated, and the FSM built
/// from the rest of `manifest`.
fn fsm(manifest: &str) -> Fsm<Toy> {
    let manifest = table(manifest);
    let mut f = factory();
    if let Some(toml::Value::Table(states)) = manifest.get("states") {
        f.define_all(states).unwrap();
    }
    f.validate().unwrap();
    Fsm::from_table(Arc::new(f), &manifest).unwrap()
}

/// Runs until the FSM is done or `max` steps have passed; the context's step mirrors the FSM's.
fn drive(fsm: &mut Fsm<Toy>, ctx: &mut Toy, max: u64) -> Result<FsmStatus, StateError> {
    let mut status = FsmStatus::Running;
    for _ in 0..max {
        ctx.step = fsm.steps();
        status = fsm.run(ctx)?;
        if matches!(status, FsmStatus::Done(_)) {
            break;
        }
    }
    Ok(status)
}

fn states_of(fsm: &Fsm<Toy>) -> Vec<&str> {
    fsm.history().iter().map(|h| h.state.as_str()).collect()
}

#[test]
fn transitions_follow_outputs_then_default() {
    let manifest = r#"
        init = "A"
        transitions = [
            ["A", "right", "B"],
            ["A", "DEFAULT", "C"],
            ["C", "OK", "B"],
        ]
        [states.A]
        base = "Script"
        output = "left"
        [states.B]
        base = "Script"
        [states.C]
        base = "Script"
    "#;
    let mut ctx = Toy::new(0.01);
    let mut m = fsm(manifest);
    // "left" has no row of its own, so A's DEFAULT row sends it to C.
    assert_eq!(
        drive(&mut m, &mut ctx, 20).unwrap(),
        FsmStatus::Done("OK".into())
    );
    assert_eq!(states_of(&m), ["A", "C", "B"]);

    // An output with its own row takes it rather than DEFAULT.
    let mut m = fsm(&manifest.replace("output = \"left\"", "output = \"right\""));
    let mut ctx = Toy::new(0.01);
    drive(&mut m, &mut ctx, 20).unwrap();
    assert_eq!(states_of(&m), ["A", "B"]);
}

#[test]
fn output_without_transition_ends_the_fsm_with_that_output() {
    let mut m = fsm(r#"
        transitions = [["A", "expected", "B"]]
        [states.A]
        base = "Script"
        output = "surprise"
        [states.B]
        base = "Script"
    "#);
    assert_eq!(m.init(), "A", "init defaults to the first row's `from`");
    let mut ctx = Toy::new(0.01);
    assert_eq!(
        drive(&mut m, &mut ctx, 20).unwrap(),
        FsmStatus::Done("surprise".into())
    );
    assert_eq!(m.output(), Some("surprise"));
    assert!(m.is_finished());
    assert_eq!(ctx.count("start:B"), 0);
    // Later calls keep reporting the result and run nothing.
    let before = ctx.log.len();
    assert_eq!(m.run(&mut ctx).unwrap(), FsmStatus::Done("surprise".into()));
    assert_eq!(ctx.log.len(), before);
}

#[test]
fn start_and_run_are_never_in_the_same_step() {
    let mut m = fsm(r#"
        transitions = [["A", "OK", "B"]]
        [states.A]
        base = "Script"
        steps = 2
        [states.B]
        base = "Script"
    "#);
    let mut ctx = Toy::new(0.01);
    drive(&mut m, &mut ctx, 20).unwrap();
    // Step 0 starts A; A runs at 1 and 2; at 2 it is done, torn down, and B starts in the
    // same step so the controller never has a step without a state; B runs at 3.
    assert_eq!(
        ctx.log,
        [
            "start:A@0",
            "run:A@1",
            "run:A@2",
            "teardown:A@2",
            "start:B@2",
            "run:B@3",
            "teardown:B@3"
        ]
    );
}

#[test]
fn history_records_states_steps_and_outputs() {
    let mut m = fsm(r#"
        transitions = [["A", "go", "B"], ["B", "OK", "A2"]]
        [states.A]
        base = "Script"
        steps = 3
        output = "go"
        [states.B]
        base = "Script"
        steps = 2
        [states.A2]
        base = "Script"
        output = "end"
    "#);
    let mut ctx = Toy::new(0.5);
    drive(&mut m, &mut ctx, 20).unwrap();
    let h = m.history();
    assert_eq!(h.len(), 3);
    let rows: Vec<(&str, u64, Option<u64>, Option<&str>)> = h
        .iter()
        .map(|e| (e.state.as_str(), e.start_step, e.end_step, e.output()))
        .collect();
    assert_eq!(
        rows,
        [
            ("A", 0, Some(3), Some("go")),
            ("B", 3, Some(5), Some("OK")),
            ("A2", 5, Some(6), Some("end")),
        ]
    );
    assert_eq!(m.steps(), 7);
    let summary = m.summary(ctx.dt);
    assert!(summary.contains("B  -> OK"), "{summary}");
    assert!(summary.contains("1.500 s"), "{summary}");
}

#[test]
fn step_by_step_waits_for_a_trigger_between_states() {
    let mut m = fsm(r#"
        step_by_step = true
        transitions = [["A", "OK", "B"]]
        [states.A]
        base = "Script"
        [states.B]
        base = "Script"
    "#);
    let mut ctx = Toy::new(0.01);
    assert!(!m.trigger(), "nothing to trigger before a state finished");
    assert_eq!(m.run(&mut ctx).unwrap(), FsmStatus::Running); // starts A
    assert_eq!(m.run(&mut ctx).unwrap(), FsmStatus::Waiting); // A done
    assert_eq!(m.pending_state(), Some("B"));
    assert_eq!(m.run(&mut ctx).unwrap(), FsmStatus::Waiting);
    assert_eq!(ctx.count("start:B"), 0);
    assert!(m.trigger());
    assert_eq!(m.run(&mut ctx).unwrap(), FsmStatus::Running); // starts B
    assert_eq!(m.current_state(), Some("B"));
    assert_eq!(m.run(&mut ctx).unwrap(), FsmStatus::Done("OK".into()));
    assert_eq!(m.history()[1].start_step, 3);
}

#[test]
fn inheritance_chain_deep_merges_tables_and_replaces_arrays() {
    let mut f = factory();
    // Defined leaf-first: bases may come later, as in an unordered manifest table.
    f.define_all(&table(
        r#"
        [Leaf]
        base = "Mid"
        output = "leaf"
        gains = { nested = { c = 3 } }

        [Mid]
        base = "Root"
        list = [9]
        gains = { k = 10, nested = { b = 20 } }

        [Root]
        base = "Script"
        output = "root"
        list = [1, 2, 3]
        gains = { k = 1, d = 2, nested = { a = 1, b = 2 } }
        "#,
    ))
    .unwrap();
    f.validate().unwrap();
    let r = f.resolve("Leaf").unwrap();
    assert_eq!(r.type_name, "Script");
    assert_eq!(r.chain, ["Leaf", "Mid", "Root", "Script"]);
    let expected = table(
        r#"
        output = "leaf"
        list = [9]
        gains = { k = 10, d = 2, nested = { a = 1, b = 20, c = 3 } }
        "#,
    );
    assert_eq!(r.config, expected);

    // The created state is configured with exactly that merged config.
    let f = Arc::new(f);
    let mut state = f.create("Leaf", None).unwrap();
    let mut ctx = Toy::new(0.01);
    state.start(&mut ctx).unwrap();
    assert_eq!(ctx.store.get::<Table>("config/Leaf").unwrap(), &expected);
    assert_eq!(state.run(&mut ctx).unwrap().as_deref(), Some("leaf"));
}

#[test]
fn configure_twice_merges_and_fsm_configs_come_last() {
    let f = Arc::new(factory());
    let mut state = f.create("Script", None).unwrap();
    state
        .configure(&table("a = { x = 1 }\narr = [1, 2]\nkeep = true"))
        .unwrap();
    state.configure(&table("a = { y = 2 }\narr = [3]")).unwrap();
    let mut ctx = Toy::new(0.01);
    state.start(&mut ctx).unwrap();
    assert_eq!(
        ctx.store.get::<Table>("config/Script").unwrap(),
        &table("a = { x = 1, y = 2 }\narr = [3]\nkeep = true")
    );

    // An FSM's `configs` entry is merged over the state's definition when it is created.
    let mut m = fsm(r#"
        init = "A"
        [configs.A]
        output = "from-configs"
        extra = { z = 1 }
        [states.A]
        base = "Script"
        output = "from-definition"
        extra = { w = 0 }
    "#);
    let mut ctx = Toy::new(0.01);
    assert_eq!(
        drive(&mut m, &mut ctx, 5).unwrap(),
        FsmStatus::Done("from-configs".into())
    );
    assert_eq!(
        ctx.store.get::<Table>("config/A").unwrap(),
        &table("output = \"from-configs\"\nextra = { w = 0, z = 1 }")
    );
}

#[test]
fn inheritance_cycles_are_reported_with_their_chain() {
    let mut f = factory();
    f.define_all(&table(
        r#"
        A = { base = "B" }
        B = { base = "C" }
        C = { base = "A" }
        Self = { base = "Self" }
        Fine = { base = "Script" }
        "#,
    ))
    .unwrap();
    let err = f.resolve("A").unwrap_err();
    assert_eq!(err.to_string(), "state inheritance cycle: A -> B -> C -> A");
    // validate() reports each loop once, plus the self-loop, and nothing for `Fine`.
    match f.validate().unwrap_err() {
        FactoryError::Several(errors) => {
            assert_eq!(errors.len(), 2, "{errors:?}");
            assert!(errors
                .iter()
                .all(|e| matches!(e, FactoryError::Cycle { .. })));
            assert!(errors
                .iter()
                .any(|e| e.to_string().ends_with("Self -> Self")));
        }
        other => panic!("expected several errors, got {other}"),
    }
    // Creating a state of a cyclic chain fails naming the state.
    let f = Arc::new(f);
    let err = f.create("B", None).err().unwrap();
    assert_eq!(err.state, "B");
    assert!(err.to_string().contains("B -> C -> A -> B"), "{err}");
}

#[test]
fn unknown_base_lists_known_names_and_the_closest() {
    let mut f = factory();
    f.define("MyPause", "Pase", table("duration = 1.0"))
        .unwrap();
    let err = f.validate().unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.starts_with("unknown state `Pase` (base of `MyPause`); did you mean `Pause`?"),
        "{msg}"
    );
    assert!(
        msg.ends_with("known states: Meta, MyPause, Parallel, Pause, Script"),
        "{msg}"
    );
    match err {
        FactoryError::Unknown { closest, .. } => assert_eq!(closest.as_deref(), Some("Pause")),
        other => panic!("{other}"),
    }
    // A name far from everything gets no suggestion, only the list.
    let err = f.resolve("Xylophone").unwrap_err().to_string();
    assert!(!err.contains("did you mean"), "{err}");

    // Duplicates are refused, and so is redefining a registered type.
    assert_eq!(
        f.define("Pause", "Script", Table::new()).unwrap_err(),
        FactoryError::Duplicate("Pause".into())
    );
    // An FSM naming an unknown state fails at construction, saying where.
    let err = Fsm::new(
        Arc::new(factory()),
        FsmConfig {
            transitions: vec![Transition::new("Script", "OK", "Scirpt2")],
            ..FsmConfig::default()
        },
    )
    .err()
    .unwrap();
    assert!(matches!(err, FsmError::State { .. }));
    let msg = err.to_string();
    assert!(
        msg.starts_with("transitions[0] (to): unknown state `Scirpt2`"),
        "{msg}"
    );
    assert!(msg.contains("did you mean `Script`?"), "{msg}");
}

#[test]
fn malformed_fsm_configs_are_rejected() {
    let f = Arc::new(factory());
    let err = Fsm::from_table(f.clone(), &table(r#"transitions = [["A", "OK"]]"#))
        .err()
        .unwrap();
    assert!(
        err.to_string()
            .starts_with("transitions[0]: expected [from, output, to]"),
        "{err}"
    );
    let err = Fsm::from_table(
        f.clone(),
        &table(r#"transitions = [["Script", "OK", "Pause"], ["Script", "OK", "Meta"]]"#),
    )
    .err()
    .unwrap();
    assert!(err.to_string().contains("repeats transitions[0]"), "{err}");
    let err = Fsm::from_table(f.clone(), &Table::new()).err().unwrap();
    assert_eq!(err, FsmError::NoInit);
    // `configs` may only name known states.
    let err = Fsm::from_table(f, &table("init = \"Pause\"\n[configs.P]\nduration = 1.0"))
        .err()
        .unwrap();
    assert!(
        err.to_string().starts_with("configs.P: unknown state `P`"),
        "{err}"
    );
    // A state's unknown config key is caught when the state is configured.
    let mut f = factory();
    f.define("P", "Pause", table("duraton = 1.0")).unwrap();
    let mut m = Fsm::from_table(Arc::new(f), &table("init = \"P\"")).unwrap();
    let err = m.run(&mut Toy::new(0.01)).unwrap_err();
    assert_eq!(err.state, "P");
    assert!(
        err.to_string().contains("did you mean `duration`?"),
        "{err}"
    );
}

#[test]
fn pause_lasts_ceil_duration_over_dt_steps() {
    // dt = 0.012 (Pepper's period) and 0.1 s: 0.1 / 0.012 = 8.33…, not an integer, so the
    // expected count is unambiguous: 8 steps (0.096 s) would end early, 9 (0.108 s) is
    // the first to reach the duration. An integer ratio would instead test the rounding
    // tolerance (0.036 / 0.012 = 3.0000000000000004 in floating point), checked below.
    let mut m = fsm(r#"
        init = "Wait"
        [states.Wait]
        base = "Pause"
        duration = 0.1
    "#);
    let mut ctx = Toy::new(0.012);
    assert_eq!(
        drive(&mut m, &mut ctx, 100).unwrap(),
        FsmStatus::Done("OK".into())
    );
    let h = &m.history()[0];
    assert_eq!(h.end_step.unwrap() - h.start_step, 9);

    assert_eq!(pause_steps(0.1, 0.012), 9);
    assert_eq!(pause_steps(0.036, 0.012), 3);
    assert_eq!(pause_steps(0.0, 0.012), 1, "a pause always runs once");
    assert_eq!(pause_steps(1.0, 0.012), 84, "1 / 0.012 = 83.33…");
}

#[test]
fn pause_rejects_bad_durations() {
    let mut f = factory();
    f.define("Neg", "Pause", table("duration = -1.0")).unwrap();
    f.define("NoDuration", "Pause", Table::new()).unwrap();
    let f = Arc::new(f);
    let err = f.create("Neg", None).err().unwrap();
    assert!(err.to_string().contains("`duration`"), "{err}");
    let mut state = f.create("NoDuration", None).unwrap();
    let err = state.start(&mut Toy::new(0.01)).unwrap_err();
    assert_eq!(
        err.to_string(),
        "state `NoDuration`: config key `duration`: missing (a finite number in [0, 1e6] s is required)"
    );
}

const PARALLEL: &str = r#"
    init = "Both"
    [states.Fast]
    base = "Script"
    steps = 2
    output = "fast"
    [states.Slow]
    base = "Script"
    steps = 5
    output = "slow"
    [states.Both]
    base = "Parallel"
    states = ["Slow", "Fast"]
"#;

#[test]
fn parallel_until_all_waits_for_every_state() {
    let mut m = fsm(PARALLEL);
    let mut ctx = Toy::new(0.01);
    assert_eq!(
        drive(&mut m, &mut ctx, 20).unwrap(),
        FsmStatus::Done("OK".into())
    );
    let h = &m.history()[0];
    assert_eq!((h.start_step, h.end_step), (0, Some(5)));
    // Both started together; a finished state is not run again; both torn down at the end.
    assert!(ctx.logged("start:Slow@0") && ctx.logged("start:Fast@0"));
    assert_eq!(ctx.count("run:Fast"), 2);
    assert_eq!(ctx.count("run:Slow"), 5);
    assert!(ctx.logged("teardown:Fast@5") && ctx.logged("teardown:Slow@5"));
    assert_eq!(ctx.count("stop:"), 0);
}

#[test]
fn parallel_until_any_ends_with_the_first_output_and_stops_the_rest() {
    let mut m = fsm(&format!("{PARALLEL}\nuntil = \"any\""));
    let mut ctx = Toy::new(0.01);
    assert_eq!(
        drive(&mut m, &mut ctx, 20).unwrap(),
        FsmStatus::Done("fast".into())
    );
    assert_eq!(m.history()[0].end_step, Some(2));
    assert!(ctx.logged("teardown:Fast@2"));
    assert!(ctx.logged("stop:Slow@2"), "{:?}", ctx.log);
    assert_eq!(ctx.count("teardown:Slow"), 0);
}

#[test]
fn parallel_config_errors_name_the_key() {
    let mut f = factory();
    f.define(
        "P",
        "Parallel",
        table("until = \"some\"\nstates = [\"Script\"]"),
    )
    .unwrap();
    let err = Arc::new(f).create("P", None).err().unwrap();
    // An unknown value of an enum lists the values it knows ("some" is close to neither,
    // so there is no hint).
    assert_eq!(
        err.to_string(),
        "state `P`: config key `until`: unknown value `some`; known: all, any"
    );
    // A key Parallel does not have, with the closest one.
    let mut f = factory();
    f.define(
        "P",
        "Parallel",
        table("states = [\"Script\"]\nuntill = \"any\""),
    )
    .unwrap();
    let err = Arc::new(f).create("P", None).err().unwrap();
    assert!(
        err.to_string()
            .starts_with("state `P`: config key `untill`: unknown key; did you mean `until`?"),
        "{err}"
    );
}

/// Where a state is defined, based on another and configured again by the FSM, the tables
/// it is configured with hold only its own keys: no `base`, and nothing of the enclosing
/// FSM (`init`, `transitions`, `configs`, `states` of a `Meta`).
#[test]
fn a_state_is_configured_with_its_own_keys_only() {
    let mut m = fsm(r#"
        init = "Outer"
        [states.Base]
        base = "Script"
        steps = 1
        [states.Child]
        base = "Base"
        output = "X"
        [states.Outer]
        base = "Meta"
        init = "Child"
        transitions = [["Child", "X", "Inner"]]
        [states.Outer.states.Inner]
        base = "Child"
        inner_key = 1
        [states.Outer.configs.Inner]
        from_configs = 2
    "#);
    let mut ctx = Toy::new(0.01);
    assert_eq!(
        drive(&mut m, &mut ctx, 20).unwrap(),
        FsmStatus::Done("X".into())
    );
    let keys = |ctx: &mut Toy, name: &str| -> Vec<String> {
        let t = ctx
            .datastore()
            .get::<Table>(&format!("config/{name}"))
            .unwrap();
        t.keys().cloned().collect()
    };
    // Sorted (a TOML table): the chain's keys merged, base-first.
    assert_eq!(keys(&mut ctx, "Child"), ["output", "steps"]);
    assert_eq!(
        keys(&mut ctx, "Inner"),
        ["from_configs", "inner_key", "output", "steps"]
    );
}

#[test]
fn meta_keys_are_typed_and_step_by_step_is_refused() {
    // A nested FSM cannot be triggered: `step_by_step` is not one of a Meta's keys.
    let mut f = factory();
    f.define("M", "Meta", table("init = \"Script\"\nstep_by_step = true"))
        .unwrap();
    let err = Arc::new(f).create("M", None).err().unwrap();
    assert!(
        err.to_string()
            .starts_with("state `M`: config key `step_by_step`: unknown key"),
        "{err}"
    );
    // A bad row of a nested transition table is named by its index.
    let mut f = factory();
    f.define(
        "M",
        "Meta",
        table("transitions = [[\"Script\", \"OK\", \"Pause\"], [\"Script\", 1, \"Pause\"]]"),
    )
    .unwrap();
    let err = Arc::new(f).create("M", None).err().unwrap();
    assert_eq!(
        err.to_string(),
        "state `M`: config key `transitions[1]`: expected [from, output, to] (three strings), \
         got [\"Script\", 1, \"Pause\"]"
    );
}

#[test]
fn meta_inside_meta_runs_nested_fsms_without_lag() {
    let mut m = fsm(r#"
        init = "Outer"
        [states.Outer]
        base = "Meta"
        init = "Inner"
        transitions = [["Inner", "deep", "Last"]]

        [states.Outer.states.Last]
        base = "Script"
        output = "final"

        [states.Outer.states.Inner]
        base = "Meta"
        transitions = [["X", "OK", "Y"]]
        states.X = { base = "Script" }
        states.Y = { base = "Script", output = "deep" }
    "#);
    let mut ctx = Toy::new(0.01);
    assert_eq!(
        drive(&mut m, &mut ctx, 20).unwrap(),
        FsmStatus::Done("final".into())
    );
    // Outer starts Inner which starts X, all in step 0; each nested state first runs one
    // step after its start, as at the top level (mc_rtc PR #257's lag does not happen).
    assert_eq!(
        ctx.log,
        [
            "start:X@0",
            "run:X@1",
            "teardown:X@1",
            "start:Y@1",
            "run:Y@2",
            "teardown:Y@2",
            "start:Last@2",
            "run:Last@3",
            "teardown:Last@3"
        ]
    );
    assert_eq!(states_of(&m), ["Outer"]);
    assert_eq!(m.history()[0].end_step, Some(3));
    // Local states stay local.
    assert!(!m.factory().contains("X") && !m.factory().contains("Last"));
}

#[test]
fn a_state_error_stops_the_fsm_and_names_the_state() {
    let mut m = fsm(r#"
        transitions = [["Good", "OK", "Bad"]]
        [states.Good]
        base = "Script"
        [states.Bad]
        base = "Script"
        steps = 10
        fail_at = 2
    "#);
    let mut ctx = Toy::new(0.01);
    let err = drive(&mut m, &mut ctx, 20).unwrap_err();
    assert_eq!(err.state, "Bad");
    assert_eq!(err.to_string(), "state `Bad`: boom");
    // The failing state got `stop` to undo what it did; the FSM stays failed.
    assert!(ctx.logged("stop:Bad@3"), "{:?}", ctx.log);
    assert_eq!(m.run(&mut ctx).unwrap_err().to_string(), err.to_string());
    assert!(m.is_finished());
    let last = m.history().last().unwrap();
    assert_eq!(last.end_step, Some(3));
    assert_eq!(last.outcome, Outcome::Failed("state `Bad`: boom".into()));

    // A failing start is reported the same way.
    let mut m = fsm("init = \"S\"\n[states.S]\nbase = \"Script\"\nfail_start = true");
    let err = m.run(&mut Toy::new(0.01)).unwrap_err();
    assert_eq!(err.to_string(), "state `S`: cannot start");

    // Nested states are named by their path.
    let mut m = fsm(r#"
        init = "Outer"
        [states.Outer]
        base = "Meta"
        init = "Bad"
        states.Bad = { base = "Script", fail_at = 1 }
    "#);
    let err = drive(&mut m, &mut Toy::new(0.01), 20).unwrap_err();
    assert_eq!(err.state, "Outer/Bad");
    assert!(matches!(err.kind, StateErrorKind::Failed(_)));
}

#[test]
fn a_panicking_state_becomes_an_error_naming_it() {
    let mut m = fsm(r#"
        transitions = [["Ok", "OK", "Boom"]]
        [states.Ok]
        base = "Script"
        [states.Boom]
        base = "Script"
        steps = 5
        panic_at = 2
    "#);
    let mut ctx = Toy::new(0.01);
    let err = drive(&mut m, &mut ctx, 20).unwrap_err();
    assert!(err.is_panic());
    assert_eq!(err.state, "Boom");
    assert_eq!(err.to_string(), "state `Boom`: panicked: kaboom at run 2");
    // After a panic the state is not called again (not even `stop`), and the FSM stays failed.
    assert_eq!(ctx.count("stop:Boom"), 0);
    assert!(m.run(&mut ctx).unwrap_err().is_panic());
    assert_eq!(ctx.count("run:Boom"), 2);

    // A panic inside a Parallel names the sub-state; its siblings are stopped.
    let mut m = fsm(r#"
        init = "P"
        [states.P]
        base = "Parallel"
        states = ["Calm", "Boom"]
        [states.Calm]
        base = "Script"
        steps = 10
        [states.Boom]
        base = "Script"
        panic_at = 1
    "#);
    let mut ctx = Toy::new(0.01);
    let err = drive(&mut m, &mut ctx, 20).unwrap_err();
    assert_eq!(err.state, "P/Boom");
    assert!(err.is_panic());
    assert!(ctx.logged("stop:Calm@1"), "{:?}", ctx.log);
    assert_eq!(ctx.count("stop:Boom"), 0);
}

#[test]
fn interrupt_stops_the_active_state() {
    let mut m = fsm("init = \"Long\"\n[states.Long]\nbase = \"Script\"\nsteps = 100");
    let mut ctx = Toy::new(0.01);
    drive(&mut m, &mut ctx, 3).unwrap();
    m.interrupt(&mut ctx).unwrap();
    assert_eq!(ctx.count("stop:Long"), 1);
    assert_eq!(ctx.count("teardown:Long"), 0);
    assert_eq!(m.run(&mut ctx).unwrap(), FsmStatus::Interrupted);
    assert_eq!(m.history()[0].outcome, Outcome::Interrupted);
}

#[test]
fn datastore_typed_access_and_messages() {
    let mut ds = DataStore::new();
    assert!(!ds.insert("contact/residual", 0.5_f64));
    ds.insert("human/torques", vec![1.0_f64, 2.0]);
    assert_eq!(*ds.get::<f64>("contact/residual").unwrap(), 0.5);
    *ds.get_mut::<f64>("contact/residual").unwrap() += 1.0;
    assert_eq!(*ds.get::<f64>("contact/residual").unwrap(), 1.5);
    assert!(ds.contains("human/torques"));
    assert!(ds.contains_type::<Vec<f64>>("human/torques"));
    assert_eq!(ds.names(), ["contact/residual", "human/torques"]);
    assert_eq!(ds.type_name_of("contact/residual"), Some("f64"));

    let err = ds.get::<i32>("contact/residual").unwrap_err();
    assert_eq!(
        err,
        DataStoreError::TypeMismatch {
            name: "contact/residual".into(),
            stored: "f64",
            requested: "i32",
        }
    );
    assert_eq!(
        err.to_string(),
        "datastore: entry `contact/residual` holds a `f64`, not the requested `i32`"
    );
    let err = ds.get::<f64>("contact/residual2").unwrap_err();
    assert_eq!(
        err.to_string(),
        "datastore: no entry `contact/residual2`; did you mean `contact/residual`?"
    );
    assert!(matches!(
        ds.get_mut::<f64>("nothing"),
        Err(DataStoreError::Missing { closest: None, .. })
    ));

    // A mismatched take leaves the entry; a matching one removes it.
    assert!(ds.take::<String>("human/torques").is_err());
    assert_eq!(ds.take::<Vec<f64>>("human/torques").unwrap(), [1.0, 2.0]);
    assert!(!ds.contains("human/torques"));
    // Replacing with another type is allowed.
    assert!(ds.insert("contact/residual", "now a str"));
    assert_eq!(*ds.get::<&str>("contact/residual").unwrap(), "now a str");
    assert!(ds.remove("contact/residual") && !ds.remove("contact/residual"));
    assert!(ds.is_empty());

    // Callable entries.
    ds.insert_fn("gain", |x: f64| 2.0 * x);
    assert_eq!(ds.call::<f64, f64>("gain", 3.0).unwrap(), 6.0);
    assert!(matches!(
        ds.call::<i32, f64>("gain", 3),
        Err(DataStoreError::TypeMismatch { .. })
    ));

    // States reach it through the context; a datastore error converts into a state error.
    let e = StateError::new("Reader", ds.get::<f64>("missing").unwrap_err());
    assert_eq!(
        e.to_string(),
        "state `Reader`: datastore: no entry `missing`"
    );
}

#[test]
fn fsm_and_states_are_send() {
    fn is_send<T: Send>() {}
    is_send::<Fsm<Toy>>();
    is_send::<DataStore>();
    fn is_sync<T: Sync>() {}
    is_sync::<StateFactory<Toy>>();
}
