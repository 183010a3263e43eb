//! Rhubarb Lip Sync 1.14's command line: its options, spelled and defaulted as Rhubarb does,
//! and its usage and help texts.

use std::ffi::OsString;
use std::path::PathBuf;

use clap::Parser;
use mouthpiece_core::fps::{supported_fps_named, Fps};
use mouthpiece_io::cues::CueFormat;

use super::log::Level;
use super::shapes::TargetShapes;

/// The usage line, exactly as Rhubarb prints it (integrations' users compare it with
/// Rhubarb's documentation).
pub const USAGE: &str = "rhubarb  [-r <pocketSphinx|phonetic>] [-f <dat|tsv|xml|json>] \
[--datFrameRate <number>] [--datUsePrestonBlair] [-d <string>] [--extendedShapes <string>] \
[--threads <number>] [-q] [--machineReadable] [--consoleLevel \
<Trace|Debug|Info|Warn|Error|Fatal>] [--logFile <string>] [--logLevel \
<Trace|Debug|Info|Warn|Error|Fatal>] [-o <string>] [--] [--version] [-h] <string>";

/// `--help`'s options, in Rhubarb's order, with what each does in Mouthpiece.
const OPTIONS: &str = "\
-r <pocketSphinx|phonetic>, --recognizer <pocketSphinx|phonetic>
        The dialog recognizer. Both values run Mouthpiece's phone recognizer: its built-in
        phone models (or the file named by MOUTHPIECE_PHONE_MODEL) hear the phones, which its
        rules animate; MOUTHPIECE_MODEL names a lip-sync model file to run instead.
-f <dat|tsv|xml|json>, --exportFormat <dat|tsv|xml|json>
        The export format (default tsv), byte-compatible with Rhubarb's.
--datFrameRate <number>
        Only for dat exporter: the desired frame rate, 1 to 100, or 23.976, 29.97 or 59.94
        (default 24; Rhubarb accepts 24 to 100). At a rate `mouthpiece sync --fps` accepts, the animation is made
        at that rate; at others it is made at 24 fps and numbered at the rate asked for.
--datUsePrestonBlair
        Only for dat exporter: uses the Preston Blair mouth shape names.
-d <string>, --dialogFile <string>
        A file containing the text of the dialog (UTF-8): Mouthpiece's transcript mode aligns
        it with its phone model (built in, or the file named by MOUTHPIECE_PHONE_MODEL), and
        the mouths follow the script wherever the audio fits it; warnings name unknown words
        and the stretches lip-synced from the audio alone.
--extendedShapes <string>
        All extended, optional shapes to use: any of G, H and X (default GHX; \"\" for the
        basic shapes A-F only).
--threads <number>
        The maximum number of worker threads to use (one file takes one thread).
-q, --quiet
        Suppresses all output to stderr except for warnings and error messages.
--machineReadable
        Formats all output to stderr in a structured JSON format.
--consoleLevel <Trace|Debug|Info|Warn|Error|Fatal>
        The minimum log level that will be printed on the console (stderr); default Warn,
        so that Mouthpiece's warnings (script words it guessed, near-silent or clipped audio)
        are seen (Rhubarb's default is Error).
--logFile <string>
        The log file path (replaced if it exists, as Rhubarb does).
--logLevel <Trace|Debug|Info|Warn|Error|Fatal>
        The minimum log level that will be written to the log file (default Debug).
-o <string>, --output <string>
        The output file path (replaced if it exists, as Rhubarb does; written only when
        the lip sync succeeded). Default: standard output.
--
        Ends the options: what follows is the input file, even if it starts with -.
--version
        Displays version information and exits.
-h, --help
        Displays usage information and exits.
<string>
        (required) The input file: WAV, FLAC, MP3 or Ogg Vorbis (Rhubarb reads WAV and
        Ogg only), any sample rate and channel count.
";

/// Rhubarb's options as typed. Values are kept as text so that a bad one is reported in
/// Rhubarb's words ([`Settings::from_args`]).
#[derive(Parser, Debug)]
#[command(
    no_binary_name = true,
    disable_help_flag = true,
    disable_version_flag = true
)]
struct RawArgs {
    #[arg(short = 'r', long = "recognizer", default_value = "pocketSphinx")]
    recognizer: String,
    #[arg(short = 'f', long = "exportFormat", default_value = "tsv")]
    export_format: String,
    #[arg(long = "datFrameRate", default_value = "24")]
    dat_frame_rate: f64,
    #[arg(long = "datUsePrestonBlair")]
    dat_use_preston_blair: bool,
    #[arg(short = 'd', long = "dialogFile")]
    dialog_file: Option<PathBuf>,
    #[arg(long = "extendedShapes", default_value = "GHX")]
    extended_shapes: String,
    #[arg(long = "threads")]
    threads: Option<i64>,
    #[arg(short = 'q', long = "quiet")]
    quiet: bool,
    #[arg(long = "machineReadable")]
    machine_readable: bool,
    #[arg(long = "consoleLevel", default_value = "Warn")]
    console_level: String,
    #[arg(long = "logFile")]
    log_file: Option<PathBuf>,
    #[arg(long = "logLevel", default_value = "Debug")]
    log_level: String,
    #[arg(short = 'o', long = "output")]
    output: Option<PathBuf>,
    #[arg(long = "version")]
    version: bool,
    #[arg(short = 'h', long = "help")]
    help: bool,
    input: Option<PathBuf>,
}

