//! The left-to-right HMM of a script: optional silence, then each word's pronunciations as
//! parallel paths, optional silence after every word.

use crate::script::ScriptWord;

/// The silence class of [`mouthpiece_core::phones::PHONE_CLASSES`].
pub const SILENCE: u8 = 0;

/// One HMM state: the phone class it emits and its predecessors (itself included where it
/// loops), a range of [`Graph::preds`].
#[derive(Debug, Clone, Copy)]
pub struct State {
    pub class: u8,
    pub segment: u32,
    pub preds_start: u32,
    pub preds_len: u8,
}

/// One phone (or pause) of the script: a chain of states.
#[derive(Debug, Clone, Copy)]
pub struct Segment {
    pub class: u8,
    /// The script word it belongs to; `None` for a pause.
    pub word: Option<u32>,
}

/// States in topological order: every predecessor but a self-loop comes earlier.
#[derive(Debug, Default)]
pub struct Graph {
    pub states: Vec<State>,
    pub preds: Vec<u32>,
    pub segments: Vec<Segment>,
    /// Where a path may begin and end.
    pub starts: Vec<u32>,
    pub ends: Vec<u32>,
    /// The phones of the shortest path through the script, for the "does not fit" check.
    pub min_steps: usize,
}

impl Graph {
    /// `min_phone_steps` states per phone (the minimum duration; the last loops); a pause is
    /// one looping state.
    pub fn build(words: &[ScriptWord], min_phone_steps: usize) -> Graph {
        let mut g = Graph::default();
        let lead = g.segment(SILENCE, None, 1, &[]);
        g.starts.push(lead.0);
        let mut prev_ends = vec![lead.1];
        for (w, word) in words.iter().enumerate() {
            let mut word_ends = Vec::with_capacity(word.pronunciations.len());
            for pron in &word.pronunciations {
                let mut entry = prev_ends.clone();
                for (k, &class) in pron.iter().enumerate() {
                    let (first, last) = g.segment(class, Some(w as u32), min_phone_steps, &entry);
                    if w == 0 && k == 0 {
                        g.starts.push(first);
                    }
                    entry = vec![last];
                }
                word_ends.extend(entry);
            }
            let shortest = word.pronunciations.iter().map(Vec::len).min().unwrap_or(0);
            g.min_steps += shortest * min_phone_steps;
            let pause = g.segment(SILENCE, None, 1, &word_ends);
            prev_ends = word_ends;
            prev_ends.push(pause.1);
        }
        g.ends = prev_ends;
        g
    }

    /// The free phone loop: any phone (silence included) after any other, each at least
    /// `min_phone_steps` long; the unconstrained best path the script's path is judged against.
    pub fn phone_loop(classes: usize, min_phone_steps: usize) -> Graph {
        let mut g = Graph::default();
        // Every phone's first state follows every phone's last: the last states are known
        // once the chains are laid out, so the entries are filled in afterwards.
        let chains: Vec<(u32, u32)> = (0..classes as u8)
            .map(|class| g.segment(class, None, min_phone_steps, &[]))
            .collect();
        let ends: Vec<u32> = chains.iter().map(|c| c.1).collect();
        let mut preds = Vec::with_capacity(g.preds.len() + classes * classes);
        let mut states = g.states.clone();
        for (s, state) in states.iter_mut().enumerate() {
            let old = g.preds_of(s).to_vec();
            state.preds_start = preds.len() as u32;
            if chains.iter().any(|c| c.0 as usize == s) {
                preds.extend_from_slice(&ends);
            }
            preds.extend(old);
            state.preds_len = (preds.len() as u32 - state.preds_start) as u8;
        }
        g.states = states;
        g.preds = preds;
        g.starts = chains.iter().map(|c| c.0).collect();
        g.ends = ends;
        g
    }

    /// Appends a chain of `steps` states; returns its first and last state.
    fn segment(&mut self, class: u8, word: Option<u32>, steps: usize, entry: &[u32]) -> (u32, u32) {
        let segment = self.segments.len() as u32;
        self.segments.push(Segment { class, word });
        let first = self.states.len() as u32;
        for k in 0..steps.max(1) {
            let me = self.states.len() as u32;
            let preds_start = self.preds.len() as u32;
            if k == 0 {
                self.preds.extend_from_slice(entry);
            } else {
                self.preds.push(me - 1);
            }
            if k + 1 == steps.max(1) {
                self.preds.push(me);
            }
            let preds_len = (self.preds.len() as u32 - preds_start) as u8;
            self.states.push(State {
                class,
                segment,
                preds_start,
                preds_len,
            });
        }
        (first, self.states.len() as u32 - 1)
    }

    pub fn preds_of(&self, s: usize) -> &[u32] {
        let st = &self.states[s];
        &self.preds[st.preds_start as usize..][..st.preds_len as usize]
    }
}
