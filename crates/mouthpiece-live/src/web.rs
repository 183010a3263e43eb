//! The pages and their assets (built into the binary from `web/`), and users' own mouth images.

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::path::{Path, PathBuf};

use crate::error::{LiveError, Result};
use axum::extract::{Path as UrlPath, State};
use axum::http::{header, StatusCode};
use axum::response::{Html, IntoResponse, Response};
use mouthpiece_core::Viseme;
use serde_json::Value;

/// The OBS page.
pub const LIVE_HTML: &str = include_str!("../web/live.html");
/// The `view` comparison page.
pub const VIEW_HTML: &str = include_str!("../web/view.html");

/// Binds the page server's socket at `addr`; returns it with the address it got (the port
/// chosen when `addr` asks for port 0).
pub async fn listen(addr: SocketAddr) -> Result<(tokio::net::TcpListener, SocketAddr)> {
    let listener = tokio::net::TcpListener::bind(addr)
        .await
        .map_err(LiveError::io(format!("cannot listen on {addr}")))?;
    let bound = listener
        .local_addr()
        .map_err(LiveError::io("cannot read the listening address"))?;
    Ok((listener, bound))
}

/// Static assets by file name.
const ASSETS: [(&str, &str, &str); 4] = [
    (
        "character.js",
        "text/javascript",
        include_str!("../web/character.js"),
    ),
    ("live.js", "text/javascript", include_str!("../web/live.js")),
    ("view.js", "text/javascript", include_str!("../web/view.js")),
    ("style.css", "text/css", include_str!("../web/style.css")),
];

/// `GET /assets/{name}`.
pub async fn asset(UrlPath(name): UrlPath<String>) -> Response {
    match ASSETS.iter().find(|(n, _, _)| *n == name) {
        Some((_, mime, body)) => (
            [
                (header::CONTENT_TYPE, *mime),
                (header::CACHE_CONTROL, "no-cache"),
            ],
            *body,
        )
            .into_response(),
        None => StatusCode::NOT_FOUND.into_response(),
    }
}

/// `GET /`: the OBS page.
pub async fn live_page() -> Html<&'static str> {
    Html(LIVE_HTML)
}

/// `GET /`: the view page.
pub async fn view_page() -> Html<&'static str> {
    Html(VIEW_HTML)
}

/// Image formats accepted for user mouths: (file extension, MIME type).
pub const IMAGE_TYPES: [(&str, &str); 5] = [
    ("png", "image/png"),
    ("svg", "image/svg+xml"),
    ("jpg", "image/jpeg"),
    ("jpeg", "image/jpeg"),
    ("webp", "image/webp"),
];

/// A user's mouth drawings: a folder with one image per viseme, named by viseme (`Ah.png`,
/// `W-Oo.svg`; case, dashes and underscores do not matter), plus an optional `rest` image.
#[derive(Debug, Clone, Default)]
pub struct MouthImages {
    /// Key (viseme name or `rest`) → file, after filling gaps.
    files: BTreeMap<String, PathBuf>,
}

fn normalise(name: &str) -> String {
    name.chars()
        .filter(|c| c.is_ascii_alphanumeric())
        .map(|c| c.to_ascii_lowercase())
        .collect()
}

impl MouthImages {
    /// Reads `dir`. Missing visemes fall back to the Neutral image (each is reported in the
    /// returned warnings); a folder with no usable image at all is an error.
    pub fn scan(dir: &Path) -> Result<(MouthImages, Vec<String>)> {
        let found = images_in(dir)?;
        let mut keys: Vec<&str> = Viseme::ALL.iter().map(|v| v.name()).collect();
        keys.push("rest");
        let mut files = BTreeMap::new();
        for key in &keys {
            if let Some(p) = found.get(&normalise(key)) {
                files.insert(key.to_string(), p.clone());
            }
        }
        let Some(fallback) = files
            .get(Viseme::REST.name())
            .or_else(|| files.values().next())
            .cloned()
        else {
            return Err(LiveError::BadFile(format!(
                "{} has no mouth images (expected files such as Neutral.png, Ah.png, …, W-Oo.png)",
                dir.display()
            )));
        };
        let mut warnings = vec![];
        for key in keys {
            if !files.contains_key(key) {
                if key != "rest" {
                    warnings.push(format!(
                        "{}: no image for {key}; showing {} instead",
                        dir.display(),
                        fallback
                            .file_name()
                            .map_or_else(String::new, |f| f.to_string_lossy().into_owned())
                    ));
                }
                files.insert(key.to_string(), fallback.clone());
            }
        }
        Ok((MouthImages { files }, warnings))
    }

