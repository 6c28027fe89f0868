//! The `scanline` command: parses arguments, runs, prints errors. Exit code
//! 0 on success, 1 on a failure, 2 on a usage error.

use std::io::Write as _;

fn main() -> std::process::ExitCode {
    match scanline::cli::main(std::env::args_os()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(scanline::cli::Failure::Usage(message)) => {
            // Not `eprint!`, which panics when stderr is a closed pipe.
            let _ = write!(std::io::stderr().lock(), "{message}");
            std::process::ExitCode::from(2)
        }
        Err(scanline::cli::Failure::Run(err)) => {
            let _ = writeln!(std::io::stderr().lock(), "scanline: error: {err}");
            std::process::ExitCode::from(1)
        }
    }
}
