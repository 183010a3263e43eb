//! What a file's first bytes say before the decoder sees them: the container they claim (for
//! errors about files that are recognised but broken), and WAV headers whose lengths are
//! placeholders or contradict each other, repaired on the fly so the audio can be read.

use std::io::{self, Read, Seek, SeekFrom};

use symphonia::core::io::MediaSource;

/// How many leading bytes are examined; WAV chunks before `data` (`fmt `, `LIST`, `fact`, …)
/// fit in far less.
pub(crate) const HEAD_LEN: usize = 64 * 1024;

/// The container that a file's magic bytes announce, if any.
pub(crate) fn container_of(head: &[u8]) -> Option<&'static str> {
    if head.len() >= 12 && &head[..4] == b"RIFF" && &head[8..12] == b"WAVE" {
        Some("WAV")
    } else if head.starts_with(b"fLaC") {
        Some("FLAC")
    } else if head.starts_with(b"OggS") {
        Some("Ogg")
    } else if head.starts_with(b"ID3") || (head.len() >= 2 && head[0] == 0xFF && head[1] >= 0xE0) {
        Some("MP3")
    } else {
        None
    }
}

/// The granule position of the last complete Ogg page in `tail` (the end of a file): for
/// Vorbis, the stream's length in frames. Used when damage stops the demuxer from finding it.
pub(crate) fn ogg_end_granule(tail: &[u8]) -> Option<u64> {
    let mut end = tail.len();
    while let Some(at) = find_last(&tail[..end], b"OggS") {
        end = at;
        let page = &tail[at..];
        let Some(&segments) = page.get(26) else {
            continue;
        };
        let Some(table) = page.get(27..27 + usize::from(segments)) else {
            continue;
        };
        let len = 27 + table.len() + table.iter().map(|&s| usize::from(s)).sum::<usize>();
        let granule = page
            .get(6..14)
            .map(|g| i64::from_le_bytes([g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7]]));
        // Version 0, the whole page present, and a granule (-1: no packet ends on the page).
        if page[4] == 0 && len <= page.len() {
            if let Some(g) = granule.filter(|&g| g >= 0) {
                return Some(g as u64);
            }
        }
    }
    None
}

fn find_last(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).rposition(|w| w == needle)
}

/// Data-chunk lengths that are placeholders, not lengths: streaming writers that cannot seek
/// back to fill them in write `0xFFFFFFFF` (ffmpeg and most tools) or `0x7FFFF000` (sox).
const PLACEHOLDER_LENGTHS: [u32; 2] = [0xFFFF_FFFF, 0x7FFF_F000];

/// Header fields to overwrite before the decoder reads them.
#[derive(Debug, Default, PartialEq)]
pub(crate) struct WavRepair {
    /// (byte offset, little-endian u32) pairs.
    patches: Vec<(u64, [u8; 4])>,
    /// The data length is a placeholder (or 0 with data after it, from a recording that stopped
    /// before its header was finished): the audio runs to the end of the file.
    pub unknown_length: bool,
}

fn u32_at(head: &[u8], at: usize) -> Option<u32> {
    let bytes = head.get(at..at.checked_add(4)?)?;
    Some(u32::from_le_bytes([bytes[0], bytes[1], bytes[2], bytes[3]]))
}

/// What to patch in a WAV header so that its audio can be read to the end of the file, when the
/// data chunk's length is a placeholder or longer than the RIFF chunk that contains it (which
/// the decoder refuses outright). `total_len` is the file's length when known (not for pipes).
pub(crate) fn repair_wav(head: &[u8], total_len: Option<u64>) -> Option<WavRepair> {
    if container_of(head) != Some("WAV") {
        return None;
    }
    let riff_end = 8 + u64::from(u32_at(head, 4)?);
    let mut pos = 12usize;
    let (data_at, size) = loop {
        let size = u32_at(head, pos + 4)?;
        if head.get(pos..pos + 4)? == b"data" {
            break (pos, size);
        }
        let skip = u64::from(size) + u64::from(size & 1) + 8;
        pos = pos.checked_add(usize::try_from(skip).ok()?)?;
    };
    let data_start = data_at as u64 + 8;
    let available = total_len.map(|t| t.saturating_sub(data_start));
    let placeholder =
        PLACEHOLDER_LENGTHS.contains(&size) || (size == 0 && available.is_some_and(|a| a > 0));
    let clamp = |x: u64| u32::try_from(x).unwrap_or(u32::MAX);
    let mut repair = WavRepair::default();
    let data_len = if placeholder {
        repair.unknown_length = true;
        let len = available.map_or(u32::MAX, clamp);
        repair.patches.push((data_at as u64 + 4, len.to_le_bytes()));
        u64::from(len)
    } else {
        u64::from(size)
    };
    if data_start + data_len > riff_end {
        let riff = clamp(data_start + data_len - 8);
        repair.patches.push((4, riff.to_le_bytes()));
    }
    (!repair.patches.is_empty()).then_some(repair)
}