    /// No images at all.
    pub fn is_empty(&self) -> bool {
        self.files.is_empty()
    }

    /// `{"Neutral": "/mouths/Neutral", …, "rest": "/mouths/rest"}`, or null without images.
    pub fn urls(&self) -> Value {
        if self.files.is_empty() {
            return Value::Null;
        }
        self.files
            .keys()
            .map(|k| (k.clone(), Value::String(format!("/mouths/{k}"))))
            .collect::<serde_json::Map<_, _>>()
            .into()
    }

    fn get(&self, key: &str) -> Option<&PathBuf> {
        self.files.get(key)
    }
}

/// Normalised file stem → path, for the supported image types in `dir`.
fn images_in(dir: &Path) -> Result<BTreeMap<String, PathBuf>> {
    let entries = std::fs::read_dir(dir).map_err(LiveError::io(format!(
        "cannot read the mouth image folder {}",
        dir.display()
    )))?;
    let mut found = BTreeMap::new();
    for entry in entries.flatten() {
        let path = entry.path();
        let (Some(stem), Some(ext)) = (path.file_stem(), path.extension()) else {
            continue;
        };
        let ext = ext.to_string_lossy().to_ascii_lowercase();
        if path.is_file() && IMAGE_TYPES.iter().any(|(e, _)| *e == ext) {
            found.insert(normalise(&stem.to_string_lossy()), path);
        }
    }
    Ok(found)
}

fn mime_of(path: &Path) -> &'static str {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    IMAGE_TYPES
        .iter()
        .find(|(e, _)| *e == ext)
        .map_or("application/octet-stream", |(_, m)| m)
}

/// State that can serve mouth images.
pub trait HasMouths {
    /// The mouth images to serve.
    fn mouths(&self) -> &MouthImages;
}

/// `GET /mouths/{key}`: only keys of the scanned folder are served, never arbitrary paths.
pub async fn mouth<S: HasMouths + Send + Sync + 'static>(
    State(state): State<std::sync::Arc<S>>,
    UrlPath(key): UrlPath<String>,
) -> Response {
    let Some(path) = state.mouths().get(&key).cloned() else {
        return StatusCode::NOT_FOUND.into_response();
    };
    match tokio::fs::read(&path).await {
        Ok(bytes) => ([(header::CONTENT_TYPE, mime_of(&path))], bytes).into_response(),
        Err(_) => StatusCode::NOT_FOUND.into_response(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mouth_folder_matches_names_loosely_and_fills_gaps() {
        let dir = tempfile::tempdir().unwrap();
        for name in ["neutral.png", "AH.svg", "w_oo.PNG", "notes.txt"] {
            std::fs::write(dir.path().join(name), b"x").unwrap();
        }
        let (m, warnings) = MouthImages::scan(dir.path()).unwrap();
        assert!(m.get("Ah").unwrap().ends_with("AH.svg"));
        assert!(m.get("W-Oo").unwrap().ends_with("w_oo.PNG"));
        assert!(m.get("M").unwrap().ends_with("neutral.png"));
        assert_eq!(warnings.len(), 9);
        assert_eq!(m.urls()["W-Oo"], "/mouths/W-Oo");
    }

    #[test]
    fn empty_mouth_folder_is_an_error() {
        let dir = tempfile::tempdir().unwrap();
        assert!(MouthImages::scan(dir.path()).is_err());
        assert!(MouthImages::scan(&dir.path().join("missing")).is_err());
    }
}
