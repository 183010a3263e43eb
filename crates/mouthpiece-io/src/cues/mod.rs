//! Mouth-cue tracks and the Rhubarb Lip Sync file formats.
//!
//! Writers reproduce Rhubarb Lip Sync 1.14's output byte for byte (times in centiseconds with
//! two decimals, a final TSV/DAT line at the clip end with the rest shape, Rhubarb's JSON and XML
//! layout, Moho switch frame numbering), so files from Mouthpiece drop into any pipeline built
//! around Rhubarb. Readers accept those files back, plus reasonable hand edits.
//!
//! A track is written the way Rhubarb's animation timeline stores it: boundaries are rounded to
//! centiseconds, cues that round to zero length are dropped, and neighbouring cues with the same
//! shape are joined.

mod dat;
mod error;
mod json;
mod time;
mod track;
mod tsv;
mod xml;
mod xml_tree;

use std::fmt;
use std::io::Write;
use std::path::Path;
use std::str::FromStr;

use mouthpiece_core::{Fps, VisemeSet};

pub use error::CueError;
pub use track::sample_at_frames;

/// One mouth shape held over `[start, end)` seconds.
#[derive(Clone, Debug, PartialEq)]
pub struct Cue {
    /// Start time in seconds.
    pub start: f64,
    /// End time in seconds (the next cue's start).
    pub end: f64,
    /// The shape's name in whatever chart the track uses (`"X"`, `"MBP"`, `"W-Oo"`, …).
    pub shape: String,
}

/// A whole clip's mouth animation: contiguous cues covering `[0, duration]`.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct CueTrack {
    /// The audio file the cues belong to, as written in JSON/XML metadata; empty when unknown
    /// (TSV and DAT files do not record it).
    pub sound_file: String,
    /// Clip length in seconds.
    pub duration: f64,
    /// The cues in time order.
    pub cues: Vec<Cue>,
}

/// A cue file format, as Rhubarb names them on its command line.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum CueFormat {
    /// Tab-separated `start\tshape` lines, then the end time with the rest shape.
    Tsv,
    /// Rhubarb's JSON (`metadata`, `mouthCues`).
    Json,
    /// Rhubarb's XML (`rhubarbResult`).
    Xml,
    /// Moho / OpenToonz switch data (`MohoSwitch1`, frame numbers).
    Dat,
}

impl CueFormat {
    /// Every format.
    pub const ALL: [CueFormat; 4] = [
        CueFormat::Tsv,
        CueFormat::Json,
        CueFormat::Xml,
        CueFormat::Dat,
    ];

    /// The format's identifier and file extension (`tsv`, `json`, `xml`, `dat`).
    pub fn extension(self) -> &'static str {
        match self {
            CueFormat::Tsv => "tsv",
            CueFormat::Json => "json",
            CueFormat::Xml => "xml",
            CueFormat::Dat => "dat",
        }
    }

    /// The format a file name's extension stands for (`.txt` is taken as TSV, Rhubarb's
    /// habitual name for it).
    pub fn from_path(path: &Path) -> Option<CueFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "txt" => Some(CueFormat::Tsv),
            other => other.parse().ok(),
        }
    }

    /// The format a file's text looks like, by its first non-blank characters.
    pub fn sniff(text: &str) -> Option<CueFormat> {
        let head = text.trim_start_matches('\u{feff}').trim_start();
        if head.starts_with('{') {
            Some(CueFormat::Json)
        } else if head.starts_with('<') {
            Some(CueFormat::Xml)
        } else if head.starts_with(dat::HEADER) {
            Some(CueFormat::Dat)
        } else if head.starts_with(|c: char| c.is_ascii_digit()) {
            Some(CueFormat::Tsv)
        } else {
            None
        }
    }
}

impl fmt::Display for CueFormat {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.extension())
    }
}

/// Error for an unknown cue-format identifier.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown cue format {0:?} (expected tsv, json, xml or dat)")]
pub struct UnknownCueFormat(pub String);

impl FromStr for CueFormat {
    type Err = UnknownCueFormat;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        CueFormat::ALL
            .into_iter()
            .find(|f| f.extension().eq_ignore_ascii_case(s))
            .ok_or_else(|| UnknownCueFormat(s.to_string()))
    }
}

/// Options for [`write_cues`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WriteOptions<'a> {
    /// DAT frame rate (Rhubarb's `--datFrameRate`, default 24).
    pub dat_fps: Fps,
    /// DAT only: write Preston Blair names (`MBP`, `etc`, `E`, `AI`, `O`, `U`, `FV`, `L`,
    /// `rest`) instead of Rhubarb letters (Rhubarb's `--datUsePrestonBlair`).
    pub dat_preston_blair: bool,
    /// The shape of the final TSV/DAT line at the clip end: the chart's rest shape (`X` for
    /// Rhubarb letters; `A` when Rhubarb runs with basic shapes only).
    pub rest_shape: &'a str,
}

impl Default for WriteOptions<'_> {
    fn default() -> Self {
        WriteOptions {
            dat_fps: Fps::whole(24),
            dat_preston_blair: false,
            rest_shape: "X",
        }
    }
}

/// Options for reading; only DAT files need them, since they store frames, not seconds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReadOptions {
    /// The frame rate a DAT file was written at (default 24, Rhubarb's default).
    pub dat_fps: Fps,
    /// Map Preston Blair names in DAT files back to Rhubarb letters (`MBP` → `A`, …).
    pub dat_preston_blair: bool,
}

impl Default for ReadOptions {
    fn default() -> Self {
        ReadOptions {
            dat_fps: Fps::whole(24),
            dat_preston_blair: false,
        }
    }
}