/// The most channels a WAV file can have for the decoder (its speaker positions).
const MAX_WAV_CHANNELS: u16 = 26;

/// A WAV `fmt ` chunk field the decoder would trip over (in debug builds its arithmetic
/// overflows on a huge channel count before it checks the count), as a message. The probe skips
/// junk before a header, so every `RIFF…WAVE` header in `head` is looked at, not only one at 0.
pub(crate) fn wav_fmt_problem(head: &[u8]) -> Option<String> {
    let mut from = 0;
    while let Some(at) = head[from..].windows(4).position(|w| w == b"RIFF") {
        let riff = &head[from + at..];
        from += at + 4;
        if container_of(riff) == Some("WAV") {
            if let Some(problem) = fmt_channels_problem(riff) {
                return Some(problem);
            }
        }
    }
    None
}

fn fmt_channels_problem(riff: &[u8]) -> Option<String> {
    let mut pos = 12usize;
    loop {
        let size = u32_at(riff, pos + 4)?;
        if riff.get(pos..pos + 4)? == b"fmt " {
            let channels = u16::from_le_bytes([*riff.get(pos + 10)?, *riff.get(pos + 11)?]);
            return (channels == 0 || channels > MAX_WAV_CHANNELS).then(|| {
                format!("{channels} channels (a WAV file can have 1 to {MAX_WAV_CHANNELS})")
            });
        }
        let skip = u64::from(size) + u64::from(size & 1) + 8;
        pos = pos.checked_add(usize::try_from(skip).ok()?)?;
    }
}

/// A media source with some header bytes replaced.
pub(crate) struct Patched<'s> {
    inner: Box<dyn MediaSource + 's>,
    patches: Vec<(u64, [u8; 4])>,
    pos: u64,
}

impl<'s> Patched<'s> {
    pub(crate) fn new(inner: Box<dyn MediaSource + 's>, repair: &WavRepair) -> Patched<'s> {
        Patched {
            inner,
            patches: repair.patches.clone(),
            pos: 0,
        }
    }
}

impl Read for Patched<'_> {
    fn read(&mut self, buf: &mut [u8]) -> io::Result<usize> {
        let n = self.inner.read(buf)?;
        let range = self.pos..self.pos + n as u64;
        for (offset, bytes) in &self.patches {
            for (at, &byte) in (*offset..).zip(bytes) {
                if range.contains(&at) {
                    buf[(at - self.pos) as usize] = byte;
                }
            }
        }
        self.pos += n as u64;
        Ok(n)
    }
}

impl Seek for Patched<'_> {
    fn seek(&mut self, to: SeekFrom) -> io::Result<u64> {
        self.pos = self.inner.seek(to)?;
        Ok(self.pos)
    }
}

