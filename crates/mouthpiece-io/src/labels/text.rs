//! Text decoding for label files: Praat writes ASCII when it can, UTF-16 with a byte-order
//! mark when it cannot, and older tools write Latin-1.

/// Why a label file's bytes are not text.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
pub(crate) enum TextError {
    #[error("invalid UTF-8 after a UTF-8 byte-order mark")]
    Utf8AfterBom,
    #[error("UTF-16 text with an odd number of bytes")]
    OddUtf16,
    #[error("invalid UTF-16 text")]
    Utf16,
}

/// Decodes UTF-8 (with or without BOM), UTF-16 LE/BE with BOM, or — when the bytes are not
/// valid UTF-8 — Latin-1, which cannot fail and keeps every byte.
pub(crate) fn decode(bytes: &[u8]) -> Result<String, TextError> {
    if let Some(rest) = bytes.strip_prefix(&[0xef, 0xbb, 0xbf]) {
        return String::from_utf8(rest.to_vec()).map_err(|_| TextError::Utf8AfterBom);
    }
    if let Some(rest) = bytes.strip_prefix(&[0xff, 0xfe]) {
        return utf16(rest, u16::from_le_bytes);
    }
    if let Some(rest) = bytes.strip_prefix(&[0xfe, 0xff]) {
        return utf16(rest, u16::from_be_bytes);
    }
    match std::str::from_utf8(bytes) {
        Ok(s) => Ok(s.to_string()),
        Err(_) => Ok(bytes.iter().map(|&b| char::from(b)).collect()),
    }
}

fn utf16(bytes: &[u8], unit: fn([u8; 2]) -> u16) -> Result<String, TextError> {
    if bytes.len() % 2 != 0 {
        return Err(TextError::OddUtf16);
    }
    let units = bytes.chunks_exact(2).map(|p| unit([p[0], p[1]]));
    char::decode_utf16(units)
        .collect::<Result<String, _>>()
        .map_err(|_| TextError::Utf16)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn decodes_the_usual_encodings() {
        assert_eq!(decode(b"\xef\xbb\xbfab").unwrap(), "ab");
        assert_eq!(decode(b"\xff\xfea\x00\xe9\x00").unwrap(), "a\u{e9}");
        assert_eq!(decode(b"\xfe\xff\x00a\x00\xe9").unwrap(), "a\u{e9}");
        assert_eq!(decode(b"caf\xe9").unwrap(), "caf\u{e9}");
        assert_eq!(decode(b"\xff\xfea"), Err(TextError::OddUtf16));
        assert_eq!(decode(b"\xff\xfe\x00\xd8"), Err(TextError::Utf16));
        assert_eq!(decode(b"\xef\xbb\xbf\xff"), Err(TextError::Utf8AfterBom));
    }
}
