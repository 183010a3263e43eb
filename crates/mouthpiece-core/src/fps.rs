//! Output frame rates, exact: a whole number of frames per second, or an NTSC rate of 1000/1001
//! of one (23.976 = 24000/1001), kept as a fraction so that frame times do not drift (rounding
//! 29.97 to 30 drifts by 3.6 s an hour).

use std::fmt;

/// Frames per second as the fraction `num / den` (`den` is 1 or 1001). `Fps::from(24)` is 24 fps;
/// [`Fps::ntsc`]`(30)` is 30000/1001.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct Fps {
    num: u32,
    den: u32,
}

/// The denominator of NTSC rates: they run 1000/1001 of the whole rate they are named after.
const NTSC_DEN: u32 = 1001;

/// Output frame rates animation tools use (12: film animated on twos; 50: PAL fields; the NTSC
/// rates of video), slowest first.
pub const SUPPORTED_FPS: [Fps; 9] = [
    Fps::whole(12),
    Fps::ntsc(24),
    Fps::whole(24),
    Fps::whole(25),
    Fps::ntsc(30),
    Fps::whole(30),
    Fps::whole(50),
    Fps::ntsc(60),
    Fps::whole(60),
];

/// [`SUPPORTED_FPS`] as a list in words, for messages: `12, 23.976, 24, …`.
pub fn supported_fps_list() -> String {
    SUPPORTED_FPS.map(|f| f.to_string()).join(", ")
}

/// How far a typed NTSC rate may be from the exact one: they are written to two or three
/// decimals (23.976 or 23.98, 29.97, 59.94).
const NTSC_NAME_TOLERANCE: f64 = 0.005;

/// The supported rate `value` names: a whole rate exactly, an NTSC rate by its usual decimals.
pub fn supported_fps_named(value: f64) -> Option<Fps> {
    SUPPORTED_FPS.into_iter().find(|f| match f.as_whole() {
        Some(whole) => f64::from(whole) == value,
        None => (f.as_f64() - value).abs() < NTSC_NAME_TOLERANCE,
    })
}

impl Fps {
    /// `fps` whole frames per second.
    pub const fn whole(fps: u32) -> Fps {
        Fps { num: fps, den: 1 }
    }

    /// The NTSC rate named after `fps`: `fps · 1000/1001` (`ntsc(30)` is 29.97 fps).
    pub const fn ntsc(fps: u32) -> Fps {
        Fps {
            num: fps * 1000,
            den: NTSC_DEN,
        }
    }

    /// Frames in `den` seconds.
    pub const fn num(self) -> u32 {
        self.num
    }

    /// Seconds that hold `num` frames.
    pub const fn den(self) -> u32 {
        self.den
    }

    /// The rate as a whole number of frames per second, if it is one.
    pub const fn as_whole(self) -> Option<u32> {
        if self.den == 1 {
            Some(self.num)
        } else {
            None
        }
    }

    /// Frames per second as a float (for display and for ratios that need no exactness).
    pub fn as_f64(self) -> f64 {
        f64::from(self.num) / f64::from(self.den)
    }

    /// Start of frame `k` in seconds, `k · den / num`, rounded once (for whole rates exactly
    /// `k / fps`).
    pub fn frame_start(self, k: u64) -> f64 {
        (u128::from(k) * u128::from(self.den)) as f64 / f64::from(self.num)
    }

    /// Frames that start within the first `samples` samples at `rate` Hz: ⌊samples · fps / rate⌋.
    pub fn frames_in(self, samples: u64, rate: u32) -> u64 {
        let num = u128::from(samples) * u128::from(self.num);
        (num / (u128::from(rate) * u128::from(self.den))) as u64
    }
}

impl From<u32> for Fps {
    fn from(fps: u32) -> Fps {
        Fps::whole(fps)
    }
}

/// `24`, or an NTSC rate by its usual name (`23.976`, `29.97`, `59.94`).
impl fmt::Display for Fps {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.as_whole() {
            Some(fps) => write!(f, "{fps}"),
            None => {
                let name = format!("{:.3}", self.as_f64());
                f.write_str(name.trim_end_matches('0').trim_end_matches('.'))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rates_are_named_as_animators_name_them() {
        assert_eq!(
            supported_fps_list(),
            "12, 23.976, 24, 25, 29.97, 30, 50, 59.94, 60"
        );
        assert_eq!(Fps::ntsc(30).to_string(), "29.97");
        assert_eq!(Fps::from(24), Fps::whole(24));
        assert_eq!(Fps::ntsc(24).as_whole(), None);
        assert_eq!(Fps::from(25).as_whole(), Some(25));
    }

    #[test]
    fn rates_are_found_by_their_names() {
        assert_eq!(supported_fps_named(29.97), Some(Fps::ntsc(30)));
        assert_eq!(supported_fps_named(23.98), Some(Fps::ntsc(24)));
        assert_eq!(supported_fps_named(23.976), Some(Fps::ntsc(24)));
        assert_eq!(supported_fps_named(59.94), Some(Fps::ntsc(60)));
        assert_eq!(supported_fps_named(30.0), Some(Fps::from(30)));
        assert_eq!(supported_fps_named(29.9), None);
        assert_eq!(supported_fps_named(24.5), None);
        assert_eq!(supported_fps_named(13.0), None);
    }

    #[test]
    fn ntsc_frames_are_exact() {
        let fps = Fps::ntsc(30);
        // 30 frames take 1.001 s; frame 1001 starts at 1001 · 1001/30000 s.
        assert_eq!(fps.frame_start(30), 1.001);
        assert_eq!(fps.frame_start(1001), 1001.0 * 1001.0 / 30000.0);
        // An hour of 16 kHz audio holds 107 892 frames (⌊3600 · 30000/1001⌋), not 108 000.
        assert_eq!(fps.frames_in(3600 * 16_000, 16_000), 107_892);
        assert_eq!(Fps::from(24).frames_in(16_000, 16_000), 24);
        assert_eq!(Fps::from(24).frame_start(3), 3.0 / 24.0);
    }
}
