//! Who may use `--serve`: the access token, the `Origin` of browser requests (WebSocket
//! handshakes above all) and, without a token, the `Host` they were sent to.
//!
//! Without a token the server listens on loopback only, so what it must keep out are web pages
//! open in the user's own browser: a page of another site that opens `ws://127.0.0.1:7890/ws`
//! (refused by its `Origin`), and DNS rebinding, where a site points its own name at 127.0.0.1
//! so that its requests look same-origin (refused by their `Host`: only IP literals, `localhost`
//! and the names of `--allow-origin` are served). With a token, a request without it gets 401.
//!
//! Everything here works on raw header bytes and returns plain values, so that it can be fuzzed
//! (`fuzz/fuzz_targets/ws_message.rs`) without a server.

use std::fmt;
use std::net::{IpAddr, SocketAddr};
use std::str::FromStr;

use crate::error::{LiveError, Result};

/// Shortest and longest accepted token.
pub const TOKEN_LEN: std::ops::RangeInclusive<usize> = 8..=256;

/// An origin (`scheme://host:port`), normalised for comparison: lower case, IP literals in
/// their canonical form, the default port filled in.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Origin {
    scheme: String,
    host: String,
    port: u16,
}

impl Origin {
    /// Parses an `Origin` header or a `--allow-origin` URL (a trailing `/` is accepted, a path
    /// is not). `null` and anything that is not http(s) give `None`.
    pub fn parse(text: &str) -> Option<Origin> {
        let (scheme, rest) = text.trim().split_once("://")?;
        let scheme = scheme.to_ascii_lowercase();
        let default_port = match scheme.as_str() {
            "http" => 80,
            "https" => 443,
            _ => return None,
        };
        let authority = rest.strip_suffix('/').unwrap_or(rest);
        let (host, port) = split_authority(authority, default_port)?;
        Some(Origin { scheme, host, port })
    }

    /// `http://` at `addr`.
    pub fn http(addr: SocketAddr) -> Origin {
        Origin {
            scheme: "http".into(),
            host: canonical_ip(addr.ip()),
            port: addr.port(),
        }
    }

    fn http_named(host: &str, port: u16) -> Origin {
        Origin {
            scheme: "http".into(),
            host: host.into(),
            port,
        }
    }
}

impl fmt::Display for Origin {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}://{}:{}", self.scheme, self.host, self.port)
    }
}

impl FromStr for Origin {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Origin::parse(s).ok_or_else(|| {
            format!("{s:?} is not an origin: expected http(s)://HOST[:PORT], e.g. http://192.168.1.20:8000")
        })
    }
}

/// Splits `host[:port]` (`[v6]:port` for IPv6); the host comes back normalised.
fn split_authority(authority: &str, default_port: u16) -> Option<(String, u16)> {
    let (host, port) = if let Some(rest) = authority.strip_prefix('[') {
        let (v6, after) = rest.split_once(']')?;
        let ip: std::net::Ipv6Addr = v6.parse().ok()?;
        (canonical_ip(IpAddr::V6(ip)), after)
    } else {
        let (name, after) = match authority.find(':') {
            Some(i) => authority.split_at(i),
            None => (authority, ""),
        };
        (normalise_name(name)?, after)
    };
    let port = match port.strip_prefix(':') {
        None if port.is_empty() => default_port,
        Some(p) if !p.is_empty() && p.bytes().all(|b| b.is_ascii_digit()) => p.parse().ok()?,
        _ => return None,
    };
    Some((host, port))
}

/// A host name or IPv4 literal, lower case; `None` if it has characters no host name has.
fn normalise_name(name: &str) -> Option<String> {
    let ok = |b: u8| b.is_ascii_alphanumeric() || b == b'-' || b == b'.' || b == b'_';
    if name.is_empty() || !name.bytes().all(ok) {
        return None;
    }
    Some(match name.parse::<std::net::Ipv4Addr>() {
        Ok(ip) => ip.to_string(),
        Err(_) => name.to_ascii_lowercase(),
    })
}

fn canonical_ip(ip: IpAddr) -> String {
    match ip {
        IpAddr::V4(v4) => v4.to_string(),
        IpAddr::V6(v6) => format!("[{v6}]"),
    }
}

