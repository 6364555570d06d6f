//! `smfel`: the command-line front end. All the work is in the library.

mod cli;

fn main() -> std::process::ExitCode {
    cli::main()
}
