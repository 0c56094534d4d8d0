//! Loading plugin libraries, and the process-wide registry of what they registered.

use std::ffi::{c_char, CStr};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, MutexGuard};

use super::abi::{stamp_matches, ABI_STAMP};
use super::dynlib::Library;
use super::guard::OriginKind;
use super::hostlog::host_logger;
use super::libfile::check_library_file;
use super::registrar::{Entry, Registrar};
use super::{Kind, PluginError, Registration};

/// A plugin that was loaded (or registered in-process).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LoadedPlugin {
    /// The library's canonical path (or the label given to [`register_in_process`]).
    pub path: PathBuf,
    /// Its ABI stamp.
    pub stamp: String,
    /// What it registered.
    pub names: Vec<(Kind, &'static str)>,
}

/// Everything registered at run time; nothing is ever removed (the libraries stay loaded).
struct Runtime {
    plugins: Vec<LoadedPlugin>,
    /// Open libraries, kept so that they are visibly owned; never closed.
    libraries: Vec<Library>,
    entries: Vec<Entry>,
}

static RUNTIME: Mutex<Runtime> = Mutex::new(Runtime {
    plugins: Vec::new(),
    libraries: Vec::new(),
    entries: Vec::new(),
});

fn runtime() -> MutexGuard<'static, Runtime> {
    // A panic while holding the lock cannot leave it half-updated: `commit` only pushes.
    RUNTIME.lock().unwrap_or_else(|e| e.into_inner())
}

const ABI_SYMBOL: &CStr = c"tact_plugin_abi";
const REGISTER_SYMBOL: &CStr = c"tact_plugin_register";

/// Loads the plugin library at `path` and registers what it provides.
///
/// In order: check that the file is a complete shared library for this machine (a
/// truncated one would crash the loader); open the library; read its ABI stamp
/// (`tact_plugin_abi`) **before calling anything else** and refuse a mismatch; call
/// `tact_plugin_register` with a fresh [`Registrar`]; refuse the whole plugin if one of
/// its names is already registered; commit. Loading the same file twice returns the first load's record.
///
/// The library is never unloaded, even when refused: registrations point into it, and a
/// refused library may have run initialisers that registered thread-local destructors,
/// which `dlclose` would leave dangling.
pub fn load_plugin(path: impl AsRef<Path>) -> Result<LoadedPlugin, PluginError> {
    let given = path.as_ref();
    let path = given.canonicalize().map_err(|e| PluginError::NotFound {
        path: given.to_path_buf(),
        message: format!("{e}"),
    })?;
    if let Some(p) = already_loaded(&path) {
        return Ok(p);
    }
    // Before `dlopen`: a truncated library makes the loader die of SIGBUS (see `libfile`).
    check_library_file(&path).map_err(|message| PluginError::NotALibrary {
        path: path.clone(),
        message,
    })?;
    // SAFETY: opening runs the library's initialisers. Loading a plugin means trusting
    // it; for a tact plugin they are Rust statics of its own copy of the framework.
    let lib = unsafe { Library::open(&path) }.map_err(|message| PluginError::Open {
        path: path.clone(),
        message,
    })?;
    let not_a_plugin = |symbol: &'static CStr| PluginError::NotAPlugin {
        path: path.clone(),
        symbol: symbol.to_str().unwrap_or("?"),
    };
    let Some(abi) = lib.symbol(ABI_SYMBOL) else {
        keep(lib);
        return Err(not_a_plugin(ABI_SYMBOL));
    };
    // SAFETY: `tact_plugin_abi` is declared by `export_plugin!` with exactly this C
    // signature; a C-ABI function returning a pointer is callable whatever compiler built
    // it, which is why the stamp is read through it.
    let abi: unsafe extern "C" fn() -> *const c_char = unsafe { std::mem::transmute(abi) };
    // SAFETY: see above; the result is NULL or a NUL-terminated static string.
    let raw = unsafe { abi() };
    let stamp = if raw.is_null() {
        String::new()
    } else {
        // SAFETY: non-null, NUL-terminated, static in the (never unloaded) library.
        unsafe { CStr::from_ptr(raw) }
            .to_string_lossy()
            .into_owned()
    };
    if !stamp_matches(&stamp) {
        keep(lib);
        return Err(PluginError::AbiMismatch {
            path,
            plugin: if stamp.is_empty() {
                "no stamp".into()
            } else {
                stamp
            },
            host: ABI_STAMP,
        });
    }
    let Some(register) = lib.symbol(REGISTER_SYMBOL) else {
        keep(lib);
        return Err(not_a_plugin(REGISTER_SYMBOL));
    };
    // SAFETY: `export_plugin!` defines `tact_plugin_register` as `fn(&mut Registrar)`
    // (Rust ABI). Calling it is sound because the stamp matched: same compiler, same
    // framework version and source, hence the same `Registrar` layout and calling
    // convention.
    let register: fn(&mut Registrar) = unsafe { std::mem::transmute(register) };
    keep(lib);
    let origin: &'static str = Box::leak(path.display().to_string().into_boxed_str());
    let mut registrar = Registrar::new(origin, OriginKind::Library, host_logger());
    // Called without holding the registry lock: nothing the plugin does can deadlock it.
    register(&mut registrar);
    commit(path, stamp, registrar)
}

