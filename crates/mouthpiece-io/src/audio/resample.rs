//! Resampling to the engine's 16 kHz.

use rubato::audioadapter_buffers::direct::InterleavedSlice;
use rubato::{Fft, FixedSync, Resampler};

use super::AudioError;

/// The engine's sample rate.
pub const TARGET_RATE: u32 = 16_000;
/// Lowest accepted source rate: below it, speech loses the bands the features use.
pub const MIN_SOURCE_RATE: u32 = 4_000;
/// Highest accepted source rate; anything above is almost certainly a broken header.
pub const MAX_SOURCE_RATE: u32 = 384_000;

/// Smallest FFT block on the input side: rubato's suggested chunk, long enough for a steep
/// anti-aliasing filter.
const MIN_BLOCK: usize = 1024;

/// Resamples mono `samples` at `rate` Hz to 16 kHz.
///
/// The output has `round(len · 16000 / rate)` samples and output sample 0 is at the time of
/// input sample 0 (the resampler's delay is removed). Returns a copy when `rate` is already
/// 16 kHz.
pub fn resample_to_16k(samples: &[f32], rate: u32) -> Result<Vec<f32>, AudioError> {
    super::checks::check_rate(rate, "input")?;
    resample(samples, rate, "input")
}

/// Output length for `len` input samples: rounded, so a clip's duration is kept to within half
/// an output sample.
pub(crate) fn output_len(len: usize, rate: u32) -> usize {
    output_len_u64(len as u64, rate) as usize
}

/// The input block length to ask rubato for (with `FixedSync::Both` it becomes the FFT size).
///
/// rubato's filter is centred on input sample `floor(n_in / 2)` while it reports (and
/// `process_all` trims) a delay of `floor(n_out / 2)` output samples. The two agree exactly only
/// when both block sizes are even; otherwise the output lags or leads by up to half a sample
/// (0.18 samples at 44.1 kHz, 0.5 at 96 kHz). So the block is a whole, even number of the
/// smallest blocks that fit the ratio.
fn block_len(rate: u32) -> usize {
    let g = gcd(rate, TARGET_RATE);
    let min_in = (rate / g) as usize;
    let blocks = MIN_BLOCK.div_ceil(min_in);
    (blocks + blocks % 2) * min_in
}

fn gcd(mut a: u32, mut b: u32) -> u32 {
    while b != 0 {
        (a, b) = (b, a % b);
    }
    a
}

pub(crate) fn resample(samples: &[f32], rate: u32, name: &str) -> Result<Vec<f32>, AudioError> {
    let mut out = Vec::with_capacity(output_len(samples.len(), rate));
    let mut stream = StreamResampler::new(rate, name)?;
    stream.push(samples, &mut |block| out.extend_from_slice(block))?;
    stream.finish(&mut |block| out.extend_from_slice(block))?;
    Ok(out)
}

/// Block-by-block resampling to 16 kHz whose output is sample for sample what
/// `Resampler::process_all` gives for the whole clip (and so what [`resample_to_16k`] gives):
/// the same synchronous FFT resampler, fed the same fixed blocks, its startup delay dropped, the
/// tail flushed with zeros and cut at [`output_len`]. Memory does not grow with the length.
pub(crate) struct StreamResampler {
    /// `None` at 16 kHz: samples are passed through.
    fft: Option<FftStream>,
    /// Input samples pushed so far.
    pushed: u64,
    /// Output samples delivered so far.
    emitted: u64,
    rate: u32,
}

struct FftStream {
    resampler: Fft<f32>,
    /// One input block; `filled` samples of it are valid.
    block: Vec<f32>,
    filled: usize,
    output: Vec<f32>,
    /// Output samples still to drop (the resampler's delay).
    to_skip: usize,
    name: String,
}

