//! # bomi-sim — simulation
//!
//! The synthetic participant and cohort, robot dynamics (fixed-wing, quadrotor,
//! manipulator), teleoperation tasks and the virtual operator (DESIGN.md §6–§7). No
//! network I/O.
//!
//! * [`participant`] — anthropometry, joints and ranges of motion, postures, forward
//!   kinematics to the 11 rigid-body poses;
//! * [`strategy`] — motion primitives, personal imitation strategies for any robot
//!   profile, and the motor, postural and tracking parameters of a person;
//! * [`performer`] — the body in motion: activations in, noisy motion-capture frames out
//!   (shared by the synthetic recording and the virtual operator);
//! * [`robot`] — the simulated robots (fixed-wing, quadrotor, Stäubli TX2-90 arm), one
//!   deterministic fixed-step model each behind the [`robot::Robot`] trait;
//! * [`task`] — teleoperation tasks as data (waypoint gates, peg-in-hole) and their
//!   metrics;
//! * [`operator`] — the task controllers, the virtual BoMI operator (the participant's
//!   body through the interface under test) and the remote-controller operator;
//! * [`trial`] — the closed-loop trial runner and its results;
//! * [`demo`] — the demo pipeline: a cohort through both representations and every method;
//! * [`questionnaire`] — synthetic NASA-TLX and preference answers for the demo's study;
//! * [`cohort`] — seeded participants and cohorts, and the synthetic recording of the
//!   imitation protocol.
//!
//! Everything is reproducible bit for bit: all randomness comes from
//! [`bomi_core::rng::Rng`] streams forked with fixed ids.

#![warn(missing_docs)]

pub mod cohort;
pub mod demo;
pub mod operator;
pub mod participant;
pub mod performer;
pub mod questionnaire;
pub mod robot;
pub mod strategy;
pub mod task;
pub mod trial;

pub use cohort::{Cohort, Participant, RecordingDataset, SyntheticRecording};
pub use participant::{Anthropometry, Joint, Posture, Sex, Side, Stance};
pub use performer::Performer;
pub use strategy::{MotorParams, PosturalParams, Primitive, Strategy, Style, TrackingParams};
