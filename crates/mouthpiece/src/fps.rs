//! `--fps`: the output frame rates the engine supports, with a message that lists them.

use mouthpiece_core::engine::{supported_fps_list, SUPPORTED_FPS};

/// Parses `--fps` (`24`, `24.0`): a supported rate, or an error that lists the supported ones.
/// NTSC rates (23.976, 29.97, 59.94) are refused by name: the engine's frames are counted in
/// whole frames per second, and rounding them to 24, 30 or 60 would drift (3.6 s an hour).
pub fn parse_fps(text: &str) -> Result<u32, String> {
    let value: f64 = text.trim().parse().map_err(|_| {
        format!(
            "{text:?} is not a frame rate; accepted: {}",
            supported_fps_list()
        )
    })?;
    if let Some(&fps) = SUPPORTED_FPS.iter().find(|&&f| f as f64 == value) {
        return Ok(fps);
    }
    let ntsc = SUPPORTED_FPS
        .iter()
        .find(|&&f| (value - f as f64 * 1000.0 / 1001.0).abs() < 0.01);
    Err(match ntsc {
        Some(f) => format!(
            "{text} fps is the NTSC rate {f}000/1001, which this version cannot write exactly; \
             accepted: {} (set the scene to {f} fps, or conform the cues in your editor)",
            supported_fps_list()
        ),
        None => format!(
            "{text} fps is not supported; accepted: {}",
            supported_fps_list()
        ),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn supported_rates_parse_and_others_are_listed() {
        assert_eq!(parse_fps("12"), Ok(12));
        assert_eq!(parse_fps("25.0"), Ok(25));
        let err = parse_fps("29.97").unwrap_err();
        assert!(err.contains("NTSC rate 30000/1001"), "{err}");
        assert!(parse_fps("13")
            .unwrap_err()
            .ends_with("12, 24, 25, 30, 50, 60"));
        assert!(parse_fps("fast").unwrap_err().contains("not a frame rate"));
    }
}
