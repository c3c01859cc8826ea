//! The `kilobee` binary: the command line of [`kilobee::cli_main`].

use std::process::ExitCode;

fn main() -> ExitCode {
    // A program host serves its parent before anything else happens.
    if std::env::args_os().nth(1).is_some_and(|a| a == kilobee::PROGRAM_HOST) {
        return ExitCode::from(kilobee::serve_program_host());
    }
    if let Ok(exe) = std::env::current_exe() {
        kilobee::register_program_host(exe, &[kilobee::PROGRAM_HOST]);
    }
    ExitCode::from(kilobee::cli_main(std::env::args_os()))
}
