//! Rhubarb TSV/JSON/XML and Moho DAT readers: any text parses or errors; what parses is a valid
//! track and writes back out. XML is also read under a thousand levels of nesting, which must be
//! refused rather than overflow the stack.
#![no_main]

use libfuzzer_sys::fuzz_target;
use mouthpiece_io::cues::{cues_to_string, read_cues, CueFormat, WriteOptions};

fuzz_target!(|data: &[u8]| {
    let Some((&selector, bytes)) = data.split_first() else {
        return;
    };
    let Ok(text) = std::str::from_utf8(bytes) else {
        return;
    };
    let format = CueFormat::ALL[selector as usize % CueFormat::ALL.len()];
    if format == CueFormat::Xml {
        let deep = format!("{}{text}", "<m>".repeat(1000));
        assert!(read_cues(&deep, format, "fuzz").is_err());
    }
    if let Ok(track) = read_cues(text, format, "fuzz") {
        track.validate("fuzz").expect("readers return valid tracks");
        for out in CueFormat::ALL {
            let _ = cues_to_string(&track, out, &WriteOptions::default());
        }
    }
});
