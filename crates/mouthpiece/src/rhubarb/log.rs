//! Rhubarb's logging: levelled entries, a few of them *semantic* (start, progress, success,
//! failure), written to stderr by one of three sinks and optionally to a log file.
//!
//! The `--machineReadable` lines are the contract integrations parse (Blender, After Effects,
//! Godot …): field names, their order and the number formatting follow Rhubarb 1.14's
//! machine-readable sink exactly. The human sink's texts follow Rhubarb's where a user would
//! recognise them.

use std::fmt;
use std::fs::File;
use std::io::{self, Write};
use std::str::FromStr;

/// A log level, in Rhubarb's order and spelling.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Trace,
    Debug,
    Info,
    Warn,
    Error,
    Fatal,
}

impl Level {
    const ALL: [Level; 6] = [
        Level::Trace,
        Level::Debug,
        Level::Info,
        Level::Warn,
        Level::Error,
        Level::Fatal,
    ];

    fn name(self) -> &'static str {
        match self {
            Level::Trace => "Trace",
            Level::Debug => "Debug",
            Level::Info => "Info",
            Level::Warn => "Warn",
            Level::Error => "Error",
            Level::Fatal => "Fatal",
        }
    }
}

impl fmt::Display for Level {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Level {
    type Err = String;
    fn from_str(s: &str) -> Result<Level, String> {
        Level::ALL
            .into_iter()
            .find(|l| l.name().eq_ignore_ascii_case(s))
            .ok_or_else(|| format!("{s} is not a valid Level value."))
    }
}

/// What happened; the semantic kinds carry what the machine-readable lines report.
#[derive(Clone, Debug, PartialEq)]
pub enum Kind {
    /// Processing of `file` (as given on the command line) begins.
    Start {
        file: String,
    },
    /// Whole percent done, 0 to 100.
    Progress {
        percent: u32,
    },
    Success,
    Failure {
        reason: String,
    },
    /// Any other message.
    Message,
}

/// One log entry.
#[derive(Clone, Debug, PartialEq)]
pub struct Entry {
    pub kind: Kind,
    pub level: Level,
    pub message: String,
}

impl Entry {
    pub fn start(file: &str) -> Entry {
        Entry {
            kind: Kind::Start { file: file.into() },
            level: Level::Info,
            message: format!("Application startup. Input file: {file}."),
        }
    }

    pub fn progress(percent: u32) -> Entry {
        Entry {
            kind: Kind::Progress { percent },
            level: Level::Trace,
            message: format!("Progress: {percent}%"),
        }
    }

    pub fn success() -> Entry {
        Entry {
            kind: Kind::Success,
            level: Level::Info,
            message: "Application terminating normally.".into(),
        }
    }

    pub fn failure(reason: &str) -> Entry {
        Entry {
            kind: Kind::Failure {
                reason: reason.into(),
            },
            level: Level::Fatal,
            message: format!("Application terminating with error: {reason}"),
        }
    }

    pub fn message(level: Level, message: impl Into<String>) -> Entry {
        Entry {
            kind: Kind::Message,
            level,
            message: message.into(),
        }
    }

    /// `[Level] message`, as Rhubarb's console and file formatters write an entry.
    fn plain(&self) -> String {
        format!("[{}] {}", self.level, self.message)
    }
}

/// How stderr shows the entries (Rhubarb's `-q`, `--machineReadable`, or neither).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Style {
    Human,
    Quiet,
    MachineReadable,
}

/// Where entries go: stderr in one style, and optionally a log file.
pub struct Logger {
    style: Style,
    console_level: Level,
    file: Option<(File, Level)>,
    /// Quiet style: the name of the file being processed, for the one-line introduction.
    input: Option<String>,
    /// Quiet style: nothing was printed yet.
    quiet_so_far: bool,
    /// Human style: a progress bar is on the current line.
    bar_shown: bool,
    /// Human and machine-readable styles: the last percent reported.
    last_percent: Option<u32>,
    /// Who is speaking, for the quiet style's introduction.
    app: String,
}

impl Logger {
    pub fn new(style: Style, console_level: Level, app: String) -> Logger {
        Logger {
            style,
            console_level,
            file: None,
            input: None,
            quiet_so_far: true,
            bar_shown: false,
            last_percent: None,
            app,
        }
    }

    /// Also writes entries of `level` and above to `file`.
    pub fn add_file(&mut self, file: File, level: Level) {
        self.file = Some((file, level));
    }

    pub fn log(&mut self, entry: Entry) {
        if let Some((file, level)) = &mut self.file {
            if entry.level >= *level {
                // A log file that stops accepting lines must not stop the lip sync.
                let _ = writeln!(file, "{}", entry.plain());
            }
        }
        let line = match self.style {
            Style::MachineReadable => self.machine_line(&entry),
            Style::Human => self.human_text(&entry),
            Style::Quiet => self.quiet_text(&entry),
        };
        if let Some(text) = line {
            let mut stderr = io::stderr().lock();
            // Integrations read stderr line by line while the process runs: flush each line.
            let _ = stderr.write_all(text.as_bytes());
            let _ = stderr.flush();
        }
    }

    pub fn warn(&mut self, message: impl Into<String>) {
        self.log(Entry::message(Level::Warn, message));
    }

    pub fn info(&mut self, message: impl Into<String>) {
        self.log(Entry::message(Level::Info, message));
    }

    pub fn debug(&mut self, message: impl Into<String>) {
        self.log(Entry::message(Level::Debug, message));
    }

    /// Reports a progress percentage unless it was already reported (integrations count
    /// progress entries; Rhubarb sends each whole percent at most once).
    pub fn progress(&mut self, percent: u32) {
        if self.last_percent.is_some_and(|last| percent <= last) {
            return;
        }
        self.last_percent = Some(percent);
        self.log(Entry::progress(percent));
    }

