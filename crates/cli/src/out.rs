//! Standard output and standard error, checked: `println!` panics when a
//! write fails (exit 101). Here a closed pipe (`dualctl … | head`) ends the
//! command quietly with the exit status of a process killed by `SIGPIPE`
//! (141, what a shell shows for `ls | head`), and any other failure (a full
//! device) is a one-line error, exit 1. Standard error is best effort: a
//! failed write there is ignored, since there is nowhere left to say so.

use crate::error::CliError;
use std::io::Write;

/// Writes `args` to standard output and flushes it.
pub fn print(args: std::fmt::Arguments<'_>) -> Result<(), CliError> {
    let mut o = std::io::stdout().lock();
    o.write_fmt(args)
        .and_then(|()| o.flush())
        .map_err(stdout_error)
}

/// The CLI error of a failed write to standard output.
pub fn stdout_error(e: std::io::Error) -> CliError {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        CliError::BrokenPipe
    } else {
        CliError::Runtime(format!("cannot write to standard output: {e}"))
    }
}

/// Writes `args` to standard error (a failure is ignored).
pub fn eprint(args: std::fmt::Arguments<'_>) {
    let mut e = std::io::stderr().lock();
    let _ = e.write_fmt(args).and_then(|()| e.flush());
}

/// `print!` to standard output, checked: evaluates to
/// `Result<(), CliError>`.
macro_rules! out {
    ($($t:tt)*) => {
        $crate::out::print(format_args!($($t)*))
    };
}

/// `println!` to standard output, checked: evaluates to
/// `Result<(), CliError>`.
macro_rules! outln {
    ($($t:tt)*) => {
        $crate::out::print(format_args!("{}\n", format_args!($($t)*)))
    };
}

/// `eprintln!` to standard error, best effort (never panics).
macro_rules! errln {
    ($($t:tt)*) => {
        $crate::out::eprint(format_args!("{}\n", format_args!($($t)*)))
    };
}

pub(crate) use {errln, out, outln};