/// What the command line asks for.
pub enum Request {
    Help,
    Version,
    LipSync(Box<Settings>),
}

/// A lip-sync run's settings, checked.
#[derive(Debug)]
pub struct Settings {
    pub input: PathBuf,
    pub output: Option<PathBuf>,
    pub format: CueFormat,
    /// `--extendedShapes` as given: Rhubarb checks it once logging is set up ([`Settings::target`]).
    pub extended_shapes: String,
    pub recognizer: &'static str,
    /// `--datFrameRate` as given, checked with the shapes.
    pub dat_frame_rate: f64,
    pub dat_preston_blair: bool,
    pub dialog_file: Option<PathBuf>,
    pub threads: Option<i64>,
    pub quiet: bool,
    pub machine_readable: bool,
    pub console_level: Level,
    pub log_file: Option<PathBuf>,
    pub log_level: Level,
}

/// Why a command line was refused, in Rhubarb's two ways.
pub enum Refusal {
    /// The arguments do not parse (an unknown option, a missing value): usage is shown.
    Syntax(String),
    /// An option's value is not one of its choices: a one-line fatal error.
    Value(String),
}

pub fn parse(args: Vec<OsString>) -> Result<Request, Refusal> {
    let raw = RawArgs::try_parse_from(args).map_err(|e| Refusal::Syntax(clap_detail(&e)))?;
    if raw.help {
        return Ok(Request::Help);
    }
    if raw.version {
        return Ok(Request::Version);
    }
    Settings::from_args(raw).map(|s| Request::LipSync(Box::new(s)))
}

impl Settings {
    fn from_args(raw: RawArgs) -> Result<Settings, Refusal> {
        let input = raw
            .input
            .ok_or_else(|| Refusal::Syntax("Required argument missing: inputFile".into()))?;
        let format = raw
            .export_format
            .parse::<CueFormat>()
            .map_err(|_| value_error(&raw.export_format, "ExportFormat"))?;
        let recognizer = ["pocketSphinx", "phonetic"]
            .into_iter()
            .find(|r| r.eq_ignore_ascii_case(&raw.recognizer))
            .ok_or_else(|| value_error(&raw.recognizer, "RecognizerType"))?;
        let console_level = raw.console_level.parse().map_err(Refusal::Value)?;
        let log_level = raw.log_level.parse().map_err(Refusal::Value)?;
        Ok(Settings {
            input,
            output: raw.output,
            format,
            extended_shapes: raw.extended_shapes,
            recognizer,
            dat_frame_rate: raw.dat_frame_rate,
            dat_preston_blair: raw.dat_use_preston_blair,
            dialog_file: raw.dialog_file,
            threads: raw.threads,
            quiet: raw.quiet,
            machine_readable: raw.machine_readable,
            console_level,
            log_file: raw.log_file,
            log_level,
        })
    }
}

/// What the cue file is drawn with: checked after the command line parsed, as Rhubarb
/// checks them, so a bad value is a failure entry in the machine-readable channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Target {
    pub shapes: TargetShapes,
    /// The DAT frame rate (24 when the format is not DAT).
    pub dat_fps: Fps,
}

impl Settings {
    pub fn target(&self) -> Result<Target, String> {
        Ok(Target {
            shapes: TargetShapes::parse(&self.extended_shapes)?,
            dat_fps: dat_frame_rate(self.dat_frame_rate, self.format)?,
        })
    }
}

/// Rhubarb checks the DAT frame rate only when it writes DAT; so does this. Rhubarb refuses
/// rates under 24, but OpenToonz passes its scene's rate, and animation on twos (12 fps) is
/// common: the DAT writer numbers frames at any whole rate from 1 to 100, and at the NTSC
/// rates (23.976, 29.97, 59.94) exactly.
fn dat_frame_rate(fps: f64, format: CueFormat) -> Result<Fps, String> {
    if format != CueFormat::Dat {
        return Ok(Fps::from(24));
    }
    if !(1.0..=100.0).contains(&fps) {
        return Err("Frame rate must be between 1 and 100 fps.".into());
    }
    if fps.fract() == 0.0 {
        return Ok(Fps::from(fps as u32));
    }
    supported_fps_named(fps).ok_or_else(|| {
        format!(
            "Frame rate {fps} is neither a whole number nor an NTSC rate (23.976, 29.97, \
             59.94); Mouthpiece writes DAT files at those only."
        )
    })
}