    fn machine_line(&self, entry: &Entry) -> Option<String> {
        let log = format!(
            r#""log": {{ "level": "{}", "message": {} }}"#,
            entry.level,
            json_string(&entry.message)
        );
        let line = match &entry.kind {
            Kind::Start { file } => {
                format!(
                    r#"{{ "type": "start", "file": {}, {log} }}"#,
                    json_string(file)
                )
            }
            Kind::Progress { percent } => format!(
                r#"{{ "type": "progress", "value": {:.2}, {log} }}"#,
                f64::from(*percent) / 100.0
            ),
            Kind::Success => format!(r#"{{ "type": "success", {log} }}"#),
            Kind::Failure { reason } => format!(
                r#"{{ "type": "failure", "reason": {}, {log} }}"#,
                json_string(reason)
            ),
            Kind::Message if entry.level >= self.console_level => {
                format!(r#"{{ "type": "log", {log} }}"#)
            }
            Kind::Message => return None,
        };
        Some(line + "\n")
    }

    fn human_text(&mut self, entry: &Entry) -> Option<String> {
        match &entry.kind {
            Kind::Start { file } => Some(format!("Generating lip sync data for {file}.\n")),
            Kind::Progress { percent } => {
                // Redrawn in place: back to the start of the line the bar is on.
                let back = if std::mem::replace(&mut self.bar_shown, true) {
                    "\r"
                } else {
                    ""
                };
                Some(format!("{back}{}", progress_bar(*percent)))
            }
            Kind::Success => {
                let end = if std::mem::take(&mut self.bar_shown) {
                    "\n"
                } else {
                    ""
                };
                Some(format!("{end}Done.\n"))
            }
            Kind::Failure { .. } | Kind::Message if entry.level >= self.console_level => {
                let text = format!("{}\n", entry.plain());
                if !self.bar_shown {
                    return Some(text);
                }
                // Rhubarb interrupts the bar for the message and resumes it below.
                let resume = match (&entry.kind, self.last_percent) {
                    (Kind::Message, Some(percent)) => progress_bar(percent),
                    _ => {
                        self.bar_shown = false;
                        String::new()
                    }
                };
                Some(format!("\n{text}{resume}"))
            }
            _ => None,
        }
    }

    fn quiet_text(&mut self, entry: &Entry) -> Option<String> {
        if let Kind::Start { file } = &entry.kind {
            self.input = Some(file.clone());
        }
        if entry.level < self.console_level {
            return None;
        }
        let mut text = String::new();
        if std::mem::take(&mut self.quiet_so_far) {
            match &self.input {
                Some(file) => text += &format!("{} processing file {file}:\n", self.app),
                None => text += &format!("{}:\n", self.app),
            }
        }
        text += &entry.plain();
        text.push('\n');
        Some(text)
    }
}

/// `Progress: [#####---------------]  25%`: Rhubarb's bar, redrawn in place.
fn progress_bar(percent: u32) -> String {
    const WIDTH: usize = 20;
    let filled = (percent as usize * WIDTH / 100).min(WIDTH);
    format!(
        "Progress: [{}{}] {percent:>3}%",
        "#".repeat(filled),
        "-".repeat(WIDTH - filled)
    )
}

/// A JSON string literal (quotes, backslashes and control characters escaped).
fn json_string(text: &str) -> String {
    serde_json::to_string(text).expect("a string serialises")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn machine(entry: Entry) -> Option<String> {
        Logger::new(Style::MachineReadable, Level::Warn, "test".into()).machine_line(&entry)
    }

    #[test]
    fn machine_lines_have_rhubarbs_fields_in_order() {
        assert_eq!(
            machine(Entry::start("clip.wav")).unwrap(),
            "{ \"type\": \"start\", \"file\": \"clip.wav\", \"log\": { \"level\": \"Info\", \
             \"message\": \"Application startup. Input file: clip.wav.\" } }\n"
        );
        assert_eq!(
            machine(Entry::progress(29)).unwrap(),
            "{ \"type\": \"progress\", \"value\": 0.29, \"log\": { \"level\": \"Trace\", \
             \"message\": \"Progress: 29%\" } }\n"
        );
        assert_eq!(
            machine(Entry::failure("Error processing file a.wav.\nno \"such\" file")).unwrap(),
            "{ \"type\": \"failure\", \"reason\": \"Error processing file a.wav.\\nno \\\"such\\\" \
             file\", \"log\": { \"level\": \"Fatal\", \"message\": \"Application terminating \
             with error: Error processing file a.wav.\\nno \\\"such\\\" file\" } }\n"
        );
    }

    #[test]
    fn plain_messages_obey_the_console_level() {
        assert!(machine(Entry::message(Level::Info, "hidden")).is_none());
        assert_eq!(
            machine(Entry::message(Level::Warn, "shown")).unwrap(),
            "{ \"type\": \"log\", \"log\": { \"level\": \"Warn\", \"message\": \"shown\" } }\n"
        );
    }

    #[test]
    fn levels_parse_in_any_case_and_name_a_bad_value() {
        assert_eq!("warn".parse::<Level>().unwrap(), Level::Warn);
        assert_eq!("Fatal".parse::<Level>().unwrap(), Level::Fatal);
        assert_eq!(
            "loud".parse::<Level>().unwrap_err(),
            "loud is not a valid Level value."
        );
    }

    #[test]
    fn the_bar_fills_with_the_percentage() {
        assert_eq!(progress_bar(0), "Progress: [--------------------]   0%");
        assert_eq!(progress_bar(50), "Progress: [##########----------]  50%");
        assert_eq!(progress_bar(100), "Progress: [####################] 100%");
    }
}
