//! Training augmentation: random perturbed copies of each recording.
//!
//! An [`AugmentSpec`] says which perturbations may be drawn and how strong; [`AugmentSpec::draw`]
//! picks one combination for one copy, as a [`Draw`] whose [`id`](Draw::id) names it exactly
//! (values are rounded so that the name is the draw), which keys the trainer's feature cache.

use serde::{Deserialize, Serialize};

use crate::noise::{white, BabblePool};
use crate::rng::Rng;
use crate::{band, level, room, speed, PerturbError};

/// Which perturbations training may apply, and their ranges.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AugmentSpec {
    /// Perturbed copies made of each recording; each epoch trains on the original or one of
    /// them, chosen at random, so an epoch takes as long as without augmentation.
    pub copies: usize,
    /// Speed factors are drawn from [1 − speed, 1 + speed] (0: off).
    pub speed: f32,
    /// Vocal-tract warps α from [1 − vtlp, 1 + vtlp] (0: off).
    pub vtlp: f32,
    /// Probability of additive noise.
    pub noise: f32,
    /// Its SNR range in dB.
    pub snr_db: [f32; 2],
    /// Share of the noise that is babble rather than white.
    pub babble_share: f32,
    /// Probability of a synthetic room.
    pub reverb: f32,
    /// Its RT60 range in seconds.
    pub rt60_s: [f32; 2],
    /// Probability of the telephone band.
    pub phone: f32,
}

/// The names `--augment` takes, each switching one perturbation on at its default strength.
pub const PERTURBATION_NAMES: [&str; 5] = ["speed", "vtlp", "noise", "reverb", "phone"];

impl AugmentSpec {
    /// Nothing switched on, three copies.
    pub fn off() -> Self {
        AugmentSpec {
            copies: 3,
            speed: 0.0,
            vtlp: 0.0,
            noise: 0.0,
            snr_db: [5.0, 30.0],
            babble_share: 0.5,
            reverb: 0.0,
            rt60_s: [0.2, 0.8],
            phone: 0.0,
        }
    }

    /// A spec from a comma-separated list of [`PERTURBATION_NAMES`] and an optional
    /// `copies=N`, e.g. `speed,vtlp,noise,copies=4`; `none` is no augmentation (`None`).
    /// Defaults: speed ±10%, VTLP ±10%, noise in half the copies (5–30 dB SNR, half white,
    /// half babble), a 0.2–0.8 s room in 30%, the telephone band in 20%.
    pub fn parse(list: &str) -> Result<Option<Self>, PerturbError> {
        if list.trim() == "none" {
            return Ok(None);
        }
        let mut spec = AugmentSpec::off();
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            match item {
                "speed" => spec.speed = 0.1,
                "vtlp" => spec.vtlp = 0.1,
                "noise" => spec.noise = 0.5,
                "reverb" => spec.reverb = 0.3,
                "phone" => spec.phone = 0.2,
                _ => match item.strip_prefix("copies=").map(str::parse::<usize>) {
                    Some(Ok(n)) if (1..=16).contains(&n) => spec.copies = n,
                    Some(_) => return Err(PerturbError::Copies(item.into())),
                    None => return Err(PerturbError::UnknownPerturbation(item.into())),
                },
            }
        }
        Ok(Some(spec))
    }

    /// Draws the perturbations of one copy.
    pub fn draw(&self, rng: &mut Rng) -> Draw {
        let around_one = |rng: &mut Rng, width: f32| round3(1.0 + rng.symmetric(width));
        let chance = |rng: &mut Rng, p: f32| p > 0.0 && rng.next_f32() < p;
        // Whole hundreds of Hz keep the resampling ratio's FFT blocks short (steps of 0.625%).
        let speed = (around_one(rng, self.speed) * 160.0).round() / 160.0;
        let vtlp = around_one(rng, self.vtlp);
        let noise = chance(rng, self.noise).then(|| NoiseDraw {
            babble: rng.next_f32() < self.babble_share,
            snr_db: round3(rng.range(self.snr_db[0], self.snr_db[1])),
        });
        let rt60_s =
            chance(rng, self.reverb).then(|| round3(rng.range(self.rt60_s[0], self.rt60_s[1])));
        let phone = chance(rng, self.phone);
        Draw {
            speed,
            vtlp,
            noise,
            rt60_s,
            phone,
            seed: rng.next_u64(),
        }
    }
}

fn round3(v: f32) -> f32 {
    (v * 1000.0).round() / 1000.0
}

/// Additive noise of one copy.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NoiseDraw {
    /// Babble rather than white noise.
    pub babble: bool,
    /// Against the active speech level.
    pub snr_db: f32,
}

