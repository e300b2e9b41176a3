//! An allocation-free walk over a NatNet FrameOfData payload (message id 7), for the
//! bitstream layouts of NatNet 3.0/3.1, 4.0 and 4.1.
//!
//! The layout (little-endian), as the NatNet SDK's packet description gives it:
//!
//! | section | each entry |
//! |---|---|
//! | `i32` frame number | |
//! | marker sets: `i32` count | NUL-terminated name, `i32` n, n × `f32[3]` |
//! | unlabeled markers: `i32` count | `f32[3]` |
//! | rigid bodies: `i32` count | `i32` id, `f32[3]` position, `f32[4]` quaternion `x y z w`, `f32` mean marker error, `u16` params (bit 0: tracking valid) — 38 bytes |
//! | skeletons: `i32` count | `i32` id, `i32` n, n rigid bodies as above (the bones) |
//! | assets (4.1 only): `i32` count | skipped by its size |
//! | labeled markers: `i32` count | 26 bytes (id, position, size, params, residual) |
//! | force plates, then devices: `i32` count | `i32` id, `i32` channels, each `i32` n and n × `f32` |
//! | timing | `u32` timecode, `u32` subframe, `f64` timestamp (s), 3 × `u64` camera clocks, (4.1: 2 × `u32` precision timestamp), `u16` params, `i32` terminator (0) |
//!
//! From 4.1 every section count is followed by an `i32` byte size of the section's
//! entries. Sections bomi does not read are skipped by that size; the rigid-body and
//! skeleton sections must consume exactly their declared size, so that a layout bomi
//! does not know is refused rather than misread.
//!
//! Nothing is allocated and nothing is trusted: every count is checked against the
//! bytes that remain before it is used, and a negative count, a short read or a section
//! of the wrong size is an error naming the offset. Trailing bytes after the
//! terminator are tolerated (servers have padded datagrams).

use thiserror::Error;

/// Bytes of one rigid body (or skeleton bone) in a frame.
pub const RIGID_BODY_BYTES: usize = 38;
/// Bytes of one labeled marker in a frame.
pub const LABELED_MARKER_BYTES: usize = 26;

/// A frame layout bomi reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// NatNet 3.0 and 3.1.
    V3,
    /// NatNet 4.0.
    V4_0,
    /// NatNet 4.1: sized sections, assets, precision timestamps.
    V4_1,
}

impl Layout {
    /// The layout of protocol version `major.minor`, if bomi reads it.
    pub fn for_version(major: u8, minor: u8) -> Option<Layout> {
        match (major, minor) {
            (3, 0 | 1) => Some(Layout::V3),
            (4, 0) => Some(Layout::V4_0),
            (4, 1) => Some(Layout::V4_1),
            _ => None,
        }
    }

    fn sized(self) -> bool {
        self == Layout::V4_1
    }
}

/// Why a frame payload was refused.
#[derive(Debug, Clone, PartialEq, Eq, Error)]
pub enum FrameError {
    /// The payload ended inside a field.
    #[error("truncated at byte {offset}: {need} more bytes needed")]
    Truncated {
        /// Offset of the field.
        offset: usize,
        /// Bytes the field needs.
        need: usize,
    },
    /// A count was negative or larger than the bytes left could hold.
    #[error("{section} count {count} at byte {offset} is impossible")]
    BadCount {
        /// The section.
        section: &'static str,
        /// The count read.
        count: i64,
        /// Offset of the count.
        offset: usize,
    },
    /// A 4.1 section's entries did not fill exactly its declared size.
    #[error("{section} section declares {declared} bytes, its entries take {consumed}")]
    SectionSize {
        /// The section.
        section: &'static str,
        /// Declared size.
        declared: usize,
        /// Bytes the entries took.
        consumed: usize,
    },
    /// A marker set's name has no NUL terminator.
    #[error("unterminated marker set name at byte {offset}")]
    Unterminated {
        /// Offset of the name.
        offset: usize,
    },
    /// The terminator after the timing fields is not zero.
    #[error("frame terminator {value} is not 0")]
    Terminator {
        /// The value read.
        value: i32,
    },
}

/// Where a rigid body of the frame comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BodyKind {
    /// A stand-alone rigid body (id as in MODELDEF).
    RigidBody,
    /// A bone of skeleton `skeleton` (its id as on the wire).
    Bone {
        /// The skeleton's id.
        skeleton: i32,
    },
}

/// One rigid body or bone as sent, in the server's axes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WireBody {
    /// The streaming id (for bones, possibly `skeleton << 16 | bone`).
    pub id: i32,
    /// Position, metres.
    pub position: [f32; 3],
    /// Quaternion `[x, y, z, w]`.
    pub orientation: [f32; 4],
    /// Whether the tracker solved this body in this frame (params bit 0).
    pub tracking_valid: bool,
}

/// What the walk returns besides the bodies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FrameInfo {
    /// The frame number.
    pub frame_number: i32,
    /// The server's timestamp, s (Motive: since it started streaming).
    pub timestamp: f64,
}

