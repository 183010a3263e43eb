//! Sample-rate conversion: the one resampler of the microphone path (inside [`LipSync`]) and the
//! file path (`mouthpiece-io`), rubato's synchronous FFT resampler fed fixed blocks.
//!
//! Input is gathered into blocks of [`block_len`] samples (about 10 ms), so the resampler sees
//! the same blocks whatever the caller's chunking; the resampler's delay is dropped from the
//! start of its output, so output sample 0 is at the time of input sample 0. Both paths use the
//! same block length, which is why a microphone and a file give identical samples for the same
//! audio; only the file path [flushes](BlockResampler::finish) its tail.
//!
//! [`LipSync`]: crate::LipSync

use rubato::audioadapter_buffers::direct::InterleavedSlice;
use rubato::{Fft, FixedSync, Resampler};

/// Lowest accepted input rate: below it, speech loses the bands the features use.
pub const MIN_INPUT_RATE: u32 = 4_000;
/// Highest accepted input rate; anything above is almost certainly a broken header.
pub const MAX_INPUT_RATE: u32 = 384_000;

/// The shortest block the resampler is given, as a fraction of a second of input: 10 ms, an
/// audio callback's usual size. A microphone's sample waits up to a block for its block to fill
/// and half a block in the filter, so the block is the resampler's latency: a performer's
/// latency matters more than the steeper filter of a longer block (rubato suggests 1024 samples,
/// which cost 32 ms at 48 kHz and 60 ms at 44.1 kHz).
const MIN_BLOCK_PER_SECOND: u32 = 100;

/// Why a rate cannot be converted.
#[derive(Debug, thiserror::Error)]
pub enum ResampleError {
    #[error(
        "unsupported input sample rate {0} Hz (expected {MIN_INPUT_RATE}–{MAX_INPUT_RATE} Hz)"
    )]
    /// The input rate is outside [`MIN_INPUT_RATE`]..=[`MAX_INPUT_RATE`].
    Rate(u32),
    /// rubato refused the conversion.
    #[error("cannot resample {from} Hz to {to} Hz: {reason}")]
    Construction {
        /// The input rate.
        from: u32,
        /// The output rate.
        to: u32,
        /// rubato's reason.
        reason: String,
    },
}

/// Samples beyond ±16 (24 dB over full scale; no real input comes near) are clipped there.
const SAMPLE_LIMIT: f32 = 16.0;

/// Non-finite samples would spread through the FFT to their neighbours, and huge finite ones
/// overflow it (the fuzzer found a panic inside rubato from values near `f32::MAX`). The
/// conditioner reads non-finite samples as silence, so do the same here.
fn sanitize(x: f32) -> f32 {
    if x.is_finite() {
        x.clamp(-SAMPLE_LIMIT, SAMPLE_LIMIT)
    } else {
        0.0
    }
}

/// The block length, in input samples, for converting `from` Hz to `to` Hz: the shortest whole,
/// even number of the smallest blocks that fit the ratio lasting at least 10 ms (48 kHz: 480
/// samples → 160; 44.1 kHz: 882 → 320, as 441 → 160 is odd).
pub fn block_len(from: u32, to: u32) -> usize {
    even_block_len(from, to, from.div_ceil(MIN_BLOCK_PER_SECOND) as usize)
}

/// A whole, even number of the smallest blocks that fit the ratio, at least `min_block` long.
///
/// rubato's filter is centred on input sample `floor(n_in / 2)` while it reports (and we trim) a
/// delay of `floor(n_out / 2)` output samples. The two agree exactly only when both block sizes
/// are even; otherwise the output lags or leads by up to half a sample (0.18 samples for 441-
/// sample blocks at 44.1 kHz, 0.5 at 96 kHz).
fn even_block_len(from: u32, to: u32, min_block: usize) -> usize {
    let g = gcd(from, to);
    let min_in = (from / g) as usize;
    let blocks = min_block.max(1).div_ceil(min_in);
    (blocks + blocks % 2) * min_in
}

fn gcd(mut a: u32, mut b: u32) -> u32 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

/// Output length for `len` input samples: rounded, so a clip's duration is kept to within half
/// an output sample.
pub fn output_len(len: u64, from: u32, to: u32) -> u64 {
    let num = u128::from(len) * u128::from(to);
    ((num + u128::from(from) / 2) / u128::from(from)) as u64
}

