//! The state factory: registered state types and config-defined (inheriting) states.
//!
//! Two kinds of names live here:
//! - *types*, registered with a constructor (`Pause`, `Meta`, a plugin's `NavigateToHuman`);
//! - *definitions*, e.g. from a manifest's `[states.GoToBed]` table: a `base` (a type or
//!   another definition) and a config deep-merged over the base's, chains of any depth.
//!
//! Definitions may refer to bases defined later (manifest tables have no order), so bases
//! are resolved on use; [`StateFactory::validate`] resolves everything up front and reports
//! every broken state at once (mc_rtc issue #397: broken bases were silently dropped).
//!
//! A factory can be *scoped* (a [`Meta`](super::Meta)'s local `states`): the child sees its
//! own definitions and everything in its ancestors. Names must be unique along the scope
//! chain, so a name means the same thing wherever it is resolved.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt;
use std::sync::Arc;

use thiserror::Error;
use toml::{Table, Value};

use super::{closest_name, merge_config, FsmContext, State, StateError};

/// A state constructor: builds a state from its resolved spec. The factory calls
/// `configure(&spec.config)` on the result, so constructors need not apply the config.
pub type StateConstructor<C> =
    Arc<dyn Fn(&StateSpec<C>) -> Result<Box<dyn State<C>>, StateError> + Send + Sync>;

/// Everything a constructor gets to build one state instance.
pub struct StateSpec<C> {
    /// The instance name: the definition's name, or the type name when used directly.
    pub name: String,
    /// The registered type at the root of the inheritance chain.
    pub type_name: String,
    /// The chain from `name` down to `type_name` (inclusive both ends).
    pub chain: Vec<String>,
    /// The merged config: the root-most definition first, `name`'s own keys last.
    pub config: Table,
    /// The factory scope the state was created from, for states that build sub-states.
    pub factory: Arc<StateFactory<C>>,
}

/// A name resolved through its inheritance chain, without building anything.
#[derive(Debug, Clone, PartialEq)]
pub struct ResolvedState {
    /// The resolved name.
    pub name: String,
    /// The registered type at the root of the chain.
    pub type_name: String,
    /// The chain from `name` down to `type_name`.
    pub chain: Vec<String>,
    /// The merged config of the chain.
    pub config: Table,
}

/// A problem with state types or definitions.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum FactoryError {
    /// A type or definition with this name already exists.
    #[error("state `{0}` is already registered or defined")]
    Duplicate(String),
    /// A name that is neither a registered type nor a definition.
    #[error("unknown state `{name}`{}{}; known states: {}", fmt_referrer(.referrer), fmt_hint(.closest), .known.join(", "))]
    Unknown {
        /// The missing name.
        name: String,
        /// The definition whose `base` it is, if any.
        referrer: Option<String>,
        /// The closest known name, when near enough to be a typo.
        closest: Option<String>,
        /// Every known name, sorted.
        known: Vec<String>,
    },
    /// A chain of `base`s that loops.
    #[error("state inheritance cycle: {}", .chain.join(" -> "))]
    Cycle {
        /// The chain, ending with the name that repeats.
        chain: Vec<String>,
    },
    /// A malformed definition.
    #[error("state `{name}`: {message}")]
    BadDefinition {
        /// The state being defined.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// Several of the above, one per line.
    #[error("{}", lines(.0))]
    Several(Vec<FactoryError>),
}

fn fmt_referrer(r: &Option<String>) -> String {
    r.as_ref()
        .map(|r| format!(" (base of `{r}`)"))
        .unwrap_or_default()
}

fn fmt_hint(closest: &Option<String>) -> String {
    closest
        .as_ref()
        .map(|c| format!("; did you mean `{c}`?"))
        .unwrap_or_default()
}

fn lines(errors: &[FactoryError]) -> String {
    let v: Vec<String> = errors.iter().map(ToString::to_string).collect();
    v.join("\n")
}

#[derive(Debug, Clone)]
struct Definition {
    base: String,
    config: Table,
}

enum Entry<'a, C> {
    Type(&'a StateConstructor<C>),
    Definition(&'a Definition),
}

/// Registry of state types and definitions; see the module docs.
pub struct StateFactory<C> {
    types: BTreeMap<String, StateConstructor<C>>,
    definitions: BTreeMap<String, Definition>,
    parent: Option<Arc<StateFactory<C>>>,
}

impl<C> fmt::Debug for StateFactory<C> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("StateFactory")
            .field("types", &self.types.keys().collect::<Vec<_>>())
            .field("definitions", &self.definitions)
            .field("scoped", &self.parent.is_some())
            .finish()
    }
}

impl<C> Default for StateFactory<C> {
    fn default() -> Self {
        Self {
            types: BTreeMap::new(),
            definitions: BTreeMap::new(),
            parent: None,
        }
    }
}