struct Reader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], FrameError> {
        if self.bytes.len() - self.pos < n {
            return Err(FrameError::Truncated {
                offset: self.pos,
                need: n,
            });
        }
        let s = &self.bytes[self.pos..self.pos + n];
        self.pos += n;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], FrameError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }

    fn i32(&mut self) -> Result<i32, FrameError> {
        self.array().map(i32::from_le_bytes)
    }

    fn f32(&mut self) -> Result<f32, FrameError> {
        self.array().map(f32::from_le_bytes)
    }

    fn remaining(&self) -> usize {
        self.bytes.len() - self.pos
    }

    /// A count of entries at least `min_entry` bytes each.
    fn count(&mut self, section: &'static str, min_entry: usize) -> Result<usize, FrameError> {
        let offset = self.pos;
        let c = self.i32()?;
        let ok = usize::try_from(c)
            .ok()
            .filter(|&n| n.saturating_mul(min_entry.max(1)) <= self.remaining());
        ok.ok_or(FrameError::BadCount {
            section,
            count: i64::from(c),
            offset,
        })
    }

    fn skip_cstr(&mut self) -> Result<(), FrameError> {
        let offset = self.pos;
        let n = self.bytes[self.pos..]
            .iter()
            .position(|&b| b == 0)
            .ok_or(FrameError::Unterminated { offset })?;
        self.pos += n + 1;
        Ok(())
    }

    fn body(&mut self) -> Result<WireBody, FrameError> {
        let id = self.i32()?;
        let mut position = [0f32; 3];
        for v in &mut position {
            *v = self.f32()?;
        }
        let mut orientation = [0f32; 4];
        for v in &mut orientation {
            *v = self.f32()?;
        }
        let _mean_error = self.f32()?;
        let params = u16::from_le_bytes(self.array()?);
        Ok(WireBody {
            id,
            position,
            orientation,
            tracking_valid: params & 1 == 1,
        })
    }
}

