//! Checks on decoded samples at the source rate, before anything smooths them; block by block,
//! so a file is checked as it streams.

use mouthpiece_core::resample::{MAX_INPUT_RATE, MIN_INPUT_RATE};

use super::AudioError;

/// Peak below this (−60 dBFS) is reported as silence.
const SILENCE_PEAK: f32 = 0.001;
/// A sample at or above this magnitude counts as clipped.
const CLIP_LEVEL: f32 = 0.999;
/// More than this fraction of clipped samples is reported.
const CLIP_FRACTION: f64 = 0.01;

pub(crate) fn check_rate(rate: u32, name: &str) -> Result<(), AudioError> {
    if (MIN_INPUT_RATE..=MAX_INPUT_RATE).contains(&rate) {
        Ok(())
    } else {
        Err(AudioError::BadSampleRate {
            name: name.into(),
            rate,
        })
    }
}

/// Float samples beyond this magnitude (+60 dBFS) are not audio but broken data: no recorder or
/// mixer writes them, and squared for a level they overflow `f32`.
pub const MAX_SAMPLE: f32 = 1000.0;

/// Rejects NaN, infinities and absurdly large values: one of them poisons every feature frame it
/// touches, and the resampler spreads it over its whole filter length. `first_frame` is the frame
/// index of `interleaved[0]` in the stream, so errors give the position in the file.
pub(crate) fn check_finite(
    interleaved: &[f32],
    channels: usize,
    first_frame: u64,
    rate: u32,
    name: &str,
) -> Result<(), AudioError> {
    let Some(index) = interleaved
        .iter()
        .position(|x| !x.is_finite() || x.abs() > MAX_SAMPLE)
    else {
        return Ok(());
    };
    let channels = channels.max(1);
    let frame = first_frame + (index / channels) as u64;
    let (channel, value) = (index % channels, interleaved[index]);
    let time_s = frame as f64 / f64::from(rate.max(1));
    let frame = usize::try_from(frame).unwrap_or(usize::MAX);
    Err(if value.is_finite() {
        AudioError::OutOfRange {
            name: name.into(),
            frame,
            channel,
            time_s,
            value,
        }
    } else {
        AudioError::NonFinite {
            name: name.into(),
            frame,
            channel,
            time_s,
            value: if value.is_nan() {
                "NaN".into()
            } else if value > 0.0 {
                "inf".into()
            } else {
                "-inf".into()
            },
        }
    })
}

/// A DC offset (mean sample value) at or above this (−40 dBFS) is reported: the engine has no
/// DC filter before its level control, and with the built-in model an offset of 0.01 on the
/// `austen-0870` clip already changed 8.8% of the frames (0.1: 30%).
const DC_OFFSET: f64 = 0.01;

/// Level statistics gathered block by block over the interleaved samples at the source rate.
#[derive(Debug, Default)]
pub(crate) struct LevelStats {
    peak: f32,
    clipped: u64,
    count: u64,
    sum: f64,
}

impl LevelStats {
    pub(crate) fn add(&mut self, interleaved: &[f32]) {
        for &x in interleaved {
            let a = x.abs();
            self.peak = self.peak.max(a);
            self.clipped += u64::from(a >= CLIP_LEVEL);
            self.sum += f64::from(x);
        }
        self.count += interleaved.len() as u64;
    }

    /// The peak is under −60 dBFS: nothing in the file is audible speech.
    pub(crate) fn is_silent(&self) -> bool {
        self.count > 0 && self.peak < SILENCE_PEAK
    }