impl StreamResampler {
    pub(crate) fn new(rate: u32, name: &str) -> Result<StreamResampler, AudioError> {
        let fft = if rate == TARGET_RATE {
            None
        } else {
            Some(FftStream::new(rate, name)?)
        };
        Ok(StreamResampler {
            fft,
            pushed: 0,
            emitted: 0,
            rate,
        })
    }

    /// Converts `samples`, handing each converted block to `sink`.
    pub(crate) fn push(
        &mut self,
        mut samples: &[f32],
        sink: &mut dyn FnMut(&[f32]),
    ) -> Result<(), AudioError> {
        self.pushed += samples.len() as u64;
        let Some(fft) = &mut self.fft else {
            self.emitted += samples.len() as u64;
            if !samples.is_empty() {
                sink(samples);
            }
            return Ok(());
        };
        while !samples.is_empty() {
            let take = (fft.block.len() - fft.filled).min(samples.len());
            fft.block[fft.filled..fft.filled + take].copy_from_slice(&samples[..take]);
            fft.filled += take;
            samples = &samples[take..];
            if fft.filled == fft.block.len() {
                self.emitted += fft.process(u64::MAX, sink)?;
            }
        }
        Ok(())
    }

    /// Output samples delivered so far.
    pub(crate) fn emitted(&self) -> u64 {
        self.emitted
    }

    /// Flushes the last block: the output then has [`output_len`] of the input's samples.
    pub(crate) fn finish(&mut self, sink: &mut dyn FnMut(&[f32])) -> Result<(), AudioError> {
        let wanted = output_len_u64(self.pushed, self.rate);
        let Some(fft) = &mut self.fft else {
            return Ok(());
        };
        // rubato's `process_all` zero-pads the last partial block, then feeds blocks of zeros
        // until the output is long enough; the same here.
        while self.emitted < wanted {
            fft.block[fft.filled..].fill(0.0);
            fft.filled = fft.block.len();
            self.emitted += fft.process(wanted - self.emitted, sink)?;
        }
        fft.filled = 0;
        Ok(())
    }
}

impl FftStream {
    fn new(rate: u32, name: &str) -> Result<FftStream, AudioError> {
        // The synchronous FFT resampler: the ratio is fixed, and it is both the fastest and the
        // highest-quality option rubato offers for that case.
        let resampler = Fft::<f32>::new(
            rate as usize,
            TARGET_RATE as usize,
            block_len(rate),
            1,
            FixedSync::Both,
        )
        .map_err(|e| resample_error(name, e.to_string()))?;
        Ok(FftStream {
            block: vec![0.0; resampler.input_frames_next()],
            filled: 0,
            output: vec![0.0; resampler.output_frames_max()],
            to_skip: resampler.output_delay(),
            resampler,
            name: name.to_string(),
        })
    }

    /// Resamples the full block; passes at most `limit` of the new samples (after the delay is
    /// dropped) to `sink` and returns how many it passed.
    fn process(&mut self, limit: u64, sink: &mut dyn FnMut(&[f32])) -> Result<u64, AudioError> {
        let fail = |e: String| resample_error(&self.name, e);
        let frames_out = self.output.len();
        let input = InterleavedSlice::new(&self.block, 1, self.block.len())
            .map_err(|e| fail(e.to_string()))?;
        let mut output = InterleavedSlice::new_mut(&mut self.output, 1, frames_out)
            .map_err(|e| fail(e.to_string()))?;
        let (_, written) = self
            .resampler
            .process_into_buffer(&input, &mut output, None)
            .map_err(|e| fail(e.to_string()))?;
        self.filled = 0;
        let skip = self.to_skip.min(written);
        self.to_skip -= skip;
        let available = (written - skip) as u64;
        let n = available.min(limit) as usize;
        if n > 0 {
            sink(&self.output[skip..skip + n]);
        }
        Ok(n as u64)
    }
}

fn resample_error(name: &str, detail: String) -> AudioError {
    AudioError::Resample {
        name: name.into(),
        detail,
    }
}