impl<C: FsmContext + 'static> StateFactory<C> {
    /// A factory with the built-in types `Pause`, `Parallel` and `Meta` registered.
    pub fn with_builtins() -> Self {
        let mut f = Self::new();
        f.register_builtins()
            .expect("built-in names cannot collide in a new factory");
        f
    }

    /// Registers `Pause`, `Parallel` and `Meta`.
    pub fn register_builtins(&mut self) -> Result<(), FactoryError> {
        self.register("Pause", |spec| {
            Ok(Box::new(super::Pause::new(&spec.name)) as Box<dyn State<C>>)
        })?;
        self.register("Parallel", |spec| {
            Ok(
                Box::new(super::Parallel::new(&spec.name, spec.factory.clone()))
                    as Box<dyn State<C>>,
            )
        })?;
        self.register("Meta", |spec| {
            Ok(Box::new(super::Meta::new(&spec.name, spec.factory.clone())) as Box<dyn State<C>>)
        })
    }
}

impl<C> StateFactory<C> {
    /// An empty factory.
    pub fn new() -> Self {
        Self::default()
    }

    /// Registers a state type under `type_name`.
    pub fn register<F>(&mut self, type_name: impl Into<String>, ctor: F) -> Result<(), FactoryError>
    where
        F: Fn(&StateSpec<C>) -> Result<Box<dyn State<C>>, StateError> + Send + Sync + 'static,
    {
        let name = type_name.into();
        self.check_new_name(&name)?;
        self.types.insert(name, Arc::new(ctor));
        Ok(())
    }

    /// Defines state `name` as `base` with `config` merged over the base's config. The
    /// base need not exist yet; see [`StateFactory::validate`].
    pub fn define(
        &mut self,
        name: impl Into<String>,
        base: impl Into<String>,
        config: Table,
    ) -> Result<(), FactoryError> {
        let name = name.into();
        let base = base.into();
        self.check_new_name(&name)?;
        if base.is_empty() {
            return Err(FactoryError::BadDefinition {
                name,
                message: "`base` is empty".into(),
            });
        }
        self.definitions.insert(name, Definition { base, config });
        Ok(())
    }

    /// Defines state `name` from a manifest table: its `base` key names the base, every
    /// other key is config.
    pub fn define_table(&mut self, name: &str, table: &Table) -> Result<(), FactoryError> {
        let bad = |message: &str| FactoryError::BadDefinition {
            name: name.to_string(),
            message: message.to_string(),
        };
        let base = match table.get("base") {
            Some(Value::String(b)) => b.clone(),
            Some(v) => {
                return Err(bad(&format!(
                    "`base` must be a string, got {}",
                    v.type_str()
                )))
            }
            None => return Err(bad("missing `base` (the state type or state it extends)")),
        };
        let mut config = table.clone();
        config.remove("base");
        self.define(name, base, config)
    }

    /// Defines every `name = { base = ..., ... }` entry of `states`, reporting all errors.
    pub fn define_all(&mut self, states: &Table) -> Result<(), FactoryError> {
        let mut errors = Vec::new();
        for (name, value) in states {
            let result = match value {
                Value::Table(t) => self.define_table(name, t),
                v => Err(FactoryError::BadDefinition {
                    name: name.clone(),
                    message: format!("expected a table, got {}", v.type_str()),
                }),
            };
            if let Err(e) = result {
                errors.push(e);
            }
        }
        collect(errors)
    }

    /// A child scope holding the definitions of `states` (see [`define_all`](Self::define_all))
    /// on top of this factory, validated.
    pub fn scoped(self: &Arc<Self>, states: &Table) -> Result<Arc<Self>, FactoryError> {
        let mut child = Self {
            types: BTreeMap::new(),
            definitions: BTreeMap::new(),
            parent: Some(self.clone()),
        };
        child.define_all(states)?;
        child.validate()?;
        Ok(Arc::new(child))
    }

    /// The names defined in this scope (not its ancestors'), sorted.
    pub fn definition_names(&self) -> impl Iterator<Item = &str> {
        self.definitions.keys().map(String::as_str)
    }

    /// The config of definition `name` as written (without `base`), and its base, when
    /// `name` is defined in this scope or an enclosing one.
    pub fn definition(&self, name: &str) -> Option<(&str, &Table)> {
        match self.lookup(name)? {
            Entry::Definition(d) => Some((d.base.as_str(), &d.config)),
            Entry::Type(_) => None,
        }
    }

    /// Whether `name` is a type or a definition in this scope or an enclosing one.
    pub fn contains(&self, name: &str) -> bool {
        self.lookup(name).is_some()
    }

    /// Whether `name` is a registered type (not a definition).
    pub fn is_type(&self, name: &str) -> bool {
        matches!(self.lookup(name), Some(Entry::Type(_)))
    }