/// Whether a normalised host is an IP literal: such a host cannot be a rebound DNS name.
fn is_ip_literal(host: &str) -> bool {
    host.starts_with('[') || host.parse::<std::net::Ipv4Addr>().is_ok()
}

/// Refuses to serve beyond loopback without a token: anyone on the network could watch.
pub fn check_bind(addr: SocketAddr, token: Option<&str>) -> Result<()> {
    if token.is_none() && !addr.ip().is_loopback() {
        return Err(LiveError::Usage(format!(
            "refusing to serve on {addr} without an access token: anyone who can reach it could \
             watch the stream. Pass --token TOKEN (or set MOUTHPIECE_TOKEN; e.g. a token from \
             `openssl rand -hex 16`) and give clients ?token=TOKEN, or serve on 127.0.0.1"
        )));
    }
    Ok(())
}

/// A token must survive a URL and a header unescaped and not be guessable in a few tries.
pub fn check_token(token: &str) -> Result<()> {
    if !TOKEN_LEN.contains(&token.len()) || !token.bytes().all(|b| b.is_ascii_graphic()) {
        return Err(LiveError::Usage(format!(
            "the access token must be {} to {} printable ASCII characters without spaces \
             (e.g. from `openssl rand -hex 16`)",
            TOKEN_LEN.start(),
            TOKEN_LEN.end()
        )));
    }
    Ok(())
}

/// The request headers and query that decide access (raw, as received).
#[derive(Debug, Clone, Copy, Default)]
pub struct RequestParts<'a> {
    /// The `Host` header.
    pub host: Option<&'a [u8]>,
    /// The `Origin` header.
    pub origin: Option<&'a [u8]>,
    /// The `Authorization` header.
    pub authorization: Option<&'a [u8]>,
    /// The query string (for `token=`).
    pub query: Option<&'a str>,
}

/// Why a request is refused, or that it is not.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// The request may go on.
    Allowed,
    /// 403: a `Host` that could be a rebound DNS name (only checked without a token).
    UnknownHost,
    /// 403: sent by a page of another site.
    ForeignOrigin,
    /// 401: the token is missing or wrong.
    NoToken,
}

/// The access rules of one running server.
#[derive(Debug, Clone)]
pub struct Access {
    token: Option<String>,
    /// Origins whose pages may use the server besides the server's own.
    allowed: Vec<Origin>,
}

impl Access {
    /// Rules for a server bound to `bound` (its real port); `extra` comes from `--allow-origin`.
    pub fn new(bound: SocketAddr, token: Option<String>, extra: &[Origin]) -> Access {
        let port = bound.port();
        let mut allowed = vec![
            Origin::http_named("127.0.0.1", port),
            Origin::http_named("localhost", port),
            Origin::http_named("[::1]", port),
        ];
        if !bound.ip().is_unspecified() {
            allowed.push(Origin::http(bound));
        }
        allowed.extend_from_slice(extra);
        Access { token, allowed }
    }

    /// The access token, if the server has one.
    pub fn token(&self) -> Option<&str> {
        self.token.as_deref()
    }

    /// Host, then Origin, then token.
    pub fn check(&self, req: &RequestParts<'_>) -> Verdict {
        if self.token.is_none() && !self.host_allowed(req.host) {
            return Verdict::UnknownHost;
        }
        if !self.origin_allowed(req.origin, req.host) {
            return Verdict::ForeignOrigin;
        }
        match &self.token {
            Some(token) if !has_token(token, req) => Verdict::NoToken,
            _ => Verdict::Allowed,
        }
    }

    /// No Host (not a browser) is fine; a name must be `localhost` or an allowed origin's.
    fn host_allowed(&self, host: Option<&[u8]>) -> bool {
        let Some(host) = host else { return true };
        let Some((name, _)) = text(host).and_then(|h| split_authority(h, 80)) else {
            return false;
        };
        is_ip_literal(&name) || name == "localhost" || self.allowed.iter().any(|o| o.host == name)
    }

