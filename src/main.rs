//! The `tact` command-line tool.
//!
//! `main` only parses the command line and dispatches; each subcommand lives in its own
//! module under `src/cli/`.

// Rustc does not link a crate that no code names, and its `inventory` registrations would
// then vanish: naming the bundled robot plugins here keeps them registered.
use tact_contact_observer as _;
use tact_human as _;
use tact_nao as _;
use tact_pepper as _;
use tact_pepper_tasks as _;
use tact_phri as _;

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
