//! The rule animator: phone intervals to a viseme track (`shared/reference/visemes.md`, "From
//! phone intervals to a viseme track"). This is how forced-aligned phones become reference and
//! training tracks; it is a consistent stand-in for an animator, not hand animation.

use crate::phones::{phone_sequence_visemes, UnknownPhone};
use crate::viseme::Viseme;

/// One labelled phone interval, in seconds.
#[derive(Debug, Clone, PartialEq)]
pub struct PhoneInterval {
    /// Start, in seconds.
    pub start: f64,
    /// End, in seconds.
    pub end: f64,
    /// The phone (CMUdict, stress digits allowed) or an empty or silence label.
    pub label: String,
}

/// A named rule set on top of the reference rules.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum AnimatorStyle {
    /// The reference: no viseme shown for a single frame.
    #[default]
    Default,
    /// Fewer, longer shapes: runs shorter than 3 frames merge into a neighbour, and pauses under
    /// 200 ms between speech keep the previous viseme instead of going to rest.
    Smooth,
}

impl AnimatorStyle {
    /// The style's name on the command line and in metadata.
    pub fn id(self) -> &'static str {
        match self {
            AnimatorStyle::Default => "default",
            AnimatorStyle::Smooth => "smooth",
        }
    }

    fn min_run(self) -> usize {
        match self {
            AnimatorStyle::Default => 2,
            AnimatorStyle::Smooth => 3,
        }
    }
}

impl std::str::FromStr for AnimatorStyle {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "default" => Ok(AnimatorStyle::Default),
            "smooth" => Ok(AnimatorStyle::Smooth),
            _ => Err(format!(
                "unknown animator style {s:?} (expected default or smooth)"
            )),
        }
    }
}

/// A viseme per output frame at a fixed frame rate.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct VisemeTrack {
    /// Frames per second.
    pub fps: u32,
    /// One viseme per frame, from frame 0.
    pub frames: Vec<Viseme>,
}

impl VisemeTrack {
    /// The 100 Hz training target: each 10 ms step takes the frame containing its centre; steps
    /// past the end of the track are at rest.
    pub fn upsample_to_steps(&self, steps: usize) -> Vec<Viseme> {
        (0..steps)
            .map(|t| {
                let k = ((2 * t + 1) * self.fps as usize) / 200;
                self.frames.get(k).copied().unwrap_or(Viseme::REST)
            })
            .collect()
    }
}

/// Builds the track of `intervals` (sorted, contiguous) at `fps` frames per second.
pub fn animate(
    intervals: &[PhoneInterval],
    fps: u32,
    style: AnimatorStyle,
) -> Result<VisemeTrack, UnknownPhone> {
    let duration = intervals.last().map_or(0.0, |i| i.end);
    let n = (duration * fps as f64) as usize;
    Ok(VisemeTrack {
        fps,
        frames: animate_frames(intervals, n, fps as f64, style)?,
    })
}

/// The visemes of `frame_count` frames at `fps` (any rate: NTSC ones too) for `intervals`
/// (sorted, contiguous): each frame shows the phone under its centre, frames past the last
/// interval its viseme, and no interval at all is rest. [`animate`] with as many frames as
/// the intervals cover.
pub fn animate_frames(
    intervals: &[PhoneInterval],
    frame_count: usize,
    fps: f64,
    style: AnimatorStyle,
) -> Result<Vec<Viseme>, UnknownPhone> {
    let labels: Vec<&str> = intervals.iter().map(|i| i.label.as_str()).collect();
    let mut visemes = phone_sequence_visemes(&labels)?;
    if visemes.is_empty() {
        return Ok(vec![Viseme::REST; frame_count]);
    }
    if style == AnimatorStyle::Smooth {
        bridge_short_pauses(intervals, &mut visemes, 0.2);
    }
    let mut frames = Vec::with_capacity(frame_count);
    let mut j = 0;
    for k in 0..frame_count {
        let centre = (k as f64 + 0.5) / fps;
        while j + 1 < intervals.len() && intervals[j].end <= centre {
            j += 1;
        }
        frames.push(visemes[j]);
    }
    Ok(merge_short_runs(&frames, style.min_run()))
}

/// Pauses between two spoken phones that are shorter than `max_s` keep the viseme before them.
fn bridge_short_pauses(intervals: &[PhoneInterval], visemes: &mut [Viseme], max_s: f64) {
    for i in 1..visemes.len().saturating_sub(1) {
        let pause = visemes[i] == Viseme::REST && intervals[i].end - intervals[i].start < max_s;
        if pause && visemes[i - 1] != Viseme::REST && visemes[i + 1] != Viseme::REST {
            visemes[i] = visemes[i - 1];
        }
    }
}

