//! The fixed degradations of robustness evaluation (`mouthpiece eval --degrade`).

use std::fmt;
use std::str::FromStr;

use crate::noise::{white, BabblePool};
use crate::rng::Rng;
use crate::{band, level, room, PerturbError};

/// A listening condition applied to a clean recording before it is scored.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Condition {
    /// The recording as it is.
    Clean,
    /// Gaussian white noise at this SNR (dB, against the active speech level).
    White {
        /// Speech level over noise level, in dB.
        snr_db: f32,
    },
    /// Six-talker babble from the other recordings being scored, at this SNR.
    Babble {
        /// Speech level over babble level, in dB.
        snr_db: f32,
    },
    /// A synthetic room with this reverberation time.
    Reverb {
        /// Time for the reverberation to decay by 60 dB, in seconds.
        rt60_s: f32,
    },
    /// The 300–3400 Hz band of an 8 kHz telephone line.
    Telephone,
}

/// The conditions the issue tracker and the README report: clean, white and babble noise at
/// 20 dB, a 0.6 s room, the telephone band.
pub const STANDARD_CONDITIONS: &str = "clean, white20, babble20, reverb0.6, phone";

impl Condition {
    /// Whether it needs other recordings (a [`BabblePool`]).
    pub fn needs_babble(&self) -> bool {
        matches!(self, Condition::Babble { .. })
    }

    /// `x` under this condition. `seed` fixes the noise and the room, `pool` and `index` (the
    /// recording's own place in the pool, never used as its own babble) serve babble.
    pub fn apply(
        &self,
        x: &[f32],
        pool: &BabblePool,
        index: Option<usize>,
        seed: u64,
    ) -> Result<Vec<f32>, PerturbError> {
        let mut rng = Rng::derive(seed, "condition", 0);
        let mut y = x.to_vec();
        match *self {
            Condition::Clean => {}
            Condition::White { snr_db } => {
                level::mix_at_snr(&mut y, &white(x.len(), &mut rng), snr_db)
            }
            Condition::Babble { snr_db } => {
                let noise = pool
                    .babble(x.len(), index, &mut rng)
                    .ok_or(PerturbError::NoBabble)?;
                level::mix_at_snr(&mut y, &noise, snr_db);
            }
            Condition::Reverb { rt60_s } => y = room::reverberate(x, rt60_s, &mut rng),
            Condition::Telephone => y = band::telephone_band(x),
        }
        Ok(y)
    }
}

impl fmt::Display for Condition {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Condition::Clean => write!(f, "clean"),
            Condition::White { snr_db } => write!(f, "white{snr_db}"),
            Condition::Babble { snr_db } => write!(f, "babble{snr_db}"),
            Condition::Reverb { rt60_s } => write!(f, "reverb{rt60_s}"),
            Condition::Telephone => write!(f, "phone"),
        }
    }
}

impl FromStr for Condition {
    type Err = PerturbError;

    /// `clean`, `white20`, `babble20` (any SNR in dB from −10 to 60), `reverb` (0.6 s) or
    /// `reverb0.8` (0.1–3 s), `phone`.
    fn from_str(s: &str) -> Result<Self, PerturbError> {
        let number = |rest: &str, lo: f32, hi: f32, what: &'static str| {
            rest.parse::<f32>()
                .ok()
                .filter(|v| (lo..=hi).contains(v))
                .ok_or_else(|| PerturbError::Number {
                    input: s.into(),
                    what,
                    lo,
                    hi,
                })
        };
        Ok(match s {
            "clean" => Condition::Clean,
            "phone" => Condition::Telephone,
            "reverb" => Condition::Reverb { rt60_s: 0.6 },
            _ => {
                if let Some(r) = s.strip_prefix("white") {
                    Condition::White {
                        snr_db: number(r, -10.0, 60.0, "SNR in dB")?,
                    }
                } else if let Some(r) = s.strip_prefix("babble") {
                    Condition::Babble {
                        snr_db: number(r, -10.0, 60.0, "SNR in dB")?,
                    }
                } else if let Some(r) = s.strip_prefix("reverb") {
                    Condition::Reverb {
                        rt60_s: number(r, 0.1, 3.0, "RT60 in seconds")?,
                    }
                } else {
                    return Err(PerturbError::UnknownCondition(s.into()));
                }
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for name in STANDARD_CONDITIONS.split(", ") {
            let c: Condition = name.parse().unwrap();
            assert_eq!(c.to_string(), name);
        }
        assert_eq!(
            "reverb".parse::<Condition>().unwrap(),
            Condition::Reverb { rt60_s: 0.6 }
        );
        assert!("white"
            .parse::<Condition>()
            .unwrap_err()
            .to_string()
            .contains("SNR"));
        assert!("pink20"
            .parse::<Condition>()
            .unwrap_err()
            .to_string()
            .contains("unknown condition"));
    }

    #[test]
    fn conditions_are_deterministic_and_change_the_signal() {
        let x: Vec<f32> = (0..8000).map(|n| (n as f32 * 0.05).sin() * 0.3).collect();
        let pool = BabblePool::new(vec![x.clone(), x.iter().map(|v| v * 0.5).collect()]);
        for name in STANDARD_CONDITIONS.split(", ") {
            let c: Condition = name.parse().unwrap();
            let a = c.apply(&x, &pool, Some(0), 7).unwrap();
            assert_eq!(a, c.apply(&x, &pool, Some(0), 7).unwrap());
            assert_eq!(a.len(), x.len());
            assert_eq!(a == x, c == Condition::Clean, "{name}");
        }
        let lonely = BabblePool::new(vec![x.clone()]);
        assert!(Condition::Babble { snr_db: 20.0 }
            .apply(&x, &lonely, Some(0), 1)
            .is_err());
    }
}
