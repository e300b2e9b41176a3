//! # bomi-live — the real-time runtime
//!
//! Motion-capture sources, the shaping pipeline and its safety, robot sinks, the recorder
//! and clocks (DESIGN.md §8). The frame path never blocks on I/O and never allocates.
//!
//! * [`shaper`] — the safety shaper: deadzone, gain, clamp, rate limit, One-Euro filter,
//!   the arm / disarm / failsafe state machine;
//! * [`pipeline`] — body frame → features → mapping → shaper, allocation-free;
//! * [`source`] — where body frames come from (`synthetic://`, `vmc://`), with [`osc`]
//!   the OSC 1.0 decoder the VMC source uses;
//! * [`sink`] — where commands go (`stdout://`, `udp://`, `mavlink://`), with
//!   [`mavlink`] the MAVLink v2 encoder;
//! * [`recorder`] — the session's MCAP recording behind a bounded queue that drops and
//!   counts;
//! * [`latency`] — allocation-free latency percentiles of the frame path;
//! * [`signal`] — Ctrl-C as a flag the run loop polls.

#![warn(missing_docs)]

pub mod error;
pub mod latency;
pub mod mavlink;
pub mod osc;
pub mod pipeline;
pub mod recorder;
#[cfg(feature = "ros2")]
pub mod ros2;
pub mod runner;
pub mod shaper;
pub mod signal;
pub mod sink;
pub mod source;
pub mod spec;

pub use error::{LiveError, Result};
pub use pipeline::Pipeline;
pub use shaper::{FailsafeReason, OneEuroConfig, Shaper, ShaperConfig, ShaperState};
