//! The VRPN wire format (vrpn_Connection, as of VRPN 07.35), big-endian throughout.
//!
//! * **Cookie**: 24 bytes each way when the TCP connection opens:
//!   `vrpn: ver. 07.35` (16 bytes), two spaces, a digit (the remote-logging mode, `0`),
//!   NUL-padded. The major version (`07`) must match; a different minor is accepted.
//! * **Message**: a 24-byte header — `u32` length (24 plus the body's *unpadded*
//!   length), `u32` seconds and `u32` microseconds of the sender's clock, `i32` sender
//!   id, `i32` message type id, then 4 bytes that mainline VRPN leaves unset (or uses
//!   for a sequence number) — then the body, padded with anything to a multiple of 8.
//!   A TCP stream or a UDP datagram carries one or more messages back to back.
//! * **System messages** (negative type ids): `-1` sender description and `-2` type
//!   description (the id described travels in the *sender* field; the body is a `u32`
//!   length that counts a NUL, then the name and the NUL), `-3` UDP description (the
//!   sender field is the client's UDP port, the body its IP address, NUL-terminated),
//!   `-4` log description, `-5` disconnect.
//! * **`vrpn_Tracker Pos_Quat`**: `i32` sensor, 4 bytes of padding, `f64[3]` position,
//!   `f64[4]` quaternion in the order `x y z w` (VRPN's quatlib order; a protocol note
//!   that says `w x y z` does not match what VRPN servers send).

use thiserror::Error;

/// The version this client speaks.
pub const MAGIC: &str = "vrpn: ver. 07.35";
/// What every cookie starts with.
pub const MAGIC_PREFIX: &str = "vrpn: ver. ";
/// The cookie's length on the wire.
pub const COOKIE_LEN: usize = 24;
/// A message header's length, padding included.
pub const HEADER_LEN: usize = 24;
/// Largest message this client accepts (a tracker report is 88 bytes).
pub const MAX_MESSAGE: usize = 1 << 20;

/// System message type: sender description.
pub const SENDER_DESCRIPTION: i32 = -1;
/// System message type: message type description.
pub const TYPE_DESCRIPTION: i32 = -2;
/// System message type: the client's UDP address.
pub const UDP_DESCRIPTION: i32 = -3;
/// System message type: the peer is closing the connection.
pub const DISCONNECT: i32 = -5;
/// The tracker pose report's type name.
pub const POS_QUAT: &str = "vrpn_Tracker Pos_Quat";

/// Why bytes were refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum WireError {
    /// The cookie does not start with `vrpn: ver. `.
    #[error("not a VRPN server: cookie {0:?}")]
    NotVrpn(String),
    /// The cookie's major version differs from 07.
    #[error("VRPN version mismatch: the server speaks {server:?}, bomi speaks {MAGIC:?}")]
    Version {
        /// The server's version text.
        server: String,
    },
    /// A header's length is below the header's or above [`MAX_MESSAGE`].
    #[error("message length {0} is impossible")]
    Length(u32),
    /// A body is shorter than its type needs, or its string runs past its end.
    #[error("{what}: body of {len} bytes is too short")]
    Short {
        /// The message.
        what: &'static str,
        /// Its body length.
        len: usize,
    },
    /// A name is not UTF-8.
    #[error("a name is not UTF-8")]
    Name,
}

/// This client's cookie.
pub fn cookie() -> [u8; COOKIE_LEN] {
    let mut c = [0u8; COOKIE_LEN];
    let text = format!("{MAGIC}  0");
    c[..text.len()].copy_from_slice(text.as_bytes());
    c
}

/// Checks the server's cookie; returns its version text (`07.35`).
pub fn check_cookie(c: &[u8]) -> Result<String, WireError> {
    let text: String = c
        .iter()
        .take_while(|&&b| b != 0)
        .map(|&b| b as char)
        .collect();
    let Some(rest) = text.strip_prefix(MAGIC_PREFIX) else {
        return Err(WireError::NotVrpn(text));
    };
    let version = rest.split_whitespace().next().unwrap_or("").to_string();
    let ours = &MAGIC[MAGIC_PREFIX.len()..];
    let major = |v: &str| v.split('.').next().map(str::to_string);
    if major(&version) != major(ours) || version.split('.').count() != 2 {
        return Err(WireError::Version { server: version });
    }
    Ok(version)
}

/// One message, borrowing its body.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Message<'a> {
    /// The sender's clock: seconds.
    pub sec: u32,
    /// The sender's clock: microseconds.
    pub usec: u32,
    /// Sender id (for descriptions: the id described; for UDP descriptions: the port).
    pub sender: i32,
    /// Message type id.
    pub kind: i32,
    /// The body, without padding.
    pub body: &'a [u8],
}

impl Message<'_> {
    /// The sender's clock in seconds.
    pub fn time(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.usec) * 1e-6
    }
}

fn be_u32(b: &[u8], at: usize) -> u32 {
    u32::from_be_bytes([b[at], b[at + 1], b[at + 2], b[at + 3]])
}

