//! Replay of a recorded session as a live source:
//! `replay://FILE[?speed=1&loop=false&segments=MAP.toml]`.
//!
//! `FILE` is a bomi recording (`.mcap`, read with [`bomi_io::recording::read_recording`],
//! crashed sessions included) or any motion-capture file `bomi import` reads (Motive
//! CSV, C3D, BVH, BIDS-Motion `*_motion.tsv`), whose bodies become segments through
//! `segments=MAP.toml` or else the suggested segment map (as `bomi import` does).
//!
//! Frames come at their recorded pace divided by `speed` (default 1, real time; `2` is
//! twice as fast; `0` is as fast as they are asked for). Each frame keeps its recorded
//! time as its source timestamp ([`SourceFrame::source_time`]); `frame.time` is the
//! local time since the source was opened, as for every source. Missing segments stay
//! missing. A recording's protocol phases are given with the frames they cover
//! ([`Source::phase`]). At the end the source is [finished](Source::finished) and the
//! session ends, unless `loop=true` starts it again.
//!
//! An absolute path is written after the scheme's two slashes:
//! `replay:///data/session.mcap`.

use std::path::Path;
use std::time::{Duration, Instant};

use bomi_core::body::BodyFrame;
use bomi_io::bids::read_motion_file;
use bomi_io::recording::{read_recording, suggested_map, PhaseMark};
use bomi_io::segments::read_segment_map;

use super::{Source, SourceFrame, SourceStats};
use crate::error::Result;
use crate::spec::Spec;

/// The replay source.
pub struct ReplaySource {
    frames: Vec<BodyFrame>,
    phases: Vec<PhaseMark>,
    speed: f64,
    looped: bool,
    next: usize,
    phase: Option<usize>,
    /// Wall-clock instant that recorded time `frames[0].time` maps to.
    origin: Instant,
    opened: Instant,
    done: bool,
    stats: SourceStats,
    describe: String,
}

impl ReplaySource {
    /// From a parsed `replay://` spec: reads the whole file.
    pub fn from_spec(spec: &Spec) -> Result<ReplaySource> {
        spec.allow_only(&["speed", "loop", "segments"])?;
        if spec.target.is_empty() {
            return Err(
                spec.error("expected `replay://FILE` (a .mcap recording or a motion-capture file)")
            );
        }
        let speed: f64 = spec.get_or("speed", 1.0)?;
        if !(speed.is_finite() && speed >= 0.0) {
            return Err(spec.error(format!(
                "speed must be ≥ 0 (0: as fast as possible), got {speed}"
            )));
        }
        let looped: bool = spec.get_or("loop", false)?;
        let path = Path::new(&spec.target);
        let is_mcap = path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("mcap"));
        let (frames, phases, what) = if is_mcap {
            if spec.get("segments").is_some() {
                return Err(
                    spec.error("`segments` applies to motion-capture files, not recordings")
                );
            }
            let rec = read_recording(path).map_err(|e| spec.error(e.to_string()))?;
            let frames: Vec<BodyFrame> = rec.frames.into_iter().map(|f| f.frame).collect();
            (frames, rec.phases, "bomi recording".to_string())
        } else {
            let take = read_motion_file(path).map_err(|e| spec.error(e.to_string()))?;
            let (map, how) = match spec.get("segments") {
                Some(m) => (
                    read_segment_map(Path::new(m)).map_err(|e| spec.error(e.to_string()))?,
                    format!("segment map {m}"),
                ),
                None => suggested_map(&take),
            };
            if map.is_empty() {
                return Err(spec.error(format!(
                    "no body of {} maps to a segment ({how}): pass `segments=MAP.toml`",
                    path.display()
                )));
            }
            (
                take.frames(&map),
                Vec::new(),
                format!("{} ({how})", take.format),
            )
        };
        if frames.is_empty() {
            return Err(spec.error(format!("{} holds no body frames", path.display())));
        }
        let now = Instant::now();
        let n = frames.len();
        Ok(ReplaySource {
            describe: format!(
                "replay of {} ({what}, {n} frames) at {}",
                path.display(),
                if speed == 0.0 {
                    "full speed".to_string()
                } else {
                    format!("{speed}× speed")
                }
            ),
            frames,
            phases,
            speed,
            looped,
            next: 0,
            phase: None,
            origin: now,
            opened: now,
            done: false,
            stats: SourceStats::default(),
        })
    }

    /// When frame `k` is due on the wall clock.
    fn due(&self, k: usize) -> Instant {
        let dt = (self.frames[k].time - self.frames[0].time).max(0.0) / self.speed;
        self.origin + Duration::from_secs_f64(dt.min(1e9))
    }

    /// Moves the current phase forward to the last mark at or before `t`.
    fn advance_phase(&mut self, t: f64) {
        let mut k = self.phase.map_or(0, |p| p + 1);
        while k < self.phases.len() && self.phases[k].time <= t {
            self.phase = Some(k);
            k += 1;
        }
    }
}

impl Source for ReplaySource {
    fn next_frame(&mut self, timeout: Duration) -> Result<Option<SourceFrame>> {
        if self.done {
            std::thread::sleep(timeout);
            return Ok(None);
        }
        if self.speed > 0.0 {
            let due = self.due(self.next);
            let now = Instant::now();
            if due > now + timeout {
                std::thread::sleep(timeout);
                return Ok(None);
            }
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        let k = self.next;
        let mut frame = self.frames[k].clone();
        let source_time = frame.time;
        let receive_time = Instant::now();
        frame.time = receive_time.duration_since(self.opened).as_secs_f64();
        self.advance_phase(source_time);
        self.next += 1;
        if self.next == self.frames.len() {
            if self.looped {
                self.next = 0;
                self.phase = None;
                self.origin = receive_time;
            } else {
                self.done = true;
            }
        }
        self.stats.packets += 1;
        self.stats.frames += 1;
        Ok(Some(SourceFrame {
            frame,
            source_time: Some(source_time),
            receive_time,
        }))
    }

    fn stats(&self) -> SourceStats {
        self.stats
    }

    fn describe(&self) -> String {
        self.describe.clone()
    }

    fn finished(&self) -> bool {
        self.done
    }

    fn phase(&self) -> Option<(&str, u32)> {
        self.phase
            .map(|p| (self.phases[p].label.as_str(), self.phases[p].rep))
    }
}
