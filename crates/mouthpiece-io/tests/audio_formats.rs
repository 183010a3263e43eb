//! Sample formats, rates and damaged streams, on WAV files made in memory.

mod common;

use common::{assert_one_warning, audio_fixture};
use mouthpiece_io::audio::{decode_audio, decode_reader, load_audio, AudioError};

const RATE: u32 = 16_000;

/// A minimal RIFF/WAVE file: `tag` 1 is integer PCM, 3 is IEEE float.
fn wav(tag: u16, channels: u16, rate: u32, bits: u16, data: &[u8]) -> Vec<u8> {
    let block = channels * bits / 8;
    let mut fmt = Vec::new();
    fmt.extend(tag.to_le_bytes());
    fmt.extend(channels.to_le_bytes());
    fmt.extend(rate.to_le_bytes());
    fmt.extend((rate * u32::from(block)).to_le_bytes());
    fmt.extend(block.to_le_bytes());
    fmt.extend(bits.to_le_bytes());
    let mut body = b"WAVE".to_vec();
    for (id, chunk) in [(b"fmt ", &fmt[..]), (b"data", data)] {
        body.extend(id);
        body.extend((chunk.len() as u32).to_le_bytes());
        body.extend(chunk);
    }
    let mut out = b"RIFF".to_vec();
    out.extend((body.len() as u32).to_le_bytes());
    out.extend(body);
    out
}

fn tone(len: usize) -> Vec<f64> {
    (0..len)
        .map(|k| 0.5 * (2.0 * std::f64::consts::PI * 440.0 * k as f64 / f64::from(RATE)).sin())
        .collect()
}

