//! # bomi-io — file formats
//!
//! Every file format bomi reads or writes. Method logic lives in `bomi-core`.
//!
//! * [`table`] — feature tables (TSV/CSV, DESIGN.md §10), read into a
//!   [`bomi_core::dataset::Dataset`] (or, for `bomi apply`, time and features only) with
//!   errors that name the file, line and column; datasets and commands written back in
//!   the same format, bit-exactly;
//! * [`poses`] — raw body poses as a table (positions and quaternions per segment);
//! * [`report`] — the study report: `report.html` with SVG figures, `summary.json` and the
//!   terminal table, laid out from [`bomi_core::analysis::DatasetRecord`]s.
//! * [`mocap`] — the common form of an imported motion-capture take ([`mocap::MocapTake`]),
//!   axis conversions to bomi's z-up frame, and the importers' error type;
//! * [`motive`] — OptiTrack Motive CSV exports (format 1.1 to 1.24);
//! * [`c3d`] — C3D files (own reader: Intel, DEC and MIPS, float and integer storage,
//!   three-point 6-DoF segments);
//! * [`bvh`] — BVH files (own parser and forward kinematics);
//! * [`segments`] — default segment maps (Motive, CMU, Biovision, ART names) and the
//!   suggestion of one for a take.
//! * [`recording`] — session recordings in MCAP (body frames, commands, phases, events,
//!   Foxglove transforms), written crash-safely and read back even after a crash;
//!   `recover` rebuilds a file whose summary is missing;
//! * [`study`] — study folders (BIDS-like: participants, sessions, recordings, mappings,
//!   evaluations, `trials.tsv`, `questionnaires.tsv`), read back with their problems;
//! * [`bids`] — BIDS-Motion (`*_motion.tsv`, `*_channels.tsv`, `*_motion.json`) export
//!   and import.

pub mod bids;
pub mod bvh;
pub mod c3d;
mod decimal;
pub mod mocap;
pub mod motive;
pub mod poses;
pub mod recording;
/// The study report (HTML with SVG figures, `summary.json`, terminal table).
pub mod report;
pub mod segments;
pub mod study;
pub mod table;
