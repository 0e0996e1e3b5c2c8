//! The `clampwise` command line: a thin front end over the library.

mod cli;

use std::process::ExitCode;

fn main() -> ExitCode {
    // SIGINT/SIGTERM/SIGHUP end the process at once, or after the output files being put
    // in place are all in place (clampwise::signals).
    if let Err(e) = clampwise::signals::install() {
        eprintln!("warning: cannot install the signal handlers: {e}");
    }
    // A panic inside the STEP tessellator is caught and reported as bad input naming the
    // face; its raw message before that error would only be noise. Others print as usual.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !clampwise::part::step::is_caught_tessellation_panic() {
            default_hook(info);
        }
    }));
    let args = <cli::Cli as clap::Parser>::parse();
    match cli::run(args) {
        Ok(cli::Outcome::Success) => ExitCode::from(0),
        Ok(cli::Outcome::NoSolution) => ExitCode::from(1),
        Err(e) => {
            eprintln!("error: {e}");
            let mut source = std::error::Error::source(&e);
            while let Some(s) = source {
                eprintln!("  caused by: {s}");
                source = s.source();
            }
            ExitCode::from(e.exit_code() as u8)
        }
    }
}