/// Runs shorter than `min_run` frames take the viseme shown before them (the first run of a
/// clip takes the next run's), exactly as the reference scorer does for single frames.
pub fn merge_short_runs(frames: &[Viseme], min_run: usize) -> Vec<Viseme> {
    let runs = run_lengths(frames);
    let mut out: Vec<Viseme> = Vec::with_capacity(frames.len());
    for (i, &(v, len)) in runs.iter().enumerate() {
        let v = if len < min_run && runs.len() > 1 {
            out.last().copied().unwrap_or_else(|| runs[i + 1].0)
        } else {
            v
        };
        out.extend(std::iter::repeat_n(v, len));
    }
    out
}

/// (viseme, length) for each run of equal frames.
pub fn run_lengths(frames: &[Viseme]) -> Vec<(Viseme, usize)> {
    let mut runs: Vec<(Viseme, usize)> = Vec::new();
    for &v in frames {
        match runs.last_mut() {
            Some((last, len)) if *last == v => *len += 1,
            _ => runs.push((v, 1)),
        }
    }
    runs
}

#[cfg(test)]
mod tests {
    use super::*;
    use Viseme::*;

    fn ivs(spec: &[(f64, f64, &str)]) -> Vec<PhoneInterval> {
        spec.iter()
            .map(|&(start, end, label)| PhoneInterval {
                start,
                end,
                label: label.into(),
            })
            .collect()
    }

    #[test]
    fn frame_takes_interval_containing_its_centre() {
        // At 24 fps frame centres are 1/48, 3/48, 5/48 … s.
        let track = animate(
            &ivs(&[(0.0, 0.1, ""), (0.1, 0.2, "AA1"), (0.2, 0.25, "M")]),
            24,
            AnimatorStyle::Default,
        )
        .unwrap();
        // Centres: .021 .062 .104 .146 .188 .229 → N N Ah Ah Ah M; the lone M takes Ah.
        assert_eq!(track.frames, [Neutral, Neutral, Ah, Ah, Ah, Ah]);
    }

    #[test]
    fn single_frame_runs_take_previous_and_first_takes_next() {
        assert_eq!(
            merge_short_runs(&[S, M, M, D, Ah, Ah, L], 2),
            [M, M, M, M, Ah, Ah, Ah]
        );
    }

    #[test]
    fn smooth_style_merges_two_frame_runs_and_bridges_pauses() {
        assert_eq!(
            merge_short_runs(&[M, M, M, D, D, Ah, Ah, Ah], 3),
            [M, M, M, M, M, Ah, Ah, Ah]
        );
        let phones = ivs(&[(0.0, 0.3, "AA"), (0.3, 0.45, "sp"), (0.45, 0.8, "M")]);
        let smooth = animate(&phones, 24, AnimatorStyle::Smooth).unwrap();
        assert!(!smooth.frames.contains(&Neutral));
        let default = animate(&phones, 24, AnimatorStyle::Default).unwrap();
        assert!(default.frames.contains(&Neutral));
    }

    #[test]
    fn upsampling_takes_frame_containing_step_centre() {
        let track = VisemeTrack {
            fps: 24,
            frames: vec![Ah, M],
        };
        // Step centres 5, 15 … 95 ms; frame 0 is [0, 41.7) ms, frame 1 [41.7, 83.3) ms.
        let steps = track.upsample_to_steps(10);
        assert_eq!(steps, [Ah, Ah, Ah, Ah, M, M, M, M, Neutral, Neutral]);
    }

    #[test]
    fn frames_at_any_rate_and_past_the_phones() {
        let phones = ivs(&[(0.0, 0.1, "AA1"), (0.1, 0.2, "M"), (0.2, 0.3, "")]);
        let at_24 = animate(&phones, 24, AnimatorStyle::Default).unwrap().frames;
        assert_eq!(
            animate_frames(&phones, at_24.len(), 24.0, AnimatorStyle::Default).unwrap(),
            at_24
        );
        // 29.97 fps: centres 16.7, 50.1, 83.4, 116.8 … ms; past 0.3 s the last phone (rest).
        let ntsc = animate_frames(&phones, 12, 30_000.0 / 1001.0, AnimatorStyle::Default).unwrap();
        assert_eq!(ntsc[..3], [Ah, Ah, Ah]);
        assert_eq!(ntsc[3..6], [M, M, M]);
        assert!(ntsc[9..].iter().all(|&v| v == Neutral));
        assert_eq!(
            animate_frames(&[], 3, 24.0, AnimatorStyle::Default).unwrap(),
            [Neutral; 3]
        );
    }

    #[test]
    fn unknown_phone_fails() {
        assert!(animate(&ivs(&[(0.0, 1.0, "XX")]), 24, AnimatorStyle::Default).is_err());
    }
}
