//! Built-in generic states: [`Pause`], [`Parallel`] and [`Meta`].

mod meta;
mod parallel;
mod pause;

pub use meta::Meta;
pub use parallel::{Parallel, Until};
pub use pause::{pause_steps, Pause, PauseConfig};

/// The configuration schema of built-in state `name`, if it has a typed one.
pub fn builtin_schema(name: &str) -> Option<schemars::Schema> {
    match name {
        "Pause" => Some(crate::config::typed::schema_for::<PauseConfig>()),
        _ => None,
    }
}