/// Resamples a whole clip (`from` Hz to `to` Hz): [`output_len`] samples, flushed, aligned.
/// Returns a copy when the rates are equal.
pub fn resample(samples: &[f32], from: u32, to: u32) -> Result<Vec<f32>, ResampleError> {
    let mut out = Vec::with_capacity(output_len(samples.len() as u64, from, to) as usize);
    let mut resampler = BlockResampler::new(from, to)?;
    resampler.push(samples, &mut |block| out.extend_from_slice(block));
    resampler.finish(&mut |block| out.extend_from_slice(block));
    Ok(out)
}

/// Block-by-block conversion of mono audio whose output does not depend on how the input is
/// chunked; memory does not grow with the length, and after construction nothing allocates.
pub struct BlockResampler {
    /// `None` when the rates are equal: samples are passed through.
    fft: Option<FftBlocks>,
    from: u32,
    to: u32,
    /// Input samples pushed since the start or the last reset.
    pushed: u64,
    /// Output samples delivered since the start or the last reset.
    emitted: u64,
}

struct FftBlocks {
    resampler: Fft<f32>,
    /// One input block; `filled` samples of it are valid.
    block: Vec<f32>,
    filled: usize,
    output: Vec<f32>,
    /// Output samples still to drop (the resampler's delay).
    to_skip: usize,
}

impl BlockResampler {
    /// A resampler from `from` Hz to `to` Hz whose blocks are [`block_len`]`(from, to)` long.
    pub fn new(from: u32, to: u32) -> Result<Self, ResampleError> {
        if !(MIN_INPUT_RATE..=MAX_INPUT_RATE).contains(&from) {
            return Err(ResampleError::Rate(from));
        }
        let fft = if from == to {
            None
        } else {
            Some(FftBlocks::new(from, to, block_len(from, to))?)
        };
        Ok(BlockResampler {
            fft,
            from,
            to,
            pushed: 0,
            emitted: 0,
        })
    }

    /// Delay between a sample's arrival and its converted sample's delivery, in ms: the
    /// resampler's filter delay plus up to one block of buffering.
    pub fn delay_ms(&self) -> f64 {
        self.fft.as_ref().map_or(0.0, |f| {
            1000.0 * f.resampler.output_delay() as f64 / f64::from(self.to)
                + 1000.0 * f.block.len() as f64 / f64::from(self.from)
        })
    }

    /// Converts `samples`, handing each block of converted samples to `sink`.
    pub fn push(&mut self, mut samples: &[f32], sink: &mut dyn FnMut(&[f32])) {
        self.pushed += samples.len() as u64;
        let Some(fft) = &mut self.fft else {
            self.emitted += samples.len() as u64;
            if !samples.is_empty() {
                sink(samples);
            }
            return;
        };
        while !samples.is_empty() {
            let take = (fft.block.len() - fft.filled).min(samples.len());
            for (dst, &x) in fft.block[fft.filled..].iter_mut().zip(&samples[..take]) {
                *dst = sanitize(x);
            }
            fft.filled += take;
            samples = &samples[take..];
            if fft.filled == fft.block.len() {
                self.emitted += fft.process(u64::MAX, sink);
            }
        }
    }

    /// Output samples delivered since the start or the last reset.
    pub fn emitted(&self) -> u64 {
        self.emitted
    }

    /// Ends a clip: flushes the last block, so that the output has [`output_len`] of the input's
    /// samples in all, returns that count and starts over. (A live stream never ends this way:
    /// the engine feeds it silence instead.)
    pub fn finish(&mut self, sink: &mut dyn FnMut(&[f32])) -> u64 {
        let wanted = output_len(self.pushed, self.from, self.to);
        if let Some(fft) = &mut self.fft {
            // rubato's `process_all` zero-pads the last partial block, then feeds blocks of zeros
            // until the output is long enough; the same here.
            while self.emitted < wanted {
                fft.block[fft.filled..].fill(0.0);
                fft.filled = fft.block.len();
                self.emitted += fft.process(wanted - self.emitted, sink);
            }
        }
        let emitted = self.emitted;
        self.reset();
        emitted
    }

