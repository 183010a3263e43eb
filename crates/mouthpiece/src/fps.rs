//! `--fps`: the output frame rates the engine supports, with a message that lists them.

use mouthpiece_core::fps::{supported_fps_list, supported_fps_named, Fps, SUPPORTED_FPS};

/// Parses `--fps`: a supported rate as a number (`24`, `24.0`, `29.97`, `23.976`) or a fraction
/// (`30000/1001`), or an error that lists the supported ones. NTSC rates are kept exact.
pub fn parse_fps(text: &str) -> Result<Fps, String> {
    let value = rate_value(text.trim()).ok_or_else(|| {
        format!(
            "{text:?} is not a frame rate; accepted: {}",
            supported_fps_list()
        )
    })?;
    supported_fps_named(value).ok_or_else(|| {
        format!(
            "{text} fps is not supported; accepted: {}",
            supported_fps_list()
        )
    })
}

/// Parses `--fps` for commands that run at whole rates only (`live`, whose events carry whole
/// rates, and `eval`, whose reference tracks are animated at whole rates).
pub fn parse_whole_fps(text: &str) -> Result<u32, String> {
    let whole = || {
        SUPPORTED_FPS
            .iter()
            .filter_map(|f| f.as_whole())
            .map(|f| f.to_string())
            .collect::<Vec<_>>()
            .join(", ")
    };
    let fps = parse_fps(text)
        .map_err(|_| format!("{text} fps is not supported here; accepted: {}", whole()))?;
    fps.as_whole().ok_or_else(|| {
        format!(
            "{text} fps is an NTSC rate, which only `sync` writes; accepted here: {}",
            whole()
        )
    })
}

/// `29.97` or `30000/1001` as a number.
fn rate_value(text: &str) -> Option<f64> {
    match text.split_once('/') {
        Some((num, den)) => {
            let (num, den): (u32, u32) = (num.trim().parse().ok()?, den.trim().parse().ok()?);
            (den > 0).then(|| f64::from(num) / f64::from(den))
        }
        None => text.parse().ok().filter(|v: &f64| v.is_finite()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn supported_rates_parse_and_others_are_listed() {
        assert_eq!(parse_fps("12"), Ok(Fps::from(12)));
        assert_eq!(parse_fps("25.0"), Ok(Fps::from(25)));
        assert_eq!(parse_fps("29.97"), Ok(Fps::ntsc(30)));
        assert_eq!(parse_fps("24000/1001"), Ok(Fps::ntsc(24)));
        assert_eq!(parse_fps("59.94"), Ok(Fps::ntsc(60)));
        assert!(parse_fps("13")
            .unwrap_err()
            .ends_with("12, 23.976, 24, 25, 29.97, 30, 50, 59.94, 60"));
        assert!(parse_fps("fast").unwrap_err().contains("not a frame rate"));
        assert!(parse_fps("1/0").unwrap_err().contains("not a frame rate"));
    }

    #[test]
    fn whole_rate_commands_name_what_they_take() {
        assert_eq!(parse_whole_fps("30"), Ok(30));
        let err = parse_whole_fps("29.97").unwrap_err();
        assert!(err.contains("NTSC rate, which only `sync` writes"), "{err}");
        assert!(err.ends_with("12, 24, 25, 30, 50, 60"), "{err}");
        assert!(parse_whole_fps("13")
            .unwrap_err()
            .ends_with("12, 24, 25, 30, 50, 60"));
    }
}