/// Registers `register`'s registrations as if they came from a plugin called `label`,
/// without a library: for applications that embed tact and build factories at run time,
/// and for tests. The same duplicate checks apply.
pub fn register_in_process(
    label: &str,
    register: fn(&mut Registrar),
) -> Result<LoadedPlugin, PluginError> {
    let path = PathBuf::from(label);
    if let Some(p) = already_loaded(&path) {
        return Ok(p);
    }
    let origin: &'static str = Box::leak(label.to_string().into_boxed_str());
    let mut registrar = Registrar::new(origin, OriginKind::InProcess, host_logger());
    // Without the lock: the function may well look up what is already registered.
    super::registrar::__run_registration(&mut registrar, register);
    commit(path, ABI_STAMP.to_string(), registrar)
}

fn already_loaded(path: &Path) -> Option<LoadedPlugin> {
    runtime().plugins.iter().find(|p| p.path == path).cloned()
}

/// Keeps a library open for the rest of the process.
fn keep(lib: Library) {
    runtime().libraries.push(lib);
}

/// Checks a registrar's names against everything registered, then commits it.
fn commit(path: PathBuf, stamp: String, registrar: Registrar) -> Result<LoadedPlugin, PluginError> {
    if let Some(message) = registrar.failure.clone() {
        return Err(PluginError::RegisterFailed { path, message });
    }
    let mut rt = runtime();
    // Loaded by another thread while this one was registering: keep the first.
    if let Some(p) = rt.plugins.iter().find(|p| p.path == path) {
        return Ok(p.clone());
    }
    let names = registrar.names();
    let mut taken: Vec<Registration> = static_and_builtin();
    taken.extend(runtime_registrations(&rt));
    for (i, &(kind, name)) in names.iter().enumerate() {
        let clash = taken
            .iter()
            .find(|r| r.kind == kind && r.name == name)
            .map(|r| r.origin.to_string())
            .or_else(|| {
                names[..i]
                    .contains(&(kind, name))
                    .then(|| registrar.origin().to_string())
            });
        if let Some(first) = clash {
            return Err(PluginError::Duplicate {
                kind,
                name: name.to_string(),
                first,
                second: registrar.origin().to_string(),
            });
        }
    }
    rt.entries.extend(registrar.entries);
    let loaded = LoadedPlugin { path, stamp, names };
    rt.plugins.push(loaded.clone());
    Ok(loaded)
}

/// Static and built-in registrations: `registrations()` would lock the runtime registry,
/// which the caller holds.
fn static_and_builtin() -> Vec<Registration> {
    super::static_registrations()
}

fn runtime_registrations(rt: &Runtime) -> Vec<Registration> {
    rt.entries.iter().map(super::registration_of).collect()
}

/// Every run-time registration.
pub(crate) fn registrations_runtime() -> Vec<Registration> {
    runtime_registrations(&runtime())
}

/// Every plugin loaded so far, in load order.
pub fn loaded_plugins() -> Vec<LoadedPlugin> {
    runtime().plugins.clone()
}

/// The run-time registration of `name` as a `kind`.
pub(crate) fn find(kind: Kind, name: &str) -> Option<Entry> {
    runtime()
        .entries
        .iter()
        .find(|e| e.kind() == kind && e.name == name)
        .cloned()
}

/// Every run-time registration of `kind`.
pub(crate) fn entries_of(kind: Kind) -> Vec<Entry> {
    runtime()
        .entries
        .iter()
        .filter(|e| e.kind() == kind)
        .cloned()
        .collect()
}
