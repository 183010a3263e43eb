//! `mouthpiece devices`: the audio inputs `mouthpiece live --device` can use.

use std::process::ExitCode;

use anyhow::Result;
use clap::Args;
use mouthpiece_live::capture::{list_input_devices, DeviceInfo};

#[derive(Args)]
#[command(after_help = crate::help!(
    "mouthpiece devices              the microphones, * marking the default",
    "mouthpiece devices --all        every capture device the audio system offers"
))]
pub struct DevicesArgs {
    /// Also list the devices that are not microphones (ALSA plugins, outputs, devices that
    /// offer no input configuration).
    #[arg(long)]
    all: bool,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
}

pub fn run(args: DevicesArgs) -> Result<ExitCode> {
    let all = list_input_devices()?;
    let hidden = all.iter().filter(|d| !d.is_microphone).count();
    let devices: Vec<&DeviceInfo> = all.iter().filter(|d| args.all || d.is_microphone).collect();
    if args.json {
        let list: Vec<_> = devices
            .iter()
            .map(|d| {
                serde_json::json!({
                    "name": d.name,
                    "id": d.id,
                    "default": d.is_default,
                    "microphone": d.is_microphone,
                    "sample_rate": d.default_rate,
                    "channels": d.channels,
                    "sample_format": d.sample_format,
                })
            })
            .collect();
        println!("{}", serde_json::to_string_pretty(&list)?);
        return Ok(ExitCode::SUCCESS);
    }
    if devices.is_empty() {
        println!("no microphones found");
    }
    for d in &devices {
        let mut details = Vec::new();
        details.extend(d.default_rate.map(|r| format!("{r} Hz")));
        details.extend(d.channels.map(|c| format!("{c} ch")));
        details.extend(d.sample_format.clone());
        let details = match details.is_empty() {
            true => "no input configuration".to_string(),
            false => details.join(", "),
        };
        let mark = if d.is_default { "*" } else { " " };
        let id =
            d.id.as_deref()
                .map_or(String::new(), |id| format!(" [{id}]"));
        println!("{mark} {}{id}  ({details})", d.name);
    }
    if devices.iter().any(|d| d.is_default) {
        println!("* the default input");
    }
    if !devices.is_empty() {
        println!("any rate and channel count works: the input is downmixed and resampled");
    }
    if hidden > 0 && !args.all {
        println!(
            "{hidden} other capture device{} (ALSA plugins, outputs): --all lists them",
            if hidden == 1 { "" } else { "s" }
        );
    }
    Ok(ExitCode::SUCCESS)
}