/// The first message of `buf` and the bytes it takes (padding included); `Ok(None)`
/// when `buf` does not hold all of it yet.
pub fn next_message(buf: &[u8]) -> Result<Option<(Message<'_>, usize)>, WireError> {
    if buf.len() < 4 {
        return Ok(None);
    }
    let len = be_u32(buf, 0);
    let n = len as usize;
    if !(HEADER_LEN..=MAX_MESSAGE).contains(&n) {
        return Err(WireError::Length(len));
    }
    let padded = n.div_ceil(8) * 8;
    if buf.len() < padded {
        return Ok(None);
    }
    let m = Message {
        sec: be_u32(buf, 4),
        usec: be_u32(buf, 8),
        sender: be_u32(buf, 12) as i32,
        kind: be_u32(buf, 16) as i32,
        body: &buf[HEADER_LEN..n],
    };
    Ok(Some((m, padded)))
}

/// Appends a message (header, body, padding) to `out`.
pub fn encode_message(out: &mut Vec<u8>, sender: i32, kind: i32, body: &[u8]) {
    let len = (HEADER_LEN + body.len()) as u32;
    for v in [len, 0, 0, sender as u32, kind as u32, 0] {
        out.extend_from_slice(&v.to_be_bytes());
    }
    out.extend_from_slice(body);
    out.resize(out.len().div_ceil(8) * 8, 0);
}

/// A sender or type description's body: `u32` length counting the NUL, name, NUL.
pub fn description_body(name: &str) -> Vec<u8> {
    let mut b = ((name.len() + 1) as u32).to_be_bytes().to_vec();
    b.extend_from_slice(name.as_bytes());
    b.push(0);
    b
}

/// The name in a description body (up to the first NUL, within the declared length).
pub fn parse_description(body: &[u8]) -> Result<&str, WireError> {
    let short = WireError::Short {
        what: "description",
        len: body.len(),
    };
    if body.len() < 4 {
        return Err(short);
    }
    let n = be_u32(body, 0) as usize;
    let bytes = body.get(4..4usize.saturating_add(n)).ok_or(short)?;
    let end = bytes.iter().position(|&b| b == 0).unwrap_or(bytes.len());
    std::str::from_utf8(&bytes[..end]).map_err(|_| WireError::Name)
}

/// A tracker pose report: sensor, position, quaternion `[x, y, z, w]` (not checked for
/// finiteness here).
pub fn parse_pos_quat(body: &[u8]) -> Result<(i32, [f64; 3], [f64; 4]), WireError> {
    if body.len() < 64 {
        return Err(WireError::Short {
            what: POS_QUAT,
            len: body.len(),
        });
    }
    let f = |i: usize| {
        let at = 8 + 8 * i;
        let mut a = [0u8; 8];
        a.copy_from_slice(&body[at..at + 8]);
        f64::from_be_bytes(a)
    };
    let sensor = be_u32(body, 0) as i32;
    Ok((sensor, [f(0), f(1), f(2)], [f(3), f(4), f(5), f(6)]))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cookies() {
        let c = cookie();
        assert_eq!(&c[..19], b"vrpn: ver. 07.35  0");
        assert_eq!(check_cookie(&c).unwrap(), "07.35");
        let mut other = c;
        other[14..16].copy_from_slice(b"10");
        assert_eq!(
            check_cookie(&other).unwrap(),
            "07.10",
            "another minor is fine"
        );
        let mut major = c;
        major[11..13].copy_from_slice(b"08");
        assert!(matches!(
            check_cookie(&major),
            Err(WireError::Version { .. })
        ));
        assert!(matches!(
            check_cookie(b"HTTP/1.1 400"),
            Err(WireError::NotVrpn(_))
        ));
    }

    #[test]
    fn messages_round_trip_and_bad_lengths_are_refused() {
        let mut out = Vec::new();
        encode_message(&mut out, 3, TYPE_DESCRIPTION, &description_body(POS_QUAT));
        let mut body = vec![0u8; 8];
        for v in [1.0f64, 2.0, 3.0, 0.0, 0.0, 0.0, 1.0] {
            body.extend(v.to_be_bytes());
        }
        body[..4].copy_from_slice(&2i32.to_be_bytes());
        encode_message(&mut out, 0, 5, &body);
        assert_eq!(out.len() % 8, 0);
        let (m, n) = next_message(&out).unwrap().unwrap();
        assert_eq!((m.sender, m.kind), (3, TYPE_DESCRIPTION));
        assert_eq!(parse_description(m.body).unwrap(), POS_QUAT);
        let (m2, n2) = next_message(&out[n..]).unwrap().unwrap();
        assert_eq!(n + n2, out.len());
        assert_eq!(
            parse_pos_quat(m2.body).unwrap(),
            (2, [1.0, 2.0, 3.0], [0.0, 0.0, 0.0, 1.0])
        );
        for cut in 0..n {
            assert!(next_message(&out[..cut]).unwrap().is_none(), "{cut}");
        }
        let mut bad = out.clone();
        bad[..4].copy_from_slice(&8u32.to_be_bytes());
        assert_eq!(next_message(&bad), Err(WireError::Length(8)));
        assert!(parse_pos_quat(&body[..63]).is_err());
        assert!(parse_description(&[0, 0, 0, 9, b'a']).is_err());
        assert!(parse_description(&[0, 0]).is_err());
    }
}
