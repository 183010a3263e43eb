//! What a session tells its user besides the events: warnings and changes of state (a device
//! opened or lost, a client connected). The library prints none of it; it hands each note to
//! the caller's [`Notes`] sink (the `mouthpiece` binary prints them on stderr).

use std::fmt;
use std::sync::Arc;

/// One thing to tell the user, a full sentence.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Note {
    /// Something that may make the output wrong or incomplete.
    Warning(String),
    /// What the session is doing (input opened, serving at, waiting for a client …).
    Status(String),
}

impl fmt::Display for Note {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Note::Warning(text) => write!(f, "warning: {text}"),
            Note::Status(text) => f.write_str(text),
        }
    }
}

/// Where notes go; cheap to clone into every thread and task. The default drops them.
#[derive(Clone)]
pub struct Notes(Arc<dyn Fn(Note) + Send + Sync>);

impl Notes {
    /// Notes delivered to `sink`.
    pub fn new(sink: impl Fn(Note) + Send + Sync + 'static) -> Self {
        Notes(Arc::new(sink))
    }

    /// Reports a warning.
    pub fn warn(&self, text: impl Into<String>) {
        (self.0)(Note::Warning(text.into()));
    }

    /// Reports a change of state (a device opened, a server listening).
    pub fn status(&self, text: impl Into<String>) {
        (self.0)(Note::Status(text.into()));
    }
}

impl Default for Notes {
    fn default() -> Self {
        Notes::new(|_| {})
    }
}

impl fmt::Debug for Notes {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Notes")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Mutex;

    #[test]
    fn notes_reach_the_sink_in_order() {
        let got = Arc::new(Mutex::new(Vec::new()));
        let sink = got.clone();
        let notes = Notes::new(move |n| sink.lock().unwrap().push(n.to_string()));
        notes.status("input: mic");
        notes.clone().warn("too slow");
        assert_eq!(*got.lock().unwrap(), ["input: mic", "warning: too slow"]);
    }
}