fn output_len_u64(len: u64, rate: u32) -> u64 {
    let num = u128::from(len) * u128::from(TARGET_RATE);
    ((num + u128::from(rate) / 2) / u128::from(rate)) as u64
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sine(freq: f64, rate: u32, len: usize) -> Vec<f32> {
        (0..len)
            .map(|k| (2.0 * std::f64::consts::PI * freq * k as f64 / f64::from(rate)).sin() as f32)
            .collect()
    }

    #[test]
    fn lengths_are_rounded() {
        assert_eq!(output_len(44_100, 44_100), 16_000);
        assert_eq!(output_len(3, 44_100), 1);
        assert_eq!(output_len(1, 44_100), 0);
        assert_eq!(output_len(313_110, 44_100), 113_600);
        for &(rate, len) in &[(44_100, 12_345), (48_000, 1), (8_000, 777), (22_050, 5)] {
            let out = resample_to_16k(&vec![0.1; len], rate).unwrap();
            assert_eq!(out.len(), output_len(len, rate), "rate {rate} len {len}");
        }
    }

    /// A 440 Hz tone resampled must match the tone generated at 16 kHz directly, sample for
    /// sample: that checks the delay compensation (a 0.2-sample lag already gives an error of
    /// 0.03) and the gain at once.
    #[test]
    fn tone_is_aligned_and_unchanged() {
        for rate in [8_000, 11_025, 22_050, 44_056, 44_100, 48_000, 96_000] {
            let input = sine(440.0, rate, rate as usize);
            let out = resample_to_16k(&input, rate).unwrap();
            let expected = sine(440.0, TARGET_RATE, out.len());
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
    fn sixteen_khz_is_passed_through() {
        let input = sine(100.0, TARGET_RATE, 100);
        assert_eq!(resample_to_16k(&input, TARGET_RATE).unwrap(), input);
        assert!(resample_to_16k(&[], 44_100).unwrap().is_empty());
    }

    /// The old whole-clip implementation: one `process_all` call, cut to `output_len`.
    fn whole_clip(samples: &[f32], rate: u32) -> Vec<f32> {
        let mut resampler = Fft::<f32>::new(
            rate as usize,
            TARGET_RATE as usize,
            block_len(rate),
            1,
            FixedSync::Both,
        )
        .unwrap();
        let input = InterleavedSlice::new(samples, 1, samples.len()).unwrap();
        let mut out = resampler
            .process_all(&input, samples.len(), None)
            .unwrap()
            .take_data();
        out.resize(output_len(samples.len(), rate), 0.0);
        out
    }

    /// Streaming in blocks of any size gives exactly, bit for bit, what resampling the whole
    /// clip at once gives: the block boundaries of the FFT resampler do not depend on the
    /// caller's.
    #[test]
    fn streaming_is_identical_to_the_whole_clip() {
        for rate in [8_000, 22_050, 44_100, 48_000, 96_000] {
            let block = block_len(rate);
            for len in [1, 2, 100, block - 1, block, block + 1, 3 * block + 17] {
                let input: Vec<f32> = sine(217.0, rate, len)
                    .iter()
                    .enumerate()
                    .map(|(k, x)| x * 0.5 + ((k * 7919) % 13) as f32 * 0.01)
                    .collect();
                let expected = whole_clip(&input, rate);
                for chunk in [1, 7, 160, 441, block, 10 * block] {
                    let mut out = Vec::new();
                    let mut stream = StreamResampler::new(rate, "x").unwrap();
                    for part in input.chunks(chunk) {
                        stream
                            .push(part, &mut |b| out.extend_from_slice(b))
                            .unwrap();
                    }
                    stream.finish(&mut |b| out.extend_from_slice(b)).unwrap();
                    assert_eq!(stream.emitted(), out.len() as u64);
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
            resample_to_16k(&[0.0; 10], 1_000),
            Err(AudioError::BadSampleRate { rate: 1_000, .. })
        ));
    }
}