impl MediaSource for Patched<'_> {
    fn is_seekable(&self) -> bool {
        self.inner.is_seekable()
    }

    fn byte_len(&self) -> Option<u64> {
        self.inner.byte_len()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn header(riff: u32, data: u32) -> Vec<u8> {
        let mut h = b"RIFF".to_vec();
        h.extend(riff.to_le_bytes());
        h.extend(b"WAVEfmt ");
        h.extend(16u32.to_le_bytes());
        h.extend([1, 0, 1, 0, 0x80, 0x3e, 0, 0, 0, 0x7d, 0, 0, 2, 0, 16, 0]);
        h.extend(b"data");
        h.extend(data.to_le_bytes());
        h
    }

    #[test]
    fn consistent_headers_are_left_alone() {
        assert_eq!(repair_wav(&header(36 + 100, 100), Some(44 + 100)), None);
        // Longer than the file but consistent: a truncated file, which the decoder reports.
        assert_eq!(repair_wav(&header(36 + 1000, 1000), Some(44 + 100)), None);
        assert_eq!(repair_wav(b"fLaC", Some(4)), None);
    }

    #[test]
    fn placeholders_are_replaced_by_the_real_length() {
        let r = repair_wav(&header(u32::MAX, u32::MAX), Some(44 + 100)).unwrap();
        assert!(r.unknown_length);
        assert_eq!(r.patches, vec![(40, 100u32.to_le_bytes())]);
        // A pipe: the length stays unknown, the header is made consistent.
        let r = repair_wav(&header(36, 0x7FFF_F000), None).unwrap();
        assert!(r.unknown_length);
        assert_eq!(r.patches[0], (40, u32::MAX.to_le_bytes()));
        // Zero with data after it: an unfinished header.
        let r = repair_wav(&header(0, 0), Some(44 + 10)).unwrap();
        assert!(r.unknown_length);
        // Zero with nothing after it is an empty file, not a placeholder.
        assert_eq!(repair_wav(&header(36, 0), Some(44)), None);
    }

    #[test]
    fn data_longer_than_its_riff_chunk_gets_a_longer_riff_chunk() {
        let r = repair_wav(&header(36 + 100, 1000), Some(44 + 100)).unwrap();
        assert!(!r.unknown_length);
        assert_eq!(r.patches, vec![(4, 1036u32.to_le_bytes())]);
    }

    #[test]
    fn channel_counts_out_of_range_are_found_before_decoding() {
        let with_channels = |n: u16| {
            let mut h = header(36, 0);
            h[22..24].copy_from_slice(&n.to_le_bytes());
            h
        };
        assert_eq!(wav_fmt_problem(&with_channels(1)), None);
        assert_eq!(wav_fmt_problem(&with_channels(26)), None);
        let msg = wav_fmt_problem(&with_channels(0)).unwrap();
        assert!(msg.starts_with("0 channels"), "{msg}");
        assert!(wav_fmt_problem(&with_channels(65_535)).is_some());
        assert_eq!(wav_fmt_problem(b"fLaC"), None);
        assert_eq!(wav_fmt_problem(&header(36, 0)[..20]), None);
        // After junk, where the probe finds it too.
        let mut junk = b"RIFF\0\0\0\0WfEA".to_vec();
        junk.extend(with_channels(32_768));
        assert!(wav_fmt_problem(&junk).is_some());
    }

    #[test]
    fn last_ogg_granule() {
        let page = |granule: i64, body: usize| {
            let mut p = b"OggS\0\0".to_vec();
            p.extend(granule.to_le_bytes());
            p.extend([0u8; 12]);
            p.push(1);
            p.push(body as u8);
            p.extend(vec![7u8; body]);
            p
        };
        let mut file = page(100, 10);
        file.extend(page(250, 20));
        assert_eq!(ogg_end_granule(&file), Some(250));
        // A last page cut short does not count; one without a granule neither.
        let cut = &file[..file.len() - 5];
        assert_eq!(ogg_end_granule(cut), Some(100));
        let mut no_granule = file.clone();
        no_granule.extend(page(-1, 3));
        assert_eq!(ogg_end_granule(&no_granule), Some(250));
        assert_eq!(ogg_end_granule(b"no pages"), None);
    }

    #[test]
    fn patches_apply_across_read_boundaries() {
        let bytes = header(36 + 4, u32::MAX);
        let repair = repair_wav(&bytes, Some(bytes.len() as u64 + 4)).unwrap();
        let mut file = bytes.clone();
        file.extend([1, 2, 3, 4]);
        let mut src = Patched::new(Box::new(std::io::Cursor::new(file)), &repair);
        let mut out: Vec<u8> = Vec::new();
        let mut buf = [0u8; 3];
        loop {
            let n = src.read(&mut buf).unwrap();
            if n == 0 {
                break;
            }
            out.extend(&buf[..n]);
        }
        assert_eq!(&out[40..44], &4u32.to_le_bytes());
        assert_eq!(&out[4..8], &40u32.to_le_bytes());
        assert_eq!(&out[44..], &[1u8, 2, 3, 4]);
    }
}
