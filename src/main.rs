//! `smfel`: the command-line front end. All the work is in the library, the front end
//! included ([`smfel::cli`], feature `cli`).

fn main() -> std::process::ExitCode {
    smfel::cli::main()
}
