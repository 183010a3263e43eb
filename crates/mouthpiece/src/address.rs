//! `--serve [ADDR]`: the address a page is served on, as a user writes it.

use std::net::{Ipv4Addr, SocketAddr, ToSocketAddrs};

use mouthpiece_live::outputs::server::DEFAULT_ADDR;

/// The port when only a host is given: that of the default address (the docs' URLs use it).
fn default_port() -> u16 {
    DEFAULT_ADDR
        .parse::<SocketAddr>()
        .expect("DEFAULT_ADDR is an address")
        .port()
}

/// Parses `7894`, `localhost`, `localhost:7894`, `studio.lan:7894`, `0.0.0.0:7894` or
/// `[::1]:7894`: a port alone means loopback, a host alone the default port. A host name is
/// resolved, preferring its IPv4 address (what browsers reach for `localhost`).
pub fn parse_serve_addr(text: &str) -> Result<SocketAddr, String> {
    let text = text.trim();
    if let Ok(port) = text.parse::<u16>() {
        return Ok(SocketAddr::from((Ipv4Addr::LOCALHOST, port)));
    }
    if let Ok(addr) = text.parse::<SocketAddr>() {
        return Ok(addr);
    }
    let with_port = match text.rsplit_once(':') {
        Some((_, port)) if port.parse::<u16>().is_ok() => text.to_string(),
        Some((_, port))
            if !text.contains(']') && !port.is_empty() && text.matches(':').count() == 1 =>
        {
            return Err(format!(
                "{text:?}: {port:?} is not a port number (1 to 65535)"
            ))
        }
        _ => format!(
            "{}:{}",
            text.trim_start_matches('[').trim_end_matches(']'),
            default_port()
        ),
    };
    let addrs: Vec<SocketAddr> = with_port
        .to_socket_addrs()
        .map_err(|e| {
            format!("{text:?} is not an address this machine can listen on ({e}); give PORT, HOST or HOST:PORT")
        })?
        .collect();
    addrs
        .iter()
        .find(|a| a.is_ipv4())
        .or(addrs.first())
        .copied()
        .ok_or_else(|| format!("{text:?} resolves to no address"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ports_hosts_and_addresses_are_accepted() {
        let local = |port| SocketAddr::from((Ipv4Addr::LOCALHOST, port));
        assert_eq!(parse_serve_addr("7894"), Ok(local(7894)));
        assert_eq!(parse_serve_addr("localhost"), Ok(local(default_port())));
        assert_eq!(parse_serve_addr("localhost:7894"), Ok(local(7894)));
        assert_eq!(parse_serve_addr("127.0.0.1:80"), Ok(local(80)));
        assert_eq!(
            parse_serve_addr("[::1]:7894"),
            Ok("[::1]:7894".parse().unwrap())
        );
        assert!(parse_serve_addr("localhost:http")
            .unwrap_err()
            .contains("not a port"));
        assert!(parse_serve_addr("no such host.invalid").is_err());
    }
}