    /// Every known name (types and definitions, all scopes), sorted.
    pub fn names(&self) -> Vec<String> {
        let mut set = BTreeSet::new();
        let mut scope = Some(self);
        while let Some(s) = scope {
            set.extend(s.types.keys().cloned());
            set.extend(s.definitions.keys().cloned());
            scope = s.parent.as_deref();
        }
        set.into_iter().collect()
    }

    /// Resolves `name` through its chain of bases, merging configs base-first.
    pub fn resolve(&self, name: &str) -> Result<ResolvedState, FactoryError> {
        let mut chain: Vec<String> = Vec::new();
        let mut configs: Vec<&Table> = Vec::new();
        let mut current = name;
        loop {
            if chain.iter().any(|c| c == current) {
                chain.push(current.to_string());
                return Err(FactoryError::Cycle { chain });
            }
            chain.push(current.to_string());
            match self.lookup(current) {
                Some(Entry::Type(_)) => break,
                Some(Entry::Definition(d)) => {
                    configs.push(&d.config);
                    current = &d.base;
                }
                None => {
                    let referrer = chain.len().checked_sub(2).map(|i| chain[i].clone());
                    return Err(self.unknown(current, referrer));
                }
            }
        }
        // Base first so that each derived definition overrides what it inherits.
        let mut config = Table::new();
        for c in configs.iter().rev() {
            merge_config(&mut config, c);
        }
        Ok(ResolvedState {
            name: name.to_string(),
            type_name: current.to_string(),
            chain,
            config,
        })
    }

    /// Resolves every definition of this scope, reporting every failure (a cycle once).
    pub fn validate(&self) -> Result<(), FactoryError> {
        let mut errors = Vec::new();
        let mut cycles: Vec<BTreeSet<String>> = Vec::new();
        for name in self.definitions.keys() {
            match self.resolve(name) {
                Ok(_) => {}
                Err(FactoryError::Cycle { chain }) => {
                    // Every member of a loop reports it; keep the first report only.
                    let start = chain
                        .iter()
                        .position(|c| Some(c) == chain.last())
                        .unwrap_or(0);
                    let members: BTreeSet<String> = chain[start..].iter().cloned().collect();
                    if !cycles.contains(&members) {
                        cycles.push(members);
                        errors.push(FactoryError::Cycle { chain });
                    }
                }
                Err(e) => errors.push(e),
            }
        }
        collect(errors)
    }

    /// The error for an unknown name: all known names and the closest one.
    pub fn unknown(&self, name: &str, referrer: Option<String>) -> FactoryError {
        let known = self.names();
        FactoryError::Unknown {
            name: name.to_string(),
            referrer,
            closest: closest_name(name, known.iter().map(String::as_str)),
            known,
        }
    }

    /// Builds and configures a fresh instance of state `name`; `extra` (e.g. an FSM's
    /// `configs` entry) is merged last.
    pub fn create(
        self: &Arc<Self>,
        name: &str,
        extra: Option<&Table>,
    ) -> Result<Box<dyn State<C>>, StateError> {
        let resolved = self.resolve(name).map_err(|e| StateError::new(name, e))?;
        let Some(Entry::Type(ctor)) = self.lookup(&resolved.type_name) else {
            // resolve() ends only on a registered type.
            return Err(StateError::new(
                name,
                self.unknown(&resolved.type_name, None),
            ));
        };
        let spec = StateSpec {
            name: resolved.name,
            type_name: resolved.type_name,
            chain: resolved.chain,
            config: resolved.config,
            factory: self.clone(),
        };
        let mut state = ctor(&spec)?;
        state.configure(&spec.config)?;
        if let Some(extra) = extra {
            state.configure(extra)?;
        }
        Ok(state)
    }

    fn lookup(&self, name: &str) -> Option<Entry<'_, C>> {
        if let Some(c) = self.types.get(name) {
            return Some(Entry::Type(c));
        }
        if let Some(d) = self.definitions.get(name) {
            return Some(Entry::Definition(d));
        }
        self.parent.as_deref().and_then(|p| p.lookup(name))
    }

    fn check_new_name(&self, name: &str) -> Result<(), FactoryError> {
        if name.is_empty() {
            return Err(FactoryError::BadDefinition {
                name: String::new(),
                message: "a state name cannot be empty".into(),
            });
        }
        if self.contains(name) {
            return Err(FactoryError::Duplicate(name.to_string()));
        }
        Ok(())
    }
}

fn collect(mut errors: Vec<FactoryError>) -> Result<(), FactoryError> {
    match errors.len() {
        0 => Ok(()),
        1 => Err(errors.remove(0)),
        _ => Err(FactoryError::Several(errors)),
    }
}