/// Writes `track` in `format`, byte-compatible with Rhubarb Lip Sync 1.14.
pub fn write_cues(
    track: &CueTrack,
    format: CueFormat,
    opts: &WriteOptions<'_>,
    out: &mut impl Write,
) -> Result<(), CueError> {
    let timeline = time::Timeline::of(track);
    let mut buf = Vec::new();
    match format {
        CueFormat::Tsv => tsv::write(&timeline, opts, &mut buf)?,
        CueFormat::Json => json::write(track, &timeline, opts, &mut buf)?,
        CueFormat::Xml => xml::write(track, &timeline, opts, &mut buf)?,
        CueFormat::Dat => dat::write(&timeline, opts, &mut buf)?,
    }
    // Formatting happens in memory first so a shape error never leaves half a file behind.
    out.write_all(&buf)?;
    Ok(())
}

/// Writes `track` in `format` to a string.
pub fn cues_to_string(
    track: &CueTrack,
    format: CueFormat,
    opts: &WriteOptions<'_>,
) -> Result<String, CueError> {
    let mut buf = Vec::new();
    write_cues(track, format, opts, &mut buf)?;
    Ok(String::from_utf8(buf).expect("writers emit UTF-8"))
}

/// Parses cue-file `text` in `format` with default [`ReadOptions`]; `name` is used in errors.
pub fn read_cues(text: &str, format: CueFormat, name: &str) -> Result<CueTrack, CueError> {
    read_cues_with(text, format, name, &ReadOptions::default())
}

/// The message [`read_cues`] refuses `text` with (the unit tests of each format).
#[cfg(test)]
fn refusal(text: &str, format: CueFormat, name: &str) -> String {
    match read_cues(text, format, name) {
        Ok(track) => panic!("{name}: read as {track:?}"),
        Err(e) => e.to_string(),
    }
}

/// Parses cue-file `text` in `format`.
pub fn read_cues_with(
    text: &str,
    format: CueFormat,
    name: &str,
    opts: &ReadOptions,
) -> Result<CueTrack, CueError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    match format {
        CueFormat::Tsv => tsv::read(text, name),
        CueFormat::Json => json::read(text, name),
        CueFormat::Xml => xml::read(text, name),
        CueFormat::Dat => dat::read(text, name, opts),
    }
}

/// Reads a cue file, taking the format from the extension, or from the content when the
/// extension is not one of the four.
pub fn read_cues_file(path: &Path) -> Result<CueTrack, CueError> {
    read_cues_file_with(path, &ReadOptions::default())
}

/// [`read_cues_file`] with explicit [`ReadOptions`].
pub fn read_cues_file_with(path: &Path, opts: &ReadOptions) -> Result<CueTrack, CueError> {
    let name = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|source| CueError::Read {
        name: name.clone(),
        source,
    })?;
    let text = String::from_utf8(bytes).map_err(|e| CueError::Syntax {
        name: name.clone(),
        line: line_of_offset(e.as_bytes(), e.utf8_error().valid_up_to()),
        msg: "the file is not valid UTF-8 text".into(),
    })?;
    let format = CueFormat::from_path(path)
        .or_else(|| CueFormat::sniff(&text))
        .ok_or_else(|| CueError::UnknownFormat { name: name.clone() })?;
    read_cues_with(&text, format, &name, opts)
}

/// Checks that every cue's shape belongs to `set`, naming the first one that does not.
pub fn validate_shapes(track: &CueTrack, set: VisemeSet) -> Result<(), CueError> {
    match track
        .cues
        .iter()
        .find(|c| set.mouth_class_of(&c.shape).is_none())
    {
        None => Ok(()),
        Some(cue) => Err(CueError::UnknownShape {
            name: track.sound_file.clone(),
            shape: cue.shape.clone(),
            time: cue.start,
            set,
        }),
    }
}

fn line_of_offset(bytes: &[u8], offset: usize) -> usize {
    1 + bytes[..offset.min(bytes.len())]
        .iter()
        .filter(|&&b| b == b'\n')
        .count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn formats_parse_and_name_their_extension() {
        for f in CueFormat::ALL {
            assert_eq!(f.extension().parse::<CueFormat>().unwrap(), f);
            assert_eq!(f.to_string(), f.extension());
        }
        assert_eq!("JSON".parse::<CueFormat>().unwrap(), CueFormat::Json);
        assert!("srt".parse::<CueFormat>().is_err());
        assert_eq!(
            CueFormat::from_path(Path::new("a/b.TXT")),
            Some(CueFormat::Tsv)
        );
        assert_eq!(CueFormat::from_path(Path::new("a/b")), None);
    }

    #[test]
    fn content_sniffing() {
        assert_eq!(CueFormat::sniff("\u{feff} {\n"), Some(CueFormat::Json));
        assert_eq!(CueFormat::sniff("<?xml"), Some(CueFormat::Xml));
        assert_eq!(CueFormat::sniff("MohoSwitch1\n1 X\n"), Some(CueFormat::Dat));
        assert_eq!(CueFormat::sniff("0.00\tX\n"), Some(CueFormat::Tsv));
        assert_eq!(CueFormat::sniff("hello"), None);
    }

    #[test]
    fn shapes_are_validated_against_a_chart() {
        let track = CueTrack::from_starts("a.wav", 1.0, [(0.0, "X"), (0.5, "Ah")]);
        assert!(validate_shapes(&track, VisemeSet::Rhubarb).is_err());
        let err = validate_shapes(&track, VisemeSet::Rhubarb).unwrap_err();
        assert!(err.to_string().contains("\"Ah\""), "{err}");
        let track = CueTrack::from_starts("a.wav", 1.0, [(0.0, "Neutral"), (0.5, "Ah")]);
        assert!(validate_shapes(&track, VisemeSet::Ch12).is_ok());
    }
}