    /// No Origin (OBS, native clients) is fine; else it must be allowed, or be this very
    /// server as the browser addressed it (the page came from here). A name can be rebound,
    /// so that only counts for IP literals, or when the token is needed anyway.
    fn origin_allowed(&self, origin: Option<&[u8]>, host: Option<&[u8]>) -> bool {
        let Some(origin) = origin else { return true };
        let Some(origin) = text(origin).and_then(Origin::parse) else {
            return false;
        };
        if self.allowed.contains(&origin) {
            return true;
        }
        let host = host.and_then(text).and_then(|h| split_authority(h, 80));
        origin.scheme == "http"
            && (self.token.is_some() || is_ip_literal(&origin.host))
            && host == Some((origin.host.clone(), origin.port))
    }
}

fn text(bytes: &[u8]) -> Option<&str> {
    std::str::from_utf8(bytes).ok()
}

/// The token in `Authorization: Bearer …` or in the query's `token=`.
fn has_token(token: &str, req: &RequestParts<'_>) -> bool {
    let bearer = req.authorization.and_then(bearer_token);
    let in_query = req.query.and_then(query_token);
    // Both are compared (no short cut), so timing does not tell which one was tried.
    let a = bearer.is_some_and(|t| same_secret(t, token.as_bytes()));
    let b = in_query.is_some_and(|t| same_secret(&t, token.as_bytes()));
    a | b
}

/// `Bearer TOKEN` (the scheme in any case) → `TOKEN`.
pub fn bearer_token(header: &[u8]) -> Option<&[u8]> {
    let header = header.trim_ascii();
    let (scheme, rest) = header.split_at_checked(6)?;
    if !scheme.eq_ignore_ascii_case(b"bearer") || !rest.first()?.is_ascii_whitespace() {
        return None;
    }
    Some(rest.trim_ascii())
}

/// The percent-decoded value of the first `token=` in a query string. `+` stays `+`: tokens
/// have no spaces, and a token pasted into a URL unescaped must still match.
pub fn query_token(query: &str) -> Option<Vec<u8>> {
    let value = query.split('&').find_map(|kv| kv.strip_prefix("token="))?;
    percent_decode(value)
}

fn percent_decode(s: &str) -> Option<Vec<u8>> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes.get(i + 1..i + 3)?;
            let hex = std::str::from_utf8(hex).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Some(out)
}

