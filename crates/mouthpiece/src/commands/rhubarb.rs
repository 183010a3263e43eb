//! `mouthpiece rhubarb ARGS…`: the same as the `rhubarb` executable.

use std::ffi::OsString;
use std::process::ExitCode;

use anyhow::Result;
use clap::Args;

#[derive(Args)]
#[command(disable_help_flag = true)]
pub struct RhubarbArgs {
    /// Rhubarb Lip Sync 1.14's options and input file (`mouthpiece rhubarb --help` lists them).
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    args: Vec<OsString>,
}

pub fn run(args: RhubarbArgs) -> Result<ExitCode> {
    Ok(mouthpiece::rhubarb::main(args.args))
}
