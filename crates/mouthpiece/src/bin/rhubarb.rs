//! `rhubarb`: Mouthpiece behind Rhubarb Lip Sync 1.14's command line, so that an integration
//! built for Rhubarb runs Mouthpiece when pointed at this executable.

use std::process::ExitCode;

fn main() -> ExitCode {
    mouthpiece::rhubarb::main(std::env::args_os().skip(1).collect())
}