/// Percent-encodes a query value (everything but RFC 3986's unreserved characters).
pub fn percent_encode(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for b in s.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// Compares every byte of the secret whatever the guess, so the time taken does not say how
/// much of a guess was right (only the guess's own length, which the guesser knows, matters).
pub fn same_secret(guess: &[u8], secret: &[u8]) -> bool {
    let mut diff = (guess.len() != secret.len()) as u8;
    for (i, s) in secret.iter().enumerate() {
        diff |= guess.get(i).copied().unwrap_or(0) ^ s;
    }
    std::hint::black_box(diff) == 0
}

#[cfg(test)]
mod tests {
    use super::*;

    fn o(s: &str) -> Origin {
        Origin::parse(s).unwrap()
    }

    #[test]
    fn origins_are_normalised() {
        assert_eq!(o("HTTP://LocalHost:7890"), o("http://localhost:7890/"));
        assert_eq!(o("http://example.com"), o("http://example.com:80"));
        assert_eq!(o("https://example.com").port, 443);
        assert_eq!(o("http://[0:0::1]:7890").host, "[::1]");
        for bad in [
            "null",
            "",
            "file://x",
            "http://",
            "http://a b",
            "http://x:",
            "http://x:99999",
            "http://x/path",
            "http://[::1",
            "http://::1:80",
            "http://user@x",
        ] {
            assert_eq!(Origin::parse(bad), None, "{bad:?}");
        }
    }

    #[test]
    fn tokens_are_read_from_header_and_query() {
        assert_eq!(bearer_token(b"Bearer abc"), Some(&b"abc"[..]));
        assert_eq!(bearer_token(b"  bearer   abc "), Some(&b"abc"[..]));
        assert_eq!(bearer_token(b"Basic abc"), None);
        assert_eq!(bearer_token(b"Bearerabc"), None);
        assert_eq!(bearer_token(b"Bear"), None);
        assert_eq!(query_token("size=4&token=a%2Bb+c"), Some(b"a+b+c".to_vec()));
        assert_eq!(query_token("token=%zz"), None);
        assert_eq!(query_token("xtoken=a"), None);
        assert_eq!(
            percent_decode(&percent_encode("a/b?c&d é")).unwrap(),
            "a/b?c&d é".as_bytes()
        );
    }

    #[test]
    fn secrets_compare_exactly() {
        assert!(same_secret(b"secret-1", b"secret-1"));
        assert!(!same_secret(b"secret-2", b"secret-1"));
        assert!(!same_secret(b"secret-1x", b"secret-1"));
        assert!(!same_secret(b"secret-", b"secret-1"));
        assert!(!same_secret(b"", b"secret-1"));
    }

    #[test]
    fn tokens_must_be_long_and_printable() {
        assert!(check_token("0123456789abcdef").is_ok());
        assert!(check_token("short").is_err());
        assert!(check_token("has a space").is_err());
        assert!(check_token(&"x".repeat(300)).is_err());
    }

    #[test]
    fn browsers_on_other_sites_and_rebound_names_are_refused() {
        let bound: SocketAddr = "127.0.0.1:7890".parse().unwrap();
        let access = Access::new(bound, None, &[o("http://studio.example:8000")]);
        let req = |host: &'static str, origin: Option<&'static str>| RequestParts {
            host: Some(host.as_bytes()),
            origin: origin.map(str::as_bytes),
            ..Default::default()
        };
        let cases = [
            ("127.0.0.1:7890", None, Verdict::Allowed),
            (
                "localhost:7890",
                Some("http://localhost:7890"),
                Verdict::Allowed,
            ),
            (
                "127.0.0.1:7890",
                Some("http://studio.example:8000"),
                Verdict::Allowed,
            ),
            (
                "127.0.0.1:7890",
                Some("http://evil.example"),
                Verdict::ForeignOrigin,
            ),
            ("127.0.0.1:7890", Some("null"), Verdict::ForeignOrigin),
            (
                "127.0.0.1:7890",
                Some("http://localhost:7891"),
                Verdict::ForeignOrigin,
            ),
            (
                "evil.example:7890",
                Some("http://evil.example:7890"),
                Verdict::UnknownHost,
            ),
            ("evil.example:7890", None, Verdict::UnknownHost),
            // The server addressed by another of its IPs: its own page.
            (
                "10.0.0.5:7890",
                Some("http://10.0.0.5:7890"),
                Verdict::Allowed,
            ),
            (
                "10.0.0.5:7890",
                Some("http://10.0.0.6:7890"),
                Verdict::ForeignOrigin,
            ),
        ];
        for (host, origin, verdict) in cases {
            assert_eq!(
                access.check(&req(host, origin)),
                verdict,
                "{host} {origin:?}"
            );
        }
    }

    #[test]
    fn a_token_is_needed_once_set() {
        let bound: SocketAddr = "0.0.0.0:7890".parse().unwrap();
        let access = Access::new(bound, Some("secret-token".into()), &[]);
        let mut req = RequestParts {
            host: Some(b"mybox.lan:7890"),
            ..Default::default()
        };
        assert_eq!(access.check(&req), Verdict::NoToken);
        req.query = Some("size=3&token=secret-token");
        assert_eq!(access.check(&req), Verdict::Allowed);
        req.query = Some("token=secret-tokex");
        assert_eq!(access.check(&req), Verdict::NoToken);
        req.authorization = Some(b"Bearer secret-token");
        assert_eq!(access.check(&req), Verdict::Allowed);
        // The page as served by this machine under its name (OBS on another computer).
        req.origin = Some(b"http://mybox.lan:7890");
        assert_eq!(access.check(&req), Verdict::Allowed);
        req.origin = Some(b"http://evil.example:7890");
        assert_eq!(access.check(&req), Verdict::ForeignOrigin);
    }

    #[test]
    fn serving_beyond_loopback_needs_a_token() {
        assert!(check_bind("127.0.0.1:7890".parse().unwrap(), None).is_ok());
        assert!(check_bind("[::1]:7890".parse().unwrap(), None).is_ok());
        let err = check_bind("0.0.0.0:7890".parse().unwrap(), None).unwrap_err();
        assert!(err.to_string().contains("--token"));
        assert!(check_bind("0.0.0.0:7890".parse().unwrap(), Some("secret-token")).is_ok());
    }
}