fn value_error(value: &str, type_name: &str) -> Refusal {
    Refusal::Value(format!("{value} is not a valid {type_name} value."))
}

/// clap's one-sentence description of a parse error, without its own usage and hints.
fn clap_detail(err: &clap::Error) -> String {
    let rendered = err.render().to_string();
    let first = rendered.lines().next().unwrap_or_default();
    first.strip_prefix("error: ").unwrap_or(first).to_string()
}

/// `--help`: Rhubarb's layout (short usage, then each option), Mouthpiece's meanings.
pub fn help_text(app: &str) -> String {
    format!(
        "\n{app}\n\nShort usage:\n{USAGE}\n\nLong usage:\n\n{OPTIONS}\n\
         Mouthpiece answers Rhubarb Lip Sync's command line so that its integrations can run \
         it unchanged.\n"
    )
}

/// What Rhubarb prints (to stderr) for arguments that do not parse.
pub fn syntax_error_text(detail: &str) -> String {
    format!(
        "Invalid command-line arguments. {detail}\n\nShort usage:\n{USAGE}\n\n\
         For complete usage and help, type `rhubarb --help`\n\n"
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(args: &[&str]) -> Settings {
        match parse(args.iter().map(OsString::from).collect()) {
            Ok(Request::LipSync(settings)) => *settings,
            _ => panic!("{args:?} did not parse"),
        }
    }

    fn refusal(args: &[&str]) -> String {
        match parse(args.iter().map(OsString::from).collect()) {
            Err(Refusal::Syntax(text) | Refusal::Value(text)) => text,
            _ => panic!("{args:?} parsed"),
        }
    }

    #[test]
    fn the_blender_add_ons_call_parses() {
        let s = settings(&[
            "-f",
            "json",
            "--machineReadable",
            "--extendedShapes",
            "",
            "-r",
            "pocketSphinx",
            "--dialogFile",
            "d.txt",
            "a.ogg",
        ]);
        assert_eq!(s.format, CueFormat::Json);
        assert!(s.machine_readable);
        assert_eq!(s.target().unwrap().shapes, TargetShapes::parse("").unwrap());
        assert_eq!(s.dialog_file, Some(PathBuf::from("d.txt")));
        assert_eq!(s.input, PathBuf::from("a.ogg"));
    }

    #[test]
    fn defaults_are_rhubarbs() {
        let s = settings(&["a.wav"]);
        assert_eq!(s.format, CueFormat::Tsv);
        assert_eq!(
            s.target().unwrap(),
            Target {
                shapes: TargetShapes::parse("GHX").unwrap(),
                dat_fps: Fps::from(24)
            }
        );
        assert_eq!(s.recognizer, "pocketSphinx");
        assert_eq!(s.log_level, Level::Debug);
    }

    #[test]
    fn bad_values_are_named_as_rhubarb_names_them() {
        assert_eq!(
            refusal(&["-f", "yaml", "a.wav"]),
            "yaml is not a valid ExportFormat value."
        );
        assert_eq!(
            refusal(&["-r", "whisper", "a.wav"]),
            "whisper is not a valid RecognizerType value."
        );
        assert_eq!(
            refusal(&["--nonsense", "a.wav"]),
            "unexpected argument '--nonsense' found"
        );
        assert_eq!(refusal(&[]), "Required argument missing: inputFile");
        assert!(refusal(&["a.wav", "b.wav"]).contains("b.wav"));
    }

    #[test]
    fn the_dat_frame_rate_is_checked_only_for_dat() {
        let dat_fps = |args: &[&str]| settings(args).target().map(|t| t.dat_fps);
        assert_eq!(
            dat_fps(&["--datFrameRate", "5", "a.wav"]),
            Ok(Fps::from(24))
        );
        for (rate, fps) in [
            ("30", Fps::from(30)),
            ("12", Fps::from(12)),
            ("29.97", Fps::ntsc(30)),
        ] {
            let args = ["-f", "dat", "--datFrameRate", rate, "a.wav"];
            assert_eq!(dat_fps(&args), Ok(fps), "{rate}");
        }
        for (rate, error) in [
            ("101", "Frame rate must be between 1 and 100 fps."),
            (
                "29.5",
                "Frame rate 29.5 is neither a whole number nor an NTSC rate (23.976, 29.97, \
                 59.94); Mouthpiece writes DAT files at those only.",
            ),
        ] {
            let args = ["-f", "dat", "--datFrameRate", rate, "a.wav"];
            assert_eq!(dat_fps(&args), Err(error.into()), "{rate}");
        }
    }

    #[test]
    fn everything_after_the_separator_is_the_input() {
        assert_eq!(
            settings(&["--", "-odd.wav"]).input,
            PathBuf::from("-odd.wav")
        );
    }
}