    /// Forgets the stream so far.
    pub fn reset(&mut self) {
        self.pushed = 0;
        self.emitted = 0;
        if let Some(fft) = &mut self.fft {
            fft.resampler.reset();
            fft.filled = 0;
            fft.to_skip = fft.resampler.output_delay();
        }
    }
}

impl FftBlocks {
    fn new(from: u32, to: u32, block: usize) -> Result<FftBlocks, ResampleError> {
        // The synchronous FFT resampler: the ratio is fixed, and it is both the fastest and the
        // highest-quality option rubato offers for that case.
        let resampler = Fft::<f32>::new(from as usize, to as usize, block, 1, FixedSync::Both)
            .map_err(|e| ResampleError::Construction {
                from,
                to,
                reason: e.to_string(),
            })?;
        Ok(FftBlocks {
            block: vec![0.0; resampler.input_frames_next()],
            filled: 0,
            output: vec![0.0; resampler.output_frames_max()],
            to_skip: resampler.output_delay(),
            resampler,
        })
    }

    /// Resamples the full block; passes at most `limit` of the new samples (after the delay is
    /// dropped) to `sink` and returns how many it passed.
    fn process(&mut self, limit: u64, sink: &mut dyn FnMut(&[f32])) -> u64 {
        let frames_out = self.output.len();
        // The buffers are sized by the resampler itself at construction and the samples are
        // sanitized, so rubato has nothing left to refuse.
        let input = InterleavedSlice::new(&self.block, 1, self.block.len())
            .expect("the block has the resampler's input size");
        let mut output = InterleavedSlice::new_mut(&mut self.output, 1, frames_out)
            .expect("the output buffer has the resampler's maximum output size");
        let (_, written) = self
            .resampler
            .process_into_buffer(&input, &mut output, None)
            .expect("buffer sizes are fixed at construction");
        self.filled = 0;
        let skip = self.to_skip.min(written);
        self.to_skip -= skip;
        let n = ((written - skip) as u64).min(limit) as usize;
        if n > 0 {
            sink(&self.output[skip..skip + n]);
        }
        n as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TO: u32 = 16_000;

    fn sine(freq: f64, rate: u32, len: usize) -> Vec<f32> {
        (0..len)
            .map(|k| (2.0 * std::f64::consts::PI * freq * k as f64 / f64::from(rate)).sin() as f32)
            .collect()
    }

    #[test]
    fn blocks_are_even_on_both_sides() {
        for from in [8_000, 11_025, 22_050, 44_056, 44_100, 48_000, 96_000] {
            for min_block in [1, 160, 441, 1024, from as usize / 100] {
                let n_in = even_block_len(from, TO, min_block);
                let n_out = n_in * TO as usize / from as usize;
                assert!(n_in >= min_block, "{from} Hz: {n_in} < {min_block}");
                assert_eq!(n_out * from as usize, n_in * TO as usize, "{from} Hz");
                assert!(
                    n_in % 2 == 0 && n_out % 2 == 0,
                    "{from} Hz: {n_in} → {n_out}"
                );
            }
        }
        assert_eq!(block_len(48_000, TO), 480);
        assert_eq!(block_len(44_100, TO), 882);
        assert_eq!(block_len(96_000, TO), 960);
        assert_eq!(block_len(8_000, TO), 80);
    }

    /// The delays docs/live.md states: a block of buffering plus half a block of filter.
    #[test]
    fn delays_are_a_block_and_a_half() {
        let delay = |from| BlockResampler::new(from, TO).unwrap().delay_ms();
        assert!((delay(48_000) - 15.0).abs() < 1e-9, "{}", delay(48_000));
        assert!((delay(44_100) - 30.0).abs() < 1e-9, "{}", delay(44_100));
        assert!((delay(96_000) - 15.0).abs() < 1e-9, "{}", delay(96_000));
    }

    #[test]
    fn lengths_are_rounded() {
        assert_eq!(output_len(44_100, 44_100, TO), 16_000);
        assert_eq!(output_len(3, 44_100, TO), 1);
        assert_eq!(output_len(1, 44_100, TO), 0);
        assert_eq!(output_len(313_110, 44_100, TO), 113_600);
        for &(rate, len) in &[(44_100, 12_345), (48_000, 1), (8_000, 777), (22_050, 5)] {
            let out = resample(&vec![0.1; len], rate, TO).unwrap();
            assert_eq!(
                out.len() as u64,
                output_len(len as u64, rate, TO),
                "{rate} {len}"
            );
        }
    }

    /// A 440 Hz tone resampled must match the tone generated at 16 kHz directly, sample for
    /// sample: that checks the delay compensation (a 0.2-sample lag already gives an error of
    /// 0.03) and the gain at once.
    #[test]
    fn tone_is_aligned_and_unchanged() {
        for rate in [8_000, 11_025, 22_050, 44_056, 44_100, 48_000, 96_000] {
            let input = sine(440.0, rate, rate as usize);
            let out = resample(&input, rate, TO).unwrap();
            let expected = sine(440.0, TO, out.len());
            // Skip the ends, where the band-limited filter sees the clip's edges.
            let err = out[400..out.len() - 400]
                .iter()
                .zip(&expected[400..])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0f32, f32::max);
            assert!(err < 1e-4, "rate {rate}: max error {err}");
        }
    }