/// Walks one section: reads its count (and, sized, its size), then `entries` reads the
/// entries from a reader over exactly the section (sized) or the rest of the payload.
fn section(
    r: &mut Reader<'_>,
    layout: Layout,
    name: &'static str,
    min_entry: usize,
    mut entries: impl FnMut(&mut Reader<'_>, usize) -> Result<(), FrameError>,
) -> Result<(), FrameError> {
    let count = r.count(name, min_entry)?;
    if !layout.sized() {
        return entries(r, count);
    }
    let declared = r.count(name, 1)?;
    let mut sub = Reader {
        bytes: r.take(declared)?,
        pos: 0,
    };
    entries(&mut sub, count)?;
    if sub.pos != declared {
        return Err(FrameError::SectionSize {
            section: name,
            declared,
            consumed: sub.pos,
        });
    }
    Ok(())
}

/// Skips force-plate or device entries: id, channels, each a counted run of `f32`.
fn skip_channels(r: &mut Reader<'_>, count: usize, name: &'static str) -> Result<(), FrameError> {
    for _ in 0..count {
        r.take(4)?;
        let channels = r.count(name, 4)?;
        for _ in 0..channels {
            let n = r.count(name, 4)?;
            r.take(4 * n)?;
        }
    }
    Ok(())
}

/// Walks a FrameOfData `payload` (after the 4-byte message header) of `layout`, calling
/// `on_body` for every rigid body and skeleton bone in wire order. On an error some
/// bodies may already have been reported: the caller discards the frame.
pub fn walk_frame(
    payload: &[u8],
    layout: Layout,
    mut on_body: impl FnMut(BodyKind, &WireBody),
) -> Result<FrameInfo, FrameError> {
    let mut r = Reader {
        bytes: payload,
        pos: 0,
    };
    let frame_number = r.i32()?;
    section(&mut r, layout, "marker set", 5, |r, n| {
        for _ in 0..n {
            r.skip_cstr()?;
            let markers = r.count("marker", 12)?;
            r.take(12 * markers)?;
        }
        Ok(())
    })?;
    section(&mut r, layout, "unlabeled marker", 12, |r, n| {
        r.take(12 * n).map(|_| ())
    })?;
    section(&mut r, layout, "rigid body", RIGID_BODY_BYTES, |r, n| {
        for _ in 0..n {
            let b = r.body()?;
            on_body(BodyKind::RigidBody, &b);
        }
        Ok(())
    })?;
    section(&mut r, layout, "skeleton", 8, |r, n| {
        for _ in 0..n {
            let skeleton = r.i32()?;
            let bones = r.count("skeleton bone", RIGID_BODY_BYTES)?;
            for _ in 0..bones {
                let b = r.body()?;
                on_body(BodyKind::Bone { skeleton }, &b);
            }
        }
        Ok(())
    })?;
    if layout == Layout::V4_1 {
        // Assets: only ever skipped, by their declared size.
        r.count("asset", 0)?;
        let size = r.count("asset", 1)?;
        r.take(size)?;
    }
    section(
        &mut r,
        layout,
        "labeled marker",
        LABELED_MARKER_BYTES,
        |r, n| r.take(LABELED_MARKER_BYTES * n).map(|_| ()),
    )?;
    section(&mut r, layout, "force plate", 8, |r, n| {
        skip_channels(r, n, "force plate")
    })?;
    section(&mut r, layout, "device", 8, |r, n| {
        skip_channels(r, n, "device")
    })?;
    r.take(8)?; // timecode, subframe
    let timestamp = f64::from_le_bytes(r.array()?);
    r.take(24)?; // camera mid-exposure, data received, transmit
    if layout == Layout::V4_1 {
        r.take(8)?; // precision timestamp
    }
    r.take(2)?; // frame params
    let value = r.i32()?;
    if value != 0 {
        return Err(FrameError::Terminator { value });
    }
    Ok(FrameInfo {
        frame_number,
        timestamp,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4.0 frame built by hand: one marker set, one rigid body, one skeleton bone.
    fn hand_frame() -> Vec<u8> {
        let mut b = Vec::new();
        b.extend(5i32.to_le_bytes()); // frame number
        b.extend(1i32.to_le_bytes()); // marker sets
        b.extend(b"Set\0");
        b.extend(1i32.to_le_bytes());
        b.extend([0u8; 12]);
        b.extend(0i32.to_le_bytes()); // unlabeled
        b.extend(1i32.to_le_bytes()); // rigid bodies
        body(&mut b, 3, [1.0, 2.0, 3.0], 1);
        b.extend(1i32.to_le_bytes()); // skeletons
        b.extend(9i32.to_le_bytes());
        b.extend(1i32.to_le_bytes());
        body(&mut b, (9 << 16) | 2, [0.5, 0.0, 0.0], 0);
        b.extend(0i32.to_le_bytes()); // labeled markers
        b.extend(1i32.to_le_bytes()); // force plates
        b.extend(1i32.to_le_bytes());
        b.extend(2i32.to_le_bytes()); // two channels
        b.extend(1i32.to_le_bytes());
        b.extend(1.5f32.to_le_bytes());
        b.extend(0i32.to_le_bytes());
        b.extend(0i32.to_le_bytes()); // devices
        b.extend([0u8; 8]);
        b.extend(12.25f64.to_le_bytes());
        b.extend([0u8; 24 + 2]);
        b.extend(0i32.to_le_bytes());
        b
    }

    fn body(b: &mut Vec<u8>, id: i32, p: [f32; 3], params: u16) {
        b.extend(id.to_le_bytes());
        for v in p.iter().chain(&[0.0, 0.0, 0.0, 1.0, 0.0]) {
            b.extend(v.to_le_bytes());
        }
        b.extend(params.to_le_bytes());
    }

    #[test]
    fn walks_a_hand_built_4_0_frame() {
        let f = hand_frame();
        let mut seen = Vec::new();
        let info = walk_frame(&f, Layout::V4_0, |k, b| seen.push((k, *b))).unwrap();
        assert_eq!(info.frame_number, 5);
        assert_eq!(info.timestamp, 12.25);
        assert_eq!(seen.len(), 2);
        assert_eq!(seen[0].0, BodyKind::RigidBody);
        assert_eq!(seen[0].1.position, [1.0, 2.0, 3.0]);
        assert!(seen[0].1.tracking_valid);
        assert_eq!(seen[1].0, BodyKind::Bone { skeleton: 9 });
        assert!(!seen[1].1.tracking_valid);
    }

    #[test]
    fn every_truncation_and_corruption_is_an_error_not_a_panic() {
        let f = hand_frame();
        for n in 0..f.len() {
            assert!(walk_frame(&f[..n], Layout::V4_0, |_, _| {}).is_err(), "{n}");
        }
        // A huge rigid-body count, a negative count, a missing NUL, a bad terminator.
        let mut big = f.clone();
        big[32..36].copy_from_slice(&i32::MAX.to_le_bytes());
        assert!(matches!(
            walk_frame(&big, Layout::V4_0, |_, _| {}),
            Err(FrameError::BadCount { .. })
        ));
        let mut neg = f.clone();
        neg[4..8].copy_from_slice(&(-1i32).to_le_bytes());
        assert!(walk_frame(&neg, Layout::V4_0, |_, _| {}).is_err());
        let mut term = f.clone();
        let n = term.len();
        term[n - 4] = 1;
        assert_eq!(
            walk_frame(&term, Layout::V4_0, |_, _| {}),
            Err(FrameError::Terminator { value: 1 })
        );
        // A 4.0 frame read as 4.1 misreads the sizes and is refused.
        assert!(walk_frame(&f, Layout::V4_1, |_, _| {}).is_err());
        // Trailing padding is tolerated.
        let mut padded = f;
        padded.extend([0u8; 8]);
        assert!(walk_frame(&padded, Layout::V4_0, |_, _| {}).is_ok());
    }

    #[test]
    fn layouts_by_version() {
        assert_eq!(Layout::for_version(3, 1), Some(Layout::V3));
        assert_eq!(Layout::for_version(4, 0), Some(Layout::V4_0));
        assert_eq!(Layout::for_version(4, 1), Some(Layout::V4_1));
        assert_eq!(Layout::for_version(2, 10), None);
        assert_eq!(Layout::for_version(4, 2), None);
    }
}