/// (name, format tag, bits, encoder, tolerance).
type Encoding = (&'static str, u16, u16, fn(f64) -> Vec<u8>, f32);

const ENCODINGS: [Encoding; 6] = [
    (
        "u8",
        1,
        8,
        |x| vec![(128.0 + x * 127.0).round() as u8],
        1.0 / 127.0,
    ),
    (
        "s16",
        1,
        16,
        |x| ((x * 32767.0).round() as i16).to_le_bytes().to_vec(),
        1e-4,
    ),
    (
        "s24",
        1,
        24,
        |x| ((x * 8_388_607.0).round() as i32).to_le_bytes()[..3].to_vec(),
        1e-6,
    ),
    (
        "s32",
        1,
        32,
        |x| {
            ((x * 2_147_483_647.0).round() as i32)
                .to_le_bytes()
                .to_vec()
        },
        1e-6,
    ),
    ("f32", 3, 32, |x| (x as f32).to_le_bytes().to_vec(), 1e-7),
    ("f64", 3, 64, |x| x.to_le_bytes().to_vec(), 1e-7),
];

#[test]
fn every_sample_format_decodes_to_the_same_tone() {
    let reference = tone(4000);
    for (label, tag, bits, encode, tol) in ENCODINGS {
        let data: Vec<u8> = reference.iter().flat_map(|&x| encode(x)).collect();
        let a = decode_audio(&wav(tag, 1, RATE, bits, &data), Some("wav"), label)
            .unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(a.samples.len(), reference.len(), "{label}");
        let err = a
            .samples
            .iter()
            .zip(&reference)
            .map(|(&y, &x)| (y - x as f32).abs())
            .fold(0.0f32, f32::max);
        assert!(err <= tol, "{label}: max error {err}");
        assert!(a.warnings.is_empty(), "{label}: {:?}", a.warnings);
    }
}

#[test]
fn infinity_in_a_float_file_is_an_error() {
    let mut samples = tone(1000);
    samples[600] = f64::NEG_INFINITY;
    let data: Vec<u8> = samples.iter().flat_map(|x| x.to_le_bytes()).collect();
    let err = decode_audio(&wav(3, 1, RATE, 64, &data), None, "inf.wav").unwrap_err();
    assert!(
        matches!(&err, AudioError::NonFinite { frame: 600, value, .. } if value == "-inf"),
        "{err:?}"
    );
    assert!(
        err.to_string().contains("inf.wav: sample 600 (at 0.0375 s"),
        "{err}"
    );
}

#[test]
fn absurd_sample_rates_are_errors() {
    let data = vec![0u8; 200];
    for rate in [0, 2_000, 3_999, 500_000] {
        let err = decode_audio(&wav(1, 1, rate, 16, &data), None, "r.wav").unwrap_err();
        assert!(
            matches!(err, AudioError::BadSampleRate { rate: r, .. } if r == rate),
            "{err:?}"
        );
        assert!(
            err.to_string().contains("r.wav: unusable sample rate"),
            "{err}"
        );
    }
    for rate in [4_000, 8_000, 384_000] {
        let data = vec![0u8; 2 * rate as usize / 100];
        let a = decode_audio(&wav(1, 1, rate, 16, &data), None, "r.wav").unwrap();
        assert_eq!(a.samples.len(), 160, "rate {rate}");
    }
}

#[test]
fn clipping_is_a_warning() {
    let loud: Vec<u8> = tone(4000)
        .iter()
        .flat_map(|&x| (((x * 4.0).clamp(-1.0, 1.0) * 32767.0) as i16).to_le_bytes())
        .collect();
    let a = decode_audio(&wav(1, 1, RATE, 16, &loud), None, "loud.wav").unwrap();
    assert_one_warning(&a, "loud.wav: heavy clipping");
}

#[test]
fn header_promising_audio_with_no_data_is_corrupt() {
    let mut file = wav(1, 1, RATE, 16, &[0u8; 3200]);
    file.truncate(file.len() - 3200);
    let err = decode_audio(&file, None, "h.wav").unwrap_err();
    assert!(matches!(err, AudioError::Corrupt { .. }), "{err:?}");
    assert!(err.to_string().contains("promises 0.100 s"), "{err}");
}

#[test]
fn mp3_with_a_header_but_no_decodable_frames_is_corrupt() {
    let mp3 = std::fs::read(audio_fixture("clip.mp3")).unwrap();
    let mut broken = mp3[..420].to_vec();
    broken.extend((0..30_000u32).map(|k| (k.wrapping_mul(2_654_435_761) >> 13) as u8));
    let err = decode_audio(&broken, Some("mp3"), "b.mp3").unwrap_err();
    assert!(matches!(err, AudioError::Corrupt { .. }), "{err:?}");
}

#[test]
fn truncated_compressed_streams_keep_their_start() {
    for file in ["clip.flac", "clip.mp3", "clip.ogg"] {
        let bytes = std::fs::read(audio_fixture(file)).unwrap();
        let a = decode_audio(&bytes[..bytes.len() / 2], None, file).unwrap();
        assert!(
            a.duration_s > 2.0 && a.duration_s < 5.0,
            "{file}: {}",
            a.duration_s
        );
        assert_one_warning(&a, "truncated");
    }
}

#[test]
fn unsupported_encodings_are_named() {
    let err = load_audio(&audio_fixture("adpcm.wav")).unwrap_err();
    assert!(
        matches!(&err, AudioError::UnsupportedCodec { codec, .. } if codec == "Microsoft ADPCM"),
        "{err:?}"
    );
    assert!(err
        .to_string()
        .contains("adpcm.wav: unsupported audio codec Microsoft ADPCM"));
    // WAVE_FORMAT 0x0161 (WMA) is not even a known WAV encoding.
    let err = decode_audio(&wav(0x161, 1, RATE, 16, &[0; 64]), None, "wma.wav").unwrap_err();
    assert!(
        matches!(err, AudioError::UnsupportedCodec { .. }),
        "{err:?}"
    );
}

#[test]
fn empty_inputs_are_not_audio() {
    let err = decode_audio(&[], None, "zero.wav").unwrap_err();
    assert!(
        err.to_string().contains("zero.wav: not an audio file")
            && err.to_string().contains("0 bytes")
    );
    let err = decode_audio(b"RIFF", None, "tiny.wav").unwrap_err();
    assert!(matches!(err, AudioError::NotAudio { .. }), "{err:?}");
}

#[test]
fn non_seekable_stream_decodes() {
    let data: Vec<u8> = tone(1600)
        .iter()
        .flat_map(|&x| ((x * 32767.0) as i16).to_le_bytes())
        .collect();
    let bytes = wav(1, 1, RATE, 16, &data);
    let a = decode_reader(std::io::Cursor::new(bytes), Some("wav"), "pipe").unwrap();
    assert_eq!(a.samples.len(), 1600);
}

#[test]
fn stereo_channels_are_averaged() {
    // Left +0.5, right -0.25: the mono mix is 0.125 throughout.
    let frame: Vec<u8> = [0.5f32, -0.25]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let data = frame.repeat(800);
    let a = decode_audio(&wav(3, 2, RATE, 32, &data), None, "st.wav").unwrap();
    assert_eq!(a.source_channels, 2);
    assert!(a.samples.iter().all(|&x| (x - 0.125).abs() < 1e-7));
}

/// Found by the audio_decode fuzz target: a `fmt ` chunk with 32 768 channels made the decoder's
/// block-size arithmetic overflow (a panic in debug builds) before it checked the count. The
/// count is now refused first.
#[test]
fn absurd_channel_counts_are_refused_before_the_decoder() {
    let mut file = wav(1, 1, RATE, 16, &[0u8; 64]);
    for channels in [0u16, 27, 32_768, u16::MAX] {
        file[22..24].copy_from_slice(&channels.to_le_bytes());
        let err = decode_audio(&file, None, "ch.wav").unwrap_err();
        assert!(
            matches!(err, AudioError::BadHeader { .. }),
            "{channels}: {err:?}"
        );
        assert!(
            err.to_string().contains(&format!(
                "ch.wav: WAV file with an invalid or damaged header: {channels} channels"
            )),
            "{err}"
        );
    }
}
