//! The exit-code convention, in one place: 0 success, 1 an input or processing failure (the
//! other inputs were processed), 2 a usage error (nothing was done). clap's own parse errors
//! exit 2 too. Commands return [`usage`] errors for refused options and combinations; every
//! other error is a failure.

use std::fmt;
use std::process::ExitCode;

use mouthpiece_live::capture::CaptureError;
use mouthpiece_live::LiveError;

/// Exit status of a run in which some input failed.
pub const FAILURE: u8 = 1;
/// Exit status of a refused command line.
pub const USAGE: u8 = 2;

/// The `--help` footer that states the convention (the text lives in [`help!`]).
pub const HELP: &str = crate::help!();

/// A subcommand's `--help` footer: its examples, then the exit codes.
#[macro_export]
macro_rules! help {
    () => {
        "Exit codes: 0 success; 1 an input or processing failure (the other inputs were \
         processed); 2 a usage error (nothing was done)."
    };
    ($($example:literal),+) => {
        concat!("Examples:\n", $("  ", $example, "\n",)+ "\n", $crate::help!())
    };
}

/// A refused command line: the options, their values or their combination.
#[derive(Debug)]
pub struct UsageError(pub String);

impl fmt::Display for UsageError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for UsageError {}

/// A usage error with this message, as an `anyhow::Error`.
pub fn usage(message: impl Into<String>) -> anyhow::Error {
    UsageError(message.into()).into()
}

/// The exit code an error ends the run with. Besides [`UsageError`], live's refused settings
/// (a `--device` that names no device, options that cannot go together) are usage errors.
pub fn code_of(err: &anyhow::Error) -> ExitCode {
    let usage = |e: &(dyn std::error::Error + 'static)| {
        e.is::<UsageError>()
            || e.downcast_ref::<LiveError>()
                .is_some_and(LiveError::is_usage)
            || e.downcast_ref::<CaptureError>()
                .is_some_and(CaptureError::is_usage)
    };
    match err.chain().any(usage) {
        true => ExitCode::from(USAGE),
        false => ExitCode::from(FAILURE),
    }
}

/// The error and its causes as one sentence, each cause once: a cause whose text the message
/// already contains (a typed error that prints its source, then the source again) is dropped.
pub fn message(err: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in err.chain() {
        let part = cause.to_string();
        if part.is_empty() || text.contains(&part) {
            continue;
        }
        if !text.is_empty() {
            text.push_str(": ");
        }
        text.push_str(&part);
    }
    text
}

#[cfg(test)]
mod tests {
    use super::*;
    use anyhow::Context;

    #[test]
    fn a_cause_already_in_the_message_is_not_repeated() {
        let io = std::io::Error::new(std::io::ErrorKind::NotFound, "No such file");
        let err = anyhow::Error::new(io).context("cannot open a.wav: No such file");
        assert_eq!(message(&err), "cannot open a.wav: No such file");
        let err: anyhow::Error = Err::<(), _>(std::io::Error::other("refused"))
            .context("cannot connect")
            .unwrap_err();
        assert_eq!(message(&err), "cannot connect: refused");
    }

    #[test]
    fn usage_errors_exit_2_even_under_context() {
        let err = usage("bad flag").context("sync");
        assert_eq!(code_of(&err), ExitCode::from(USAGE));
        assert_eq!(
            code_of(&anyhow::anyhow!("bad file")),
            ExitCode::from(FAILURE)
        );
    }
}
