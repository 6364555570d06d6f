//! `smfel completions SHELL` and `smfel man DIR`: shell completions and man pages generated from
//! the command line's own definition (clap_complete, clap_mangen), so they never disagree with
//! `--help`.

use std::path::PathBuf;

use clap::{Args, Command};
use clap_complete::Shell;

use super::common::{after_print, error, print_out};
use super::exit;

#[derive(Debug, Args)]
pub(super) struct CompletionsArgs {
    /// The shell: bash, zsh, fish, elvish or powershell.
    shell: Shell,
}

#[derive(Debug, Args)]
pub(super) struct ManArgs {
    /// The folder to write `smfel.1` and one `smfel-COMMAND.1` per command into (created if
    /// missing; pages already there are replaced, nothing else is touched).
    dir: PathBuf,
}

/// Prints the completion script of `cmd` for one shell on stdout.
pub(super) fn completions(args: &CompletionsArgs, mut cmd: Command) -> u8 {
    let mut script = Vec::new();
    clap_complete::generate(args.shell, &mut cmd, "smfel", &mut script);
    after_print(print_out(&String::from_utf8_lossy(&script)), exit::OK)
}

/// Writes the man pages of `cmd` and of each of its commands into `args.dir`, and names them on
/// stdout.
pub(super) fn man(args: &ManArgs, cmd: Command) -> u8 {
    let write = || -> Result<Vec<PathBuf>, String> {
        std::fs::create_dir_all(&args.dir)
            .map_err(|e| format!("{}: cannot create the folder: {e}", args.dir.display()))?;
        let mut pages = vec![("smfel".to_string(), cmd.clone())];
        pages.extend(
            cmd.get_subcommands()
                .filter(|sub| sub.get_name() != "help")
                .map(|sub| {
                    let name = format!("smfel-{}", sub.get_name());
                    (
                        name.clone(),
                        sub.clone()
                            .display_name(name)
                            .bin_name(format!("smfel {}", sub.get_name())),
                    )
                }),
        );
        let mut written = Vec::with_capacity(pages.len());
        for (name, page) in pages {
            let mut text = Vec::new();
            clap_mangen::Man::new(page)
                .render(&mut text)
                .map_err(|e| format!("{name}.1: {e}"))?;
            let path = args.dir.join(format!("{name}.1"));
            std::fs::write(&path, text).map_err(|e| format!("{}: {e}", path.display()))?;
            written.push(path);
        }
        Ok(written)
    };
    match write() {
        Ok(paths) => {
            let list: String = paths
                .iter()
                .map(|p| format!("wrote {}\n", p.display()))
                .collect();
            after_print(print_out(&list), exit::OK)
        }
        Err(e) => {
            error(e);
            exit::OUTPUT
        }
    }
}
