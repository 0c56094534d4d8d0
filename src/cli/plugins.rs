//! `tact plugins list`: every registered robot module, task, constraint, FSM state and
//! observer, with where it comes from (the crate that registered it, or the library path);
//! `--schema NAME` prints one type's configuration keys.

use anyhow::{bail, Context};
use clap::{Args, Subcommand};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use tact_framework::config::typed;
use tact_framework::plugin::{self, Kind, Registration};

/// `tact plugins …` subcommands.
#[derive(Debug, Subcommand)]
pub enum PluginsCommand {
    /// List every registered name per kind with its origin (crate, or library path).
    List(ListArgs),
}

/// Arguments of `tact plugins list`.
#[derive(Debug, Args)]
pub struct ListArgs {
    /// Load the plugin libraries a controller manifest lists (`[controller] plugins`) first.
    #[arg(long, value_name = "MANIFEST")]
    pub manifest: Option<PathBuf>,
    /// Load this plugin library first (repeatable).
    #[arg(long = "plugin", value_name = "PATH")]
    pub plugins: Vec<PathBuf>,
    /// Print the configuration keys of the registered type NAME (any kind) instead.
    #[arg(long, value_name = "NAME")]
    pub schema: Option<String>,
    /// With `--schema`: print the raw JSON schema.
    #[arg(long, requires = "schema", conflicts_with = "markdown")]
    pub json: bool,
    /// With `--schema`: print the keys as the README's Markdown table.
    #[arg(long, requires = "schema")]
    pub markdown: bool,
}

/// Runs a `tact plugins` subcommand.
pub fn run(cmd: PluginsCommand) -> anyhow::Result<()> {
    match cmd {
        PluginsCommand::List(args) => list(args),
    }
}

fn list(args: ListArgs) -> anyhow::Result<()> {
    let mut libraries = Vec::new();
    if let Some(m) = &args.manifest {
        libraries.extend(manifest_plugins(m)?);
    }
    libraries.extend(args.plugins.iter().cloned());
    for lib in &libraries {
        plugin::load_plugin(lib)?;
    }
    for dup in plugin::duplicates() {
        eprintln!("warning: {dup}");
    }
    match &args.schema {
        Some(name) => print!("{}", schema_text(name, &args)?),
        None => print!("{}", render(&plugin::registrations())),
    }
    Ok(())
}

/// `--schema NAME`: the keys of every registered type called `name`, in the asked form.
fn schema_text(name: &str, args: &ListArgs) -> anyhow::Result<String> {
    let all = plugin::registrations();
    let found: Vec<&Registration> = all.iter().filter(|r| r.name == name).collect();
    if found.is_empty() {
        let mut known: Vec<&str> = all.iter().map(|r| r.name).collect();
        known.sort_unstable();
        known.dedup();
        bail!(
            "unknown plugin type `{name}`{}",
            tact_framework::config::unknown_tail(name, &known)
        );
    }
    let mut out = String::new();
    for r in found {
        let Some(schema) = plugin::schema(r.kind, r.name)? else {
            if r.kind == Kind::Robot {
                bail!(
                    "{} `{}` (from {}) reads no table of its own: a `[[robots]]` entry names \
                     it with `module`, and the entry's keys are the manifest's",
                    r.kind,
                    r.name,
                    r.origin
                );
            }
            bail!(
                "{} `{}` (from {}) has no typed configuration: its factory reads the table \
                 itself, so its keys cannot be listed",
                r.kind,
                r.name,
                r.origin
            );
        };
        let keys = typed::keys(&schema);
        if args.json {
            out.push_str(&serde_json::to_string_pretty(&schema)?);
            out.push('\n');
        } else if args.markdown {
            out.push_str(&typed::markdown_table(&keys));
        } else {
            let _ = writeln!(out, "{} `{}` (from {})", r.kind, r.name, r.origin);
            out.push_str(&key_table(&keys));
        }
    }
    Ok(out)
}

/// The keys as aligned plain-text columns: key, type, default, range and unit, description.
fn key_table(keys: &[typed::KeyDoc]) -> String {
    if keys.is_empty() {
        return "  (no keys)\n".into();
    }
    let rows: Vec<[String; 5]> = keys
        .iter()
        .map(|k| {
            let default = match (&k.default, k.required) {
                (Some(d), _) => d.clone(),
                (None, true) => "required".into(),
                (None, false) => "-".into(),
            };
            let range = [k.range.as_str(), k.unit.as_str()]
                .iter()
                .filter(|s| !s.is_empty())
                .copied()
                .collect::<Vec<_>>()
                .join(" ");
            [k.key.clone(), k.ty.clone(), default, range, k.doc.clone()]
        })
        .collect();
    let header = ["key", "type", "default", "range", "description"].map(String::from);
    let mut width = [0usize; 4];
    for row in std::iter::once(&header).chain(&rows) {
        for (w, cell) in width.iter_mut().zip(row) {
            *w = (*w).max(cell.chars().count());
        }
    }
    let mut out = String::new();
    for row in std::iter::once(&header).chain(&rows) {
        let mut line = String::from(" ");
        for (w, cell) in width.iter().zip(row) {
            let pad = w - cell.chars().count();
            let _ = write!(line, " {cell}{} ", " ".repeat(pad));
        }
        line.push(' ');
        line.push_str(&row[4]);
        out.push_str(line.trim_end());
        out.push('\n');
    }
    out
}

/// The listing: one section per kind, names aligned, origins after them.
fn render(registrations: &[Registration]) -> String {
    let width = registrations
        .iter()
        .map(|r| r.name.len())
        .max()
        .unwrap_or(0);
    let mut out = String::new();
    for kind in Kind::ALL {
        // Writing to a String cannot fail.
        let _ = writeln!(out, "{}:", kind.plural());
        let mut any = false;
        for r in registrations.iter().filter(|r| r.kind == kind) {
            let _ = writeln!(out, "  {:<width$}  {}", r.name, r.origin);
            any = true;
        }
        if !any {
            out.push_str("  (none)\n");
        }
    }
    out
}

/// The `plugins` paths of a manifest (`[controller] plugins`, or a top-level `plugins`).
///
/// Only this key is read, so that `plugins list` works on manifests of any shape. A
/// relative path is taken from the manifest's directory when it exists there, else from
/// the current directory (manifests in `examples/` name libraries from the repository root).
pub fn manifest_plugins(manifest: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let text = std::fs::read_to_string(manifest)
        .with_context(|| format!("cannot read manifest `{}`", manifest.display()))?;
    let table: toml::Table = toml::from_str(&text)
        .with_context(|| format!("manifest `{}` is not valid TOML", manifest.display()))?;
    let (key, value) = match table.get("controller").and_then(|c| c.get("plugins")) {
        Some(v) => ("controller.plugins", Some(v)),
        None => ("plugins", table.get("plugins")),
    };
    let Some(value) = value else {
        return Ok(Vec::new());
    };
    let Some(items) = value.as_array() else {
        bail!(
            "manifest `{}`: key `{key}`: expected an array of library paths, found {}",
            manifest.display(),
            value.type_str()
        );
    };
    let dir = manifest.parent().unwrap_or(Path::new("."));
    items
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let Some(s) = v.as_str() else {
                bail!(
                    "manifest `{}`: key `{key}[{i}]`: expected a library path (string), found {}",
                    manifest.display(),
                    v.type_str()
                );
            };
            let p = PathBuf::from(s);
            let beside = dir.join(&p);
            Ok(if p.is_relative() && beside.exists() {
                beside
            } else {
                p
            })
        })
        .collect()
}
