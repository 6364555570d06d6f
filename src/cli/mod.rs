//! The command-line front end (feature `cli`): clap only, one file per command; each parses
//! its flags, calls the library, prints what it returns (the reports render themselves) and
//! maps its errors to an exit code through their class ([`exit`]), in one place.
//!
//! [`main`] is the whole program; the `smfel` binary is three lines around it.

use std::process::ExitCode;

use clap::{CommandFactory, FromArgMatches, Parser, Subcommand};

mod bench;
mod check;
mod common;
mod compare;
mod config;
pub mod exit;
#[cfg(feature = "render")]
mod render;
mod run;
mod shell;
mod sweep;

const DEFAULT_MODEL: &str = "models/two_link.xml";

/// Sliding-mode feedback-error-learning neurocontrol of robot arms, MuJoCo in the loop.
#[derive(Debug, Parser)]
#[command(name = "smfel", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Run the paper's experiment (the default when no command is given).
    Run(run::RunArgs),
    /// Cross-check the analytic dynamics against the MuJoCo engine.
    Check(check::CheckArgs),
    /// Run the experiment once per value of a config key (or per point of a grid of keys), in
    /// parallel.
    Sweep(Box<sweep::SweepArgs>),
    /// Print the resolved configuration of a model as TOML.
    Config(config::PrintConfigArgs),
    /// Run controllers × scenarios × seeds (default: every controller under every scenario
    /// kind, seeds 1..3) in parallel and write compare.csv, its summary and figures.
    Compare(compare::CompareArgs),
    /// Time the engine, the loop, the logs and the controller side by side, per model.
    Bench(bench::BenchArgs),
    /// Draw a finished run with MuJoCo's renderer: video.mp4 (H.264), or PNG frames.
    #[cfg(feature = "render")]
    Render(render::RenderArgs),
    /// Print the completion script of a shell (bash, zsh, fish, elvish, powershell).
    Completions(shell::CompletionsArgs),
    /// Write the man pages (smfel.1, smfel-COMMAND.1) into a folder.
    Man(shell::ManArgs),
}

/// The command line's definition, its version line naming the MuJoCo library it runs on.
fn command() -> clap::Command {
    let v = crate::mujoco::version();
    Cli::command().version(format!(
        "{} (MuJoCo {})",
        env!("CARGO_PKG_VERSION"),
        crate::mujoco::version_text(v)
    ))
}

/// The whole command line: parses `std::env::args`, runs the command, prints its report and
/// returns its exit code ([`exit`]). The `smfel` binary is this function; a crate that wants
/// the same front end calls it from its own `main`.
pub fn main() -> ExitCode {
    std::panic::set_hook(Box::new(|info| {
        let payload = info.payload();
        let msg = payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_default();
        let at = info
            .location()
            .map(|l| format!(" at {}:{}", l.file(), l.line()))
            .unwrap_or_default();
        common::error(format!(
            "internal error (a bug in smfel, please report it): {}{at}",
            msg.replace('\n', "; ")
        ));
    }));
    let parsed = command()
        .try_get_matches()
        .and_then(|m| Cli::from_arg_matches(&m).map(|cli| (cli, m)));
    let cli = match parsed {
        Ok((mut cli, matches)) => {
            if let (Some(Command::Sweep(args)), Some(sub)) =
                (&mut cli.command, matches.subcommand_matches("sweep"))
            {
                args.value_groups = sub
                    .get_occurrences::<String>("values")
                    .map(|groups| groups.map(|g| g.cloned().collect()).collect())
                    .unwrap_or_default();
            }
            cli
        }
        Err(e) => {
            // Help and version go to stdout, usage errors to stderr; either may be closed.
            let _ = e.print();
            return ExitCode::from(u8::try_from(e.exit_code()).unwrap_or(exit::INPUT));
        }
    };
    let code = match cli.command {
        None => run::run(run::RunArgs {
            common: common::ExperimentArgs {
                model: DEFAULT_MODEL.into(),
                ..common::ExperimentArgs::default()
            },
            out: "out".into(),
            ..run::RunArgs::default()
        }),
        Some(Command::Run(args)) => run::run(args),
        Some(Command::Check(args)) => check::check(&args),
        Some(Command::Sweep(args)) => sweep::sweep(*args),
        Some(Command::Config(args)) => config::print_config(&args),
        Some(Command::Compare(args)) => compare::compare(args),
        Some(Command::Bench(args)) => bench::bench(args),
        #[cfg(feature = "render")]
        Some(Command::Render(args)) => render::render(args),
        Some(Command::Completions(args)) => shell::completions(&args, command()),
        Some(Command::Man(args)) => shell::man(&args, command()),
    };
    ExitCode::from(code)
}