    #[test]
    fn equal_rates_pass_through() {
        let input = sine(100.0, TO, 100);
        assert_eq!(resample(&input, TO, TO).unwrap(), input);
        assert!(resample(&[], 44_100, TO).unwrap().is_empty());
        assert_eq!(BlockResampler::new(TO, TO).unwrap().delay_ms(), 0.0);
    }

    /// The whole-clip reference: one `process_all` call, cut to `output_len`.
    fn whole_clip(samples: &[f32], rate: u32) -> Vec<f32> {
        let block = block_len(rate, TO);
        let mut resampler =
            Fft::<f32>::new(rate as usize, TO as usize, block, 1, FixedSync::Both).unwrap();
        let input = InterleavedSlice::new(samples, 1, samples.len()).unwrap();
        let mut out = resampler
            .process_all(&input, samples.len(), None)
            .unwrap()
            .take_data();
        out.resize(output_len(samples.len() as u64, rate, TO) as usize, 0.0);
        out
    }

    /// Pushing in chunks of any size gives exactly, bit for bit, what resampling the whole clip
    /// at once gives: the resampler's block boundaries do not depend on the caller's.
    #[test]
    fn chunked_is_identical_to_the_whole_clip() {
        for rate in [8_000, 22_050, 44_100, 48_000, 96_000] {
            let block = block_len(rate, TO);
            for len in [1, 2, 100, block - 1, block, block + 1, 3 * block + 17] {
                let input: Vec<f32> = sine(217.0, rate, len)
                    .iter()
                    .enumerate()
                    .map(|(k, x)| x * 0.5 + ((k * 7919) % 13) as f32 * 0.01)
                    .collect();
                let expected = whole_clip(&input, rate);
                let mut resampler = BlockResampler::new(rate, TO).unwrap();
                for chunk in [1, 7, 160, 441, block, 10 * block] {
                    let mut out = Vec::new();
                    for part in input.chunks(chunk) {
                        resampler.push(part, &mut |b| out.extend_from_slice(b));
                    }
                    assert_eq!(resampler.emitted(), out.len() as u64);
                    let total = resampler.finish(&mut |b| out.extend_from_slice(b));
                    assert_eq!(total, out.len() as u64);
                    assert!(
                        out == expected,
                        "rate {rate} len {len} chunk {chunk}: {} vs {} samples",
                        out.len(),
                        expected.len()
                    );
                }
            }
        }
    }

    #[test]
    fn absurd_rates_are_rejected() {
        assert!(matches!(
            BlockResampler::new(1_000, TO),
            Err(ResampleError::Rate(1_000))
        ));
        assert!(resample(&[0.0; 10], 400_000, TO).is_err());
    }

    #[test]
    fn wild_samples_do_not_reach_the_fft() {
        let input = [f32::NAN, f32::MAX, f32::NEG_INFINITY, -f32::MAX, 0.5];
        let out = resample(&input.repeat(1000), 44_100, TO).unwrap();
        assert!(out
            .iter()
            .all(|x| x.is_finite() && x.abs() <= 2.0 * SAMPLE_LIMIT));
    }
}