/// The perturbations of one copy: signal operations in the order a voice meets them (talker,
/// room, noise in the room, the channel), and the feature-level vocal-tract warp.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Draw {
    /// Speed factor (1: unchanged).
    pub speed: f32,
    /// Vocal-tract warp α for the filterbank (1: unchanged); applied by the feature extractor.
    pub vtlp: f32,
    /// Additive noise, if any.
    pub noise: Option<NoiseDraw>,
    /// Room reverberation time, if any.
    pub rt60_s: Option<f32>,
    /// Telephone band.
    pub phone: bool,
    /// Seed of the noise and room.
    pub seed: u64,
}

impl Draw {
    /// A name that identifies the draw exactly, e.g. `speed 0.953, vtlp 1.042, babble 17.3 dB,
    /// room 0.45 s, phone, seed 123`.
    pub fn id(&self) -> String {
        let mut parts = vec![
            format!("speed {}", self.speed),
            format!("vtlp {}", self.vtlp),
        ];
        if let Some(n) = self.noise {
            let kind = if n.babble { "babble" } else { "white" };
            parts.push(format!("{kind} {} dB", n.snr_db));
        }
        if let Some(rt) = self.rt60_s {
            parts.push(format!("room {rt} s"));
        }
        if self.phone {
            parts.push("phone".into());
        }
        parts.push(format!("seed {}", self.seed));
        parts.join(", ")
    }

    /// The real speed factor (see [`speed::effective_factor`]): the copy lasts `1 / factor` of
    /// the original.
    pub fn speed_factor(&self) -> f64 {
        speed::effective_factor(self.speed)
    }

    /// The signal operations applied to `x`, recording `index` of `pool` (babble never mixes a
    /// recording with itself). Babble with no other recording falls back to white noise.
    pub fn apply(
        &self,
        x: &[f32],
        pool: &BabblePool,
        index: Option<usize>,
    ) -> Result<Vec<f32>, PerturbError> {
        let mut rng = Rng::derive(self.seed, "draw", 0);
        let mut y = speed::change_speed(x, self.speed)?;
        if let Some(rt60) = self.rt60_s {
            y = room::reverberate(&y, rt60, &mut rng);
        }
        if let Some(n) = self.noise {
            let noise = match n.babble {
                true => pool.babble(y.len(), index, &mut rng),
                false => None,
            };
            let noise = noise.unwrap_or_else(|| white(y.len(), &mut rng));
            level::mix_at_snr(&mut y, &noise, n.snr_db);
        }
        if self.phone {
            y = band::telephone_band(&y);
        }
        Ok(y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_switches_on_what_is_named() {
        assert_eq!(AugmentSpec::parse("none").unwrap(), None);
        let s = AugmentSpec::parse("speed, vtlp,copies=4").unwrap().unwrap();
        assert_eq!((s.speed, s.vtlp, s.noise, s.copies), (0.1, 0.1, 0.0, 4));
        assert!(AugmentSpec::parse("speed,echo")
            .unwrap_err()
            .to_string()
            .contains("echo"));
        assert!(AugmentSpec::parse("copies=0")
            .unwrap_err()
            .to_string()
            .contains("copies"));
    }

    #[test]
    fn draws_stay_in_range_and_are_reproducible() {
        let spec = AugmentSpec::parse("speed,vtlp,noise,reverb,phone")
            .unwrap()
            .unwrap();
        let mut rng = Rng::new(5);
        let draws: Vec<Draw> = (0..200).map(|_| spec.draw(&mut rng)).collect();
        assert!(draws
            .iter()
            .all(|d| (0.9..=1.1).contains(&d.speed) && (0.9..=1.1).contains(&d.vtlp)));
        let noisy = draws.iter().filter(|d| d.noise.is_some()).count();
        assert!((70..130).contains(&noisy), "{noisy}");
        assert!(draws.iter().any(|d| d.phone) && draws.iter().any(|d| d.rt60_s.is_some()));
        let again: Vec<Draw> = {
            let mut rng = Rng::new(5);
            (0..200).map(|_| spec.draw(&mut rng)).collect()
        };
        assert_eq!(draws, again);
        let off = AugmentSpec::off().draw(&mut Rng::new(1));
        assert_eq!(
            (off.speed, off.vtlp, off.noise, off.phone),
            (1.0, 1.0, None, false)
        );
    }

    #[test]
    fn applying_a_draw_is_deterministic_and_scales_the_length() {
        let x: Vec<f32> = (0..16_000).map(|n| (n as f32 * 0.05).sin() * 0.3).collect();
        let spec = AugmentSpec::parse("speed,noise,reverb,phone")
            .unwrap()
            .unwrap();
        let mut rng = Rng::new(9);
        for _ in 0..5 {
            let d = spec.draw(&mut rng);
            let y = d.apply(&x, &BabblePool::default(), None).unwrap();
            assert_eq!(y, d.apply(&x, &BabblePool::default(), None).unwrap());
            let want = x.len() as f64 / d.speed_factor();
            assert!(
                (y.len() as f64 - want).abs() <= 1.0,
                "{} vs {want}",
                y.len()
            );
        }
    }
}