    /// Warnings for audio that decodes but is unlikely to be what the user meant to animate.
    pub(crate) fn warnings(&self, name: &str) -> Vec<String> {
        let mut warnings = Vec::new();
        if self.count == 0 {
            return warnings;
        }
        if self.is_silent() {
            let level = if self.peak > 0.0 {
                format!("peak {:.1} dBFS", 20.0 * self.peak.log10())
            } else {
                "digital silence".into()
            };
            warnings.push(format!(
                "{name}: the audio is silent or nearly so ({level}); the mouth will stay at rest"
            ));
        }
        let fraction = self.clipped as f64 / self.count as f64;
        if fraction > CLIP_FRACTION {
            warnings.push(format!(
                "{name}: heavy clipping ({:.1}% of samples at full scale); lip sync may be less \
                 accurate",
                100.0 * fraction
            ));
        }
        let mean = self.sum / self.count as f64;
        if mean.abs() >= DC_OFFSET {
            warnings.push(format!(
                "{name}: DC offset of {mean:+.3} (the mean sample value, {:.0} dBFS); lip sync may \
                 be less accurate: remove it with a high-pass filter (e.g. `sox IN OUT highpass 10`)",
                // `+ 0.0` turns a rounded −0 into 0.
                (20.0 * mean.abs().log10()).round() + 0.0
            ));
        }
        warnings
    }
}

/// [`LevelStats`] of one buffer.
#[cfg(test)]
fn level_warnings(interleaved: &[f32], name: &str) -> Vec<String> {
    let mut stats = LevelStats::default();
    stats.add(interleaved);
    stats.warnings(name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn first_non_finite_sample_is_located() {
        let samples = [0.0, 0.1, 0.2, f32::NEG_INFINITY, f32::NAN, 0.0];
        match check_finite(&samples, 2, 0, 1000, "x.wav") {
            Err(AudioError::NonFinite {
                frame,
                channel,
                time_s,
                value,
                ..
            }) => {
                assert_eq!((frame, channel, value.as_str()), (1, 1, "-inf"));
                assert!((time_s - 0.001).abs() < 1e-12);
            }
            other => panic!("unexpected {other:?}"),
        }
        assert!(check_finite(&[0.0, 1.0, -MAX_SAMPLE], 1, 0, 16000, "x").is_ok());
        // The position counts from the block's first frame.
        match check_finite(&[0.0, 1e30], 1, 16_000, 16_000, "y.wav") {
            Err(AudioError::OutOfRange { frame, time_s, .. }) => {
                assert_eq!(frame, 16_001);
                assert!((time_s - 16_001.0 / 16_000.0).abs() < 1e-12);
            }
            other => panic!("unexpected {other:?}"),
        }
    }

    #[test]
    fn silence_and_clipping_are_warnings() {
        let quiet = vec![0.0005f32; 1000];
        let w = level_warnings(&quiet, "q.wav");
        assert_eq!(w.len(), 1);
        assert!(
            w[0].contains("q.wav") && w[0].contains("-66.0 dBFS"),
            "{w:?}"
        );

        let mut loud: Vec<f32> = (0..1000).map(|k| (k as f32 * 0.1).sin() * 0.5).collect();
        // Clipped on both sides, so that the clipping adds no DC offset.
        loud[..10].fill(1.0);
        loud[10..20].fill(-1.0);
        let w = level_warnings(&loud, "l.wav");
        assert_eq!(w.len(), 1);
        assert!(w[0].contains("clipping") && w[0].contains("2.0%"), "{w:?}");

        loud[..10].fill(0.9);
        loud[10..20].fill(-0.9);
        assert!(level_warnings(&loud, "l.wav").is_empty());
    }

    #[test]
    fn dc_offset_is_a_warning() {
        let tone: Vec<f32> = (0..1000).map(|k| (k as f32 * 0.1).sin() * 0.3).collect();
        assert!(level_warnings(&tone, "t.wav").is_empty());
        let shifted: Vec<f32> = tone.iter().map(|x| x - 0.2).collect();
        let w = level_warnings(&shifted, "d.wav");
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("d.wav: DC offset of -0.2"), "{w:?}");
        // Split into blocks, the statistics are the same.
        let mut stats = LevelStats::default();
        for block in shifted.chunks(7) {
            stats.add(block);
        }
        assert_eq!(stats.warnings("d.wav"), w);
    }

    #[test]
    fn rate_limits() {
        assert!(check_rate(0, "x").is_err());
        assert!(check_rate(3999, "x").is_err());
        assert!(check_rate(4000, "x").is_ok());
        assert!(check_rate(384_000, "x").is_ok());
        assert!(check_rate(384_001, "x").is_err());
    }
}
