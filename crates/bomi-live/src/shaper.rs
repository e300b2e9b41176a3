//! The safety shaper: raw mapping output in, robot command out (DESIGN.md §8).
//!
//! # Per-DoF shaping, in this order
//!
//! 1. **deadzone** `δ ≥ 0` around 0 (the mapping's output at the neutral pose), shifted
//!    so the output is continuous: `v = 0` when `|u| ≤ δ`, else `v = sign(u)(|u| − δ)`;
//! 2. **gain** `g`: `v ← g v`;
//! 3. **One-Euro filter** (optional, Casiez, Roussel & Vogel, CHI 2012), shared
//!    parameters for every DoF: `α(f_c, Δt) = 1 / (1 + τ/Δt)`, `τ = 1/(2π f_c)`;
//!    `ẋ = (v − x̂_prev)/Δt`, `ẋ̂ = α(d_cutoff) ẋ + (1 − α(d_cutoff)) ẋ̂_prev`,
//!    `f_c = min_cutoff + β |ẋ̂|`, `x̂ = α(f_c) v + (1 − α(f_c)) x̂_prev`. The first sample
//!    after arming initialises it (`x̂ = v`, `ẋ̂ = 0`);
//! 4. **clamp** to the robot profile's `[min, max]`;
//! 5. **rate limit** `r` (units/s): the output moves towards the clamped target by at
//!    most `r Δt` per step, `Δt` the time since the previous step. Because the previous
//!    output is inside the range and the target too, the output stays inside it.
//!
//! # The state machine
//!
//! ```text
//!            arm() [calibrated, no fault]
//!   Disarmed ───────────────────────────────▶ Armed
//!      ▲  ◀──────────── disarm() ──────────────┘│
//!      │                                        │ fault: stale / invalid / uncalibrated
//!      │ fresh data for `recovery_hold`         ▼
//!      └───────────────────────────────── Failsafe { reason }
//! ```
//!
//! * **Disarmed** — the output is the profile's safe values; nothing but safe values can
//!   reach a robot. This is the initial state (after calibration).
//! * **Armed** — the output is the shaped command. Only an explicit [`Shaper::arm`] gets
//!   here, and it is refused while uncalibrated or in failsafe.
//! * **Failsafe { reason }** — the output is the profile's safe values (hover, level
//!   flight, zero twist), *at once*, with no rate limit: the robot's own controller
//!   smooths the transition, and a stale interface must not keep steering for the length
//!   of a ramp. Reasons: [`FailsafeReason::Stale`] (no valid command for more than
//!   `stale_timeout`, nothing arrived), [`FailsafeReason::InvalidFrame`] (frames kept
//!   arriving but none was valid — occluded segments, non-finite values — for more than
//!   `stale_timeout`), [`FailsafeReason::NotCalibrated`] (no neutral pose).
//!
//! Shorter gaps than `stale_timeout` (an occlusion of a few frames) *hold* the last
//! target; the failsafe engages on the first step more than `stale_timeout` after the last
//! valid command (a step exactly at the timeout still holds).
//!
//! **Recovery requires re-arming.** When the fault clears — valid commands arrive
//! continuously (no gap over `stale_timeout`) for `recovery_hold` (default 0.5 s) — the
//! shaper goes to *Disarmed*, not back to *Armed*. This is the safer choice: the operator
//! may have moved, turned away or left the capture volume during the outage, and a
//! drone near people must not start following their body again without a human decision.
//! The hold time stops a flickering stream from toggling states. Re-arming starts the
//! output from the safe values, so the rate limit ramps it to the operator's command.
//!
//! [`Shaper::disarm`] is immediate: the very next output is the safe values.
//!
//! Nothing here allocates after [`Shaper::new`], and no input (NaN, wrong length, time
//! going backwards) panics.

use std::fmt;

use bomi_core::robot::RobotProfile;

use crate::error::{LiveError, Result};

/// Shaping parameters of one DoF.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DofShaping {
    /// Half-width of the deadzone around 0, in the DoF's unit (≥ 0).
    pub deadzone: f64,
    /// Gain applied after the deadzone (finite).
    pub gain: f64,
    /// Largest rate of change of the output, units per second (`None`: unlimited).
    pub rate_limit: Option<f64>,
}

/// Parameters of the One-Euro filter (Casiez et al. 2012).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OneEuroConfig {
    /// Minimum cutoff frequency, Hz (> 0): the smoothing at rest.
    pub min_cutoff: f64,
    /// Speed coefficient β (≥ 0), in Hz per (unit/s): how fast the cutoff rises with speed.
    pub beta: f64,
    /// Cutoff of the derivative's low-pass, Hz (> 0); the paper uses 1 Hz.
    pub d_cutoff: f64,
}

impl Default for OneEuroConfig {
    /// `min_cutoff = 1 Hz, beta = 0.007, d_cutoff = 1 Hz` (the paper's starting point).
    fn default() -> Self {
        OneEuroConfig {
            min_cutoff: 1.0,
            beta: 0.007,
            d_cutoff: 1.0,
        }
    }
}

/// The shaper's configuration.
#[derive(Debug, Clone, PartialEq)]
pub struct ShaperConfig {
    /// One entry per DoF, in the profile's order.
    pub dofs: Vec<DofShaping>,
    /// The optional One-Euro filter.
    pub one_euro: Option<OneEuroConfig>,
    /// Longest time without a valid command before the failsafe engages, s (default 0.1).
    pub stale_timeout: f64,
    /// How long valid commands must keep arriving before a failsafe clears (to
    /// *Disarmed*), s (default 0.5).
    pub recovery_hold: f64,
}

/// The default stale timeout, s (DESIGN.md §8).
pub const DEFAULT_STALE_TIMEOUT: f64 = 0.1;
/// The default recovery hold, s.
pub const DEFAULT_RECOVERY_HOLD: f64 = 0.5;

impl ShaperConfig {
    /// The defaults for `profile`: no deadzone, gain 1, a rate limit of twice the DoF's
    /// range per second (a full sweep takes 0.5 s), no filter, stale timeout 0.1 s,
    /// recovery hold 0.5 s.
    pub fn for_profile(profile: &RobotProfile) -> ShaperConfig {
        ShaperConfig {
            dofs: profile
                .dofs
                .iter()
                .map(|d| DofShaping {
                    deadzone: 0.0,
                    gain: 1.0,
                    rate_limit: Some(2.0 * (d.max - d.min)),
                })
                .collect(),
            one_euro: None,
            stale_timeout: DEFAULT_STALE_TIMEOUT,
            recovery_hold: DEFAULT_RECOVERY_HOLD,
        }
    }

    /// Checks every parameter, naming the first bad one.
    pub fn validate(&self, n_dofs: usize) -> Result<()> {
        if self.dofs.len() != n_dofs {
            return Err(LiveError::Config(format!(
                "shaper has {} DoF entries for a robot with {n_dofs} DoFs",
                self.dofs.len()
            )));
        }
        for (j, d) in self.dofs.iter().enumerate() {
            if !(d.deadzone.is_finite() && d.deadzone >= 0.0) {
                return Err(LiveError::Config(format!(
                    "DoF {j}: deadzone must be finite and ≥ 0, got {}",
                    d.deadzone
                )));
            }
            if !d.gain.is_finite() {
                return Err(LiveError::Config(format!(
                    "DoF {j}: gain must be finite, got {}",
                    d.gain
                )));
            }
            if let Some(r) = d.rate_limit {
                if !(r.is_finite() && r > 0.0) {
                    return Err(LiveError::Config(format!(
                        "DoF {j}: rate limit must be finite and > 0 units/s, got {r}"
                    )));
                }
            }
        }
        if let Some(f) = &self.one_euro {
            let ok = f.min_cutoff.is_finite()
                && f.min_cutoff > 0.0
                && f.d_cutoff.is_finite()
                && f.d_cutoff > 0.0
                && f.beta.is_finite()
                && f.beta >= 0.0;
            if !ok {
                return Err(LiveError::Config(format!(
                    "One-Euro filter needs min_cutoff > 0, d_cutoff > 0 and beta ≥ 0, got {f:?}"
                )));
            }
        }
        if !(self.stale_timeout.is_finite() && self.stale_timeout > 0.0) {
            return Err(LiveError::Config(format!(
                "stale timeout must be finite and > 0 s, got {}",
                self.stale_timeout
            )));
        }
        if !(self.recovery_hold.is_finite() && self.recovery_hold >= 0.0) {
            return Err(LiveError::Config(format!(
                "recovery hold must be finite and ≥ 0 s, got {}",
                self.recovery_hold
            )));
        }
        Ok(())
    }
}

/// A per-DoF parameter that [`ShaperConfig::set_per_dof`] sets from text.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DofParam {
    /// [`DofShaping::deadzone`].
    Deadzone,
    /// [`DofShaping::gain`].
    Gain,
    /// [`DofShaping::rate_limit`] (`off` removes it).
    RateLimit,
}

impl DofParam {
    /// The parameter's name in messages.
    pub fn name(self) -> &'static str {
        match self {
            DofParam::Deadzone => "deadzone",
            DofParam::Gain => "gain",
            DofParam::RateLimit => "rate limit",
        }
    }
}

impl ShaperConfig {
    /// Sets `param` from `text`: one value for every DoF (`0.1`), or `dof=value` pairs
    /// separated by commas (`roll=0.1,pitch=0.2`; the other DoFs keep theirs). For the
    /// rate limit, `off` removes the limit. `names` are the robot's DoFs in profile
    /// order. Errors name the DoF or the value, and leave the configuration as it was.
    pub fn set_per_dof(&mut self, param: DofParam, text: &str, names: &[String]) -> Result<()> {
        if names.len() != self.dofs.len() {
            return Err(LiveError::Config(format!(
                "{} DoF names for a shaper of {} DoFs",
                names.len(),
                self.dofs.len()
            )));
        }
        let bad = |v: &str| {
            LiveError::Config(format!(
                "{}: `{v}` is not a number{}",
                param.name(),
                if param == DofParam::RateLimit {
                    " or `off`"
                } else {
                    ""
                }
            ))
        };
        let parse = |v: &str| -> Result<Option<f64>> {
            let v = v.trim();
            if param == DofParam::RateLimit && v.eq_ignore_ascii_case("off") {
                return Ok(None);
            }
            v.parse::<f64>().map(Some).map_err(|_| bad(v))
        };
        let mut next = self.clone();
        let mut set = |j: usize, v: Option<f64>| -> Result<()> {
            let d = &mut next.dofs[j];
            match (param, v) {
                (DofParam::Deadzone, Some(v)) => d.deadzone = v,
                (DofParam::Gain, Some(v)) => d.gain = v,
                (DofParam::RateLimit, v) => d.rate_limit = v,
                (_, None) => return Err(bad("off")),
            }
            Ok(())
        };
        if !text.contains('=') {
            let v = parse(text)?;
            for j in 0..names.len() {
                set(j, v)?;
            }
        } else {
            for pair in text.split(',') {
                let (name, v) = pair.split_once('=').ok_or_else(|| {
                    LiveError::Config(format!(
                        "{}: `{pair}` is not `dof=value` (e.g. `{}=0.1`)",
                        param.name(),
                        names.first().map_or("roll", |n| n.as_str())
                    ))
                })?;
                let name = name.trim();
                let j = names.iter().position(|n| n == name).ok_or_else(|| {
                    LiveError::Config(format!(
                        "{}: the robot has no DoF `{name}` (its DoFs: {})",
                        param.name(),
                        names.join(", ")
                    ))
                })?;
                set(j, parse(v)?)?;
            }
        }
        next.validate(names.len())?;
        *self = next;
        Ok(())
    }
}

impl OneEuroConfig {
    /// Parses `MIN_CUTOFF,BETA` (Hz, Hz per unit/s), the derivative cutoff at its
    /// default; errors say what is expected.
    pub fn parse(text: &str) -> Result<OneEuroConfig> {
        let bad = || {
            LiveError::Config(format!(
                "One-Euro filter: expected `MIN_CUTOFF,BETA` (e.g. `1.0,0.007`), got `{text}`"
            ))
        };
        let (a, b) = text.split_once(',').ok_or_else(bad)?;
        let c = OneEuroConfig {
            min_cutoff: a.trim().parse().map_err(|_| bad())?,
            beta: b.trim().parse().map_err(|_| bad())?,
            ..OneEuroConfig::default()
        };
        let probe = ShaperConfig {
            dofs: Vec::new(),
            one_euro: Some(c),
            stale_timeout: DEFAULT_STALE_TIMEOUT,
            recovery_hold: DEFAULT_RECOVERY_HOLD,
        };
        probe.validate(0)?;
        Ok(c)
    }
}

/// Why the shaper is in failsafe.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FailsafeReason {
    /// No data for longer than the stale timeout.
    Stale,
    /// Frames arrived but none gave a valid command for longer than the stale timeout.
    InvalidFrame,
    /// No neutral pose: the pipeline has not been calibrated.
    NotCalibrated,
}

impl FailsafeReason {
    /// `stale`, `invalid-frame` or `not-calibrated`.
    pub fn name(self) -> &'static str {
        match self {
            FailsafeReason::Stale => "stale",
            FailsafeReason::InvalidFrame => "invalid-frame",
            FailsafeReason::NotCalibrated => "not-calibrated",
        }
    }
}

/// The shaper's state after a step.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum ShaperState {
    /// Output = safe values; waiting for an explicit arm.
    Disarmed,
    /// Output = the shaped command.
    Armed,
    /// Output = safe values because of a fault.
    Failsafe {
        /// Why.
        reason: FailsafeReason,
    },
}

impl ShaperState {
    /// `disarmed`, `armed` or `failsafe`.
    pub fn name(self) -> &'static str {
        match self {
            ShaperState::Disarmed => "disarmed",
            ShaperState::Armed => "armed",
            ShaperState::Failsafe { .. } => "failsafe",
        }
    }

    /// Whether the output is the shaped command (only when armed).
    pub fn is_armed(self) -> bool {
        self == ShaperState::Armed
    }

    /// The failsafe reason, if in failsafe.
    pub fn reason(self) -> Option<FailsafeReason> {
        match self {
            ShaperState::Failsafe { reason } => Some(reason),
            _ => None,
        }
    }
}

impl fmt::Display for ShaperState {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ShaperState::Failsafe { reason } => write!(f, "failsafe ({})", reason.name()),
            s => f.write_str(s.name()),
        }
    }
}

/// Why [`Shaper::arm`] refused.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ArmRefused {
    /// The pipeline has no neutral pose.
    NotCalibrated,
    /// The shaper is in failsafe for this reason.
    Failsafe(FailsafeReason),
}

impl fmt::Display for ArmRefused {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ArmRefused::NotCalibrated => f.write_str("arming refused: not calibrated"),
            ArmRefused::Failsafe(r) => write!(f, "arming refused: in failsafe ({})", r.name()),
        }
    }
}

impl std::error::Error for ArmRefused {}

/// Counters of the shaper's life, for the session summary.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ShaperStats {
    /// Steps taken.
    pub steps: u64,
    /// Steps given a command that was invalid (wrong length, non-finite).
    pub invalid_inputs: u64,
    /// Transitions into failsafe (from armed or disarmed).
    pub failsafe_events: u64,
    /// Of those, the ones that interrupted an armed session.
    pub failsafe_while_armed: u64,
    /// Successful arms.
    pub arms: u64,
    /// Disarms (explicit).
    pub disarms: u64,
}

/// First-order low-pass with the One-Euro smoothing factor.
#[derive(Debug, Clone, Copy, Default)]
struct OneEuro {
    x: f64,
    dx: f64,
    init: bool,
}

/// The One-Euro smoothing factor `1 / (1 + τ/Δt)`, `τ = 1/(2π f_c)`.
pub fn one_euro_alpha(cutoff_hz: f64, dt: f64) -> f64 {
    let tau = 1.0 / (std::f64::consts::TAU * cutoff_hz);
    1.0 / (1.0 + tau / dt)
}

impl OneEuro {
    fn filter(&mut self, v: f64, dt: f64, c: &OneEuroConfig) -> f64 {
        if !self.init {
            self.init = true;
            self.x = v;
            self.dx = 0.0;
            return v;
        }
        if dt <= 0.0 {
            return self.x;
        }
        let raw_dx = (v - self.x) / dt;
        let ad = one_euro_alpha(c.d_cutoff, dt);
        self.dx = ad * raw_dx + (1.0 - ad) * self.dx;
        let cutoff = c.min_cutoff + c.beta * self.dx.abs();
        let a = one_euro_alpha(cutoff, dt);
        self.x = a * v + (1.0 - a) * self.x;
        self.x
    }
}

/// The safety shaper of one robot. See the [module docs](self) for the state machine.
#[derive(Debug, Clone)]
pub struct Shaper {
    config: ShaperConfig,
    min: Vec<f64>,
    max: Vec<f64>,
    safe: Vec<f64>,
    target: Vec<f64>,
    prev_out: Vec<f64>,
    filters: Vec<OneEuro>,
    filter_time: Option<f64>,
    prev_time: Option<f64>,
    last_fresh: Option<f64>,
    last_invalid: Option<f64>,
    fresh_since: Option<f64>,
    fault: Option<FailsafeReason>,
    armed: bool,
    calibrated: bool,
    state: ShaperState,
    stats: ShaperStats,
}

impl Shaper {
    /// A shaper for `profile` (validated) with `config` (validated against it). It
    /// starts uncalibrated (in failsafe, [`FailsafeReason::NotCalibrated`]) and disarmed.
    pub fn new(profile: &RobotProfile, config: ShaperConfig) -> Result<Shaper> {
        profile.validate()?;
        let d = profile.dim();
        config.validate(d)?;
        let safe: Vec<f64> = profile.dofs.iter().map(|x| x.safe_value()).collect();
        Ok(Shaper {
            min: profile.dofs.iter().map(|x| x.min).collect(),
            max: profile.dofs.iter().map(|x| x.max).collect(),
            target: safe.clone(),
            prev_out: safe.clone(),
            filters: vec![OneEuro::default(); d],
            safe,
            filter_time: None,
            prev_time: None,
            last_fresh: None,
            last_invalid: None,
            fresh_since: None,
            fault: Some(FailsafeReason::NotCalibrated),
            armed: false,
            calibrated: false,
            state: ShaperState::Failsafe {
                reason: FailsafeReason::NotCalibrated,
            },
            config,
            stats: ShaperStats::default(),
        })
    }

    /// Number of DoFs.
    pub fn dim(&self) -> usize {
        self.safe.len()
    }

    /// The configuration.
    pub fn config(&self) -> &ShaperConfig {
        &self.config
    }

    /// The profile's safe values (what every non-armed output is).
    pub fn safe_values(&self) -> &[f64] {
        &self.safe
    }

    /// The state after the last step (or arm / disarm).
    pub fn state(&self) -> ShaperState {
        self.state
    }

    /// The counters.
    pub fn stats(&self) -> ShaperStats {
        self.stats
    }

    /// The time after which the failsafe engages unless a valid command comes: the last
    /// valid command's time plus the stale timeout (`None` before the first one).
    pub fn stale_deadline(&self) -> Option<f64> {
        self.last_fresh.map(|t| t + self.config.stale_timeout)
    }

    /// Whether a neutral pose is set.
    pub fn is_calibrated(&self) -> bool {
        self.calibrated
    }

    /// Tells the shaper whether the pipeline has a neutral pose. Losing calibration
    /// disarms; gaining it does not arm.
    pub fn set_calibrated(&mut self, calibrated: bool) {
        if !calibrated && self.armed {
            self.disarm();
        }
        self.calibrated = calibrated;
    }

    /// Arms: the next steps output shaped commands. Refused while uncalibrated or in
    /// failsafe (including the recovery hold after one). The output starts from the safe
    /// values and the filter restarts.
    pub fn arm(&mut self) -> std::result::Result<(), ArmRefused> {
        if !self.calibrated {
            return Err(ArmRefused::NotCalibrated);
        }
        if let Some(r) = self.fault {
            return Err(ArmRefused::Failsafe(r));
        }
        if !self.armed {
            self.armed = true;
            self.stats.arms += 1;
            self.reset_outputs();
        }
        self.state = ShaperState::Armed;
        Ok(())
    }

    /// Disarms, immediately: the state becomes *Disarmed* (unless in failsafe) and every
    /// later output is the safe values until the next [`Shaper::arm`].
    pub fn disarm(&mut self) {
        if self.armed {
            self.stats.disarms += 1;
        }
        self.armed = false;
        self.reset_outputs();
        if self.fault.is_none() {
            self.state = ShaperState::Disarmed;
        }
    }

    fn reset_outputs(&mut self) {
        self.prev_out.copy_from_slice(&self.safe);
        self.target.copy_from_slice(&self.safe);
        for f in &mut self.filters {
            f.init = false;
        }
        self.filter_time = None;
    }

    /// Records that a frame arrived at `now` but gave no valid command (an occluded
    /// segment, a non-finite value), so that a failsafe it leads to says
    /// [`FailsafeReason::InvalidFrame`] rather than [`FailsafeReason::Stale`].
    pub fn note_invalid(&mut self, now: f64) {
        self.last_invalid = Some(now);
    }

    /// One step at time `now` (s, any origin, should not decrease — a decrease is
    /// treated as no time passing). `raw_u` is the mapping's output for a new valid
    /// frame, or `None` when there is none this step. Writes the command into `out`
    /// (length [`Shaper::dim`]) and returns the state.
    ///
    /// A `raw_u` of the wrong length or with a non-finite value counts as invalid input.
    /// An `out` of the wrong length gets safe values in what it holds, and the state is
    /// failsafe ([`FailsafeReason::InvalidFrame`]).
    pub fn step(&mut self, now: f64, raw_u: Option<&[f64]>, out: &mut [f64]) -> ShaperState {
        self.stats.steps += 1;
        let d = self.dim();
        let now = match self.prev_time {
            Some(p) if now.is_nan() || now < p => p, // NaN or backwards: no time passes
            _ => now,
        };
        let dt = self.prev_time.map_or(0.0, |p| now - p);
        self.prev_time = Some(now);

        let valid = match raw_u {
            Some(u) if u.len() == d && u.iter().all(|v| v.is_finite()) => Some(u),
            Some(_) => {
                self.stats.invalid_inputs += 1;
                self.last_invalid = Some(now);
                None
            }
            None => None,
        };
        if valid.is_some() {
            // A gap longer than the timeout between two valid commands is a fault even
            // if no step fell inside it, and it restarts the recovery hold.
            let gap = self
                .last_fresh
                .is_none_or(|t| now - t > self.config.stale_timeout);
            if gap {
                if self.fault.is_none() {
                    self.stats.failsafe_events += 1;
                    if self.armed {
                        self.stats.failsafe_while_armed += 1;
                    }
                    self.fault = Some(FailsafeReason::Stale);
                    self.armed = false;
                }
                self.fresh_since = Some(now);
            }
            self.last_fresh = Some(now);
        }

        // Fault detection.
        let current = if !self.calibrated {
            Some(FailsafeReason::NotCalibrated)
        } else {
            match self.last_fresh {
                Some(t) if now - t <= self.config.stale_timeout => None,
                _ => Some(match (self.last_invalid, self.last_fresh) {
                    (Some(i), Some(f)) if i > f => FailsafeReason::InvalidFrame,
                    (Some(_), None) => FailsafeReason::InvalidFrame,
                    _ => FailsafeReason::Stale,
                }),
            }
        };
        match current {
            Some(reason) => {
                if self.fault.is_none() {
                    self.stats.failsafe_events += 1;
                    if self.armed {
                        self.stats.failsafe_while_armed += 1;
                    }
                }
                self.fault = Some(reason);
                self.fresh_since = None;
                self.armed = false;
            }
            None => {
                if self.fault.is_some() {
                    let since = *self.fresh_since.get_or_insert(now);
                    if now - since >= self.config.recovery_hold {
                        self.fault = None;
                        self.fresh_since = None;
                    }
                }
            }
        }

        if out.len() != d {
            let n = out.len().min(d);
            out[..n].copy_from_slice(&self.safe[..n]);
            self.state = ShaperState::Failsafe {
                reason: FailsafeReason::InvalidFrame,
            };
            return self.state;
        }

        if let Some(reason) = self.fault {
            self.reset_outputs();
            out.copy_from_slice(&self.safe);
            self.state = ShaperState::Failsafe { reason };
            return self.state;
        }
        if !self.armed {
            self.reset_outputs();
            out.copy_from_slice(&self.safe);
            self.state = ShaperState::Disarmed;
            return self.state;
        }

        if let Some(u) = valid {
            let fdt = self.filter_time.map_or(0.0, |t| now - t);
            self.filter_time = Some(now);
            for (j, (&uj, c)) in u.iter().zip(&self.config.dofs).enumerate() {
                let a = uj.abs();
                let mut v = if a <= c.deadzone {
                    0.0
                } else {
                    uj.signum() * (a - c.deadzone)
                };
                v *= c.gain;
                if let Some(f) = &self.config.one_euro {
                    v = self.filters[j].filter(v, fdt, f);
                }
                // `max` then `min` maps a NaN (impossible here) to `max`, never through.
                self.target[j] = v.max(self.min[j]).min(self.max[j]);
            }
        }
        for (j, o) in out.iter_mut().enumerate() {
            let prev = self.prev_out[j];
            let delta = self.target[j] - prev;
            let y = match self.config.dofs[j].rate_limit {
                Some(r) => prev + delta.clamp(-r * dt, r * dt),
                None => self.target[j],
            };
            *o = y;
            self.prev_out[j] = y;
        }
        self.state = ShaperState::Armed;
        self.state
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bomi_core::robot::Dof;

    fn profile() -> RobotProfile {
        RobotProfile {
            name: "test".into(),
            description: String::new(),
            dofs: vec![
                Dof {
                    name: "a".into(),
                    unit: "1".into(),
                    min: -1.0,
                    max: 1.0,
                    amplitude: 0.5,
                    safe: None,
                },
                Dof {
                    name: "b".into(),
                    unit: "1".into(),
                    min: -2.0,
                    max: 10.0,
                    amplitude: 2.0,
                    safe: Some(5.0),
                },
            ],
        }
    }

    fn plain() -> ShaperConfig {
        ShaperConfig {
            dofs: vec![
                DofShaping {
                    deadzone: 0.0,
                    gain: 1.0,
                    rate_limit: None,
                };
                2
            ],
            one_euro: None,
            stale_timeout: 0.1,
            recovery_hold: 0.5,
        }
    }

    /// A calibrated, armed shaper at t = 0 (first command `u0`).
    fn armed(config: ShaperConfig, u0: &[f64]) -> Shaper {
        let mut s = Shaper::new(&profile(), config).unwrap();
        s.set_calibrated(true);
        let mut out = [0.0; 2];
        // Fresh data for the recovery hold clears the initial not-calibrated fault.
        let mut t = 0.0;
        while s.fault.is_some() {
            s.step(t, Some(u0), &mut out);
            t += 0.05;
        }
        s.arm().unwrap();
        s.prev_time = Some(0.0);
        s.last_fresh = Some(0.0);
        s
    }

    #[test]
    fn starts_uncalibrated_and_refuses_to_arm() {
        let mut s = Shaper::new(&profile(), plain()).unwrap();
        let mut out = [9.0; 2];
        let st = s.step(0.0, Some(&[0.5, 0.5]), &mut out);
        assert_eq!(
            st,
            ShaperState::Failsafe {
                reason: FailsafeReason::NotCalibrated
            }
        );
        assert_eq!(out, [0.0, 5.0]);
        assert_eq!(s.arm(), Err(ArmRefused::NotCalibrated));
    }

    #[test]
    fn calibration_then_hold_then_disarmed_then_armed() {
        let mut s = Shaper::new(&profile(), plain()).unwrap();
        s.set_calibrated(true);
        let mut out = [0.0; 2];
        let u = [0.3, 7.0];
        // Fresh data from t = 0; the not-calibrated fault clears after 0.5 s of it.
        for k in 0..10 {
            let st = s.step(k as f64 * 0.05, Some(&u), &mut out);
            assert!(matches!(st, ShaperState::Failsafe { .. }), "k = {k}");
            assert_eq!(
                s.arm(),
                Err(ArmRefused::Failsafe(FailsafeReason::NotCalibrated))
            );
        }
        assert_eq!(s.step(0.5, Some(&u), &mut out), ShaperState::Disarmed);
        assert_eq!(out, [0.0, 5.0], "disarmed outputs safe values");
        s.arm().unwrap();
        assert_eq!(s.step(0.55, Some(&u), &mut out), ShaperState::Armed);
        assert_eq!(out, u);
    }

    #[test]
    fn deadzone_and_gain_exact() {
        let mut c = plain();
        c.dofs[0].deadzone = 0.1;
        c.dofs[0].gain = 2.0;
        let mut s = armed(c, &[0.0, 5.0]);
        let mut out = [0.0; 2];
        let cases = [
            (0.05, 0.0),
            (-0.1, 0.0),
            (0.3, 0.4),
            (-0.35, -0.5),
            (0.6, 1.0),
        ];
        for (k, (u, want)) in cases.into_iter().enumerate() {
            s.step(0.01 * (k + 1) as f64, Some(&[u, 5.0]), &mut out);
            assert!(
                (out[0] - want).abs() < 1e-12,
                "u = {u}: {} vs {want}",
                out[0]
            );
        }
    }

    #[test]
    fn clamps_to_the_profile_range() {
        let mut s = armed(plain(), &[0.0, 5.0]);
        let mut out = [0.0; 2];
        s.step(0.01, Some(&[3.0, -4.0]), &mut out);
        assert_eq!(out, [1.0, -2.0]);
        s.step(0.02, Some(&[-3.0, 40.0]), &mut out);
        assert_eq!(out, [-1.0, 10.0]);
    }

    #[test]
    fn rate_limit_exact_values() {
        let mut c = plain();
        c.dofs[0].rate_limit = Some(4.0); // units/s
        c.dofs[1].rate_limit = Some(20.0);
        let mut s = armed(c, &[0.0, 5.0]);
        let mut out = [0.0; 2];
        // Target 1.0 on DoF a: from the safe value 0 by at most 4 · 0.05 per 0.05 s step.
        let want_a = [0.2, 0.4, 0.6, 0.8, 1.0, 1.0];
        for (k, w) in want_a.iter().enumerate() {
            let t = 0.05 * (k + 1) as f64;
            s.step(t, Some(&[1.0, 0.0]), &mut out);
            assert!((out[0] - w).abs() < 1e-12, "step {k}: {}", out[0]);
            let wb = (5.0 - 1.0 * (k + 1) as f64).max(0.0);
            assert!((out[1] - wb).abs() < 1e-12, "step {k}: {}", out[1]);
        }
        // Uneven step: 0.03 s allows 0.12.
        s.step(0.33, Some(&[-1.0, 0.0]), &mut out);
        assert!((out[0] - 0.88).abs() < 1e-12, "{}", out[0]);
    }

    #[test]
    fn one_euro_matches_closed_form_on_a_step() {
        // β = 0: a first-order low-pass with constant α; after the step from 0 to 1 the
        // output is 1 − (1 − α)^n.
        let mut c = plain();
        let f = OneEuroConfig {
            min_cutoff: 2.0,
            beta: 0.0,
            d_cutoff: 1.0,
        };
        c.one_euro = Some(f);
        let dt = 0.01;
        let mut s = armed(c, &[0.0, 5.0]);
        let mut out = [0.0; 2];
        s.step(dt, Some(&[0.0, 5.0]), &mut out); // initialises the filter at 0
        let alpha = 1.0 / (1.0 + 1.0 / (std::f64::consts::TAU * 2.0 * dt));
        for n in 1..=50 {
            s.step(dt * (n + 1) as f64, Some(&[1.0, 5.0]), &mut out);
            let want = 1.0 - (1.0 - alpha).powi(n);
            assert!(
                (out[0] - want).abs() < 1e-9,
                "n = {n}: {} vs {want}",
                out[0]
            );
        }
    }

    #[test]
    fn one_euro_speed_term_by_hand() {
        let f = OneEuroConfig {
            min_cutoff: 1.0,
            beta: 0.5,
            d_cutoff: 1.0,
        };
        let dt = 0.02;
        let mut c = plain();
        c.one_euro = Some(f);
        let mut s = armed(c, &[0.0, 5.0]);
        let mut out = [0.0; 2];
        s.step(dt, Some(&[0.0, 5.0]), &mut out);
        s.step(2.0 * dt, Some(&[0.8, 5.0]), &mut out);
        // By hand: ẋ = 0.8/dt; ẋ̂ = α_d ẋ; f_c = 1 + 0.5 |ẋ̂|; x̂ = α(f_c) · 0.8.
        let a = |fc: f64| 1.0 / (1.0 + 1.0 / (std::f64::consts::TAU * fc * dt));
        let edx = a(1.0) * 0.8 / dt;
        let want = a(1.0 + 0.5 * edx) * 0.8;
        assert!((out[0] - want).abs() < 1e-12, "{} vs {want}", out[0]);
        assert!(want > a(1.0) * 0.8, "speed raises the cutoff");
    }

    #[test]
    fn stale_goes_to_failsafe_after_exactly_the_timeout() {
        let mut s = armed(plain(), &[0.5, 6.0]);
        let mut out = [0.0; 2];
        assert_eq!(s.step(0.0, Some(&[0.5, 6.0]), &mut out), ShaperState::Armed);
        // Gaps up to the timeout hold the last command.
        assert_eq!(s.step(0.05, None, &mut out), ShaperState::Armed);
        assert_eq!(out, [0.5, 6.0]);
        assert_eq!(s.step(0.1, None, &mut out), ShaperState::Armed);
        let st = s.step(0.1 + 1e-9, None, &mut out);
        assert_eq!(
            st,
            ShaperState::Failsafe {
                reason: FailsafeReason::Stale
            }
        );
        assert_eq!(out, [0.0, 5.0], "safe values at once");
        assert_eq!(s.stats().failsafe_while_armed, 1);
    }

    #[test]
    fn invalid_frames_fail_safe_with_their_reason() {
        let mut s = armed(plain(), &[0.5, 6.0]);
        let mut out = [0.0; 2];
        s.step(0.0, Some(&[0.5, 6.0]), &mut out);
        for k in 1..=10 {
            s.step(0.01 * k as f64, Some(&[f64::NAN, 1.0]), &mut out);
        }
        assert_eq!(s.state(), ShaperState::Armed, "held for 0.1 s");
        assert_eq!(out, [0.5, 6.0]);
        s.note_invalid(0.11);
        let st = s.step(0.11, None, &mut out);
        assert_eq!(st.reason(), Some(FailsafeReason::InvalidFrame));
        assert_eq!(out, [0.0, 5.0]);
        assert_eq!(s.stats().invalid_inputs, 10);
        // Wrong length is invalid too, and never panics.
        s.step(0.12, Some(&[1.0]), &mut out);
        let mut short = [7.0; 1];
        let st = s.step(0.13, Some(&[0.1, 1.0]), &mut short);
        assert_eq!(short, [0.0]);
        assert!(matches!(st, ShaperState::Failsafe { .. }));
    }

    #[test]
    fn recovery_needs_fresh_data_for_the_hold_and_then_a_re_arm() {
        let mut s = armed(plain(), &[0.5, 6.0]);
        let mut out = [0.0; 2];
        s.step(0.0, Some(&[0.5, 6.0]), &mut out);
        s.step(0.2, None, &mut out);
        assert_eq!(s.state().reason(), Some(FailsafeReason::Stale));
        // Fresh data again from t = 0.3: still failsafe until 0.3 + 0.5.
        let mut t = 0.3;
        while t < 0.79 {
            let st = s.step(t, Some(&[0.5, 6.0]), &mut out);
            assert!(matches!(st, ShaperState::Failsafe { .. }), "t = {t}");
            assert_eq!(out, [0.0, 5.0]);
            assert!(s.arm().is_err());
            t += 0.05;
        }
        // A gap during the hold restarts it.
        s.step(0.95, Some(&[0.5, 6.0]), &mut out);
        assert!(matches!(s.state(), ShaperState::Failsafe { .. }));
        let mut t = 1.0;
        while t < 1.5 {
            s.step(t, Some(&[0.5, 6.0]), &mut out);
            t += 0.05;
        }
        let st = s.step(1.51, Some(&[0.5, 6.0]), &mut out);
        assert_eq!(st, ShaperState::Disarmed, "recovers to disarmed, not armed");
        assert_eq!(out, [0.0, 5.0]);
        s.arm().unwrap();
        assert_eq!(
            s.step(1.52, Some(&[0.5, 6.0]), &mut out),
            ShaperState::Armed
        );
        assert_eq!(out, [0.5, 6.0]);
    }

    #[test]
    fn disarm_is_immediate_and_re_arm_ramps_from_safe() {
        let mut c = plain();
        c.dofs[0].rate_limit = Some(1.0);
        let mut s = armed(c, &[0.0, 5.0]);
        let mut out = [0.0; 2];
        for k in 1..=20 {
            s.step(0.05 * k as f64, Some(&[1.0, 8.0]), &mut out);
        }
        assert!((out[0] - 1.0).abs() < 1e-9);
        s.disarm();
        assert_eq!(s.state(), ShaperState::Disarmed);
        assert_eq!(
            s.step(1.01, Some(&[1.0, 8.0]), &mut out),
            ShaperState::Disarmed
        );
        assert_eq!(out, [0.0, 5.0]);
        s.arm().unwrap();
        s.step(1.06, Some(&[1.0, 8.0]), &mut out);
        assert!(
            (out[0] - 0.05).abs() < 1e-9,
            "ramps from the safe value: {}",
            out[0]
        );
        assert_eq!(s.stats().disarms, 1);
        assert_eq!(s.stats().arms, 2);
    }

    #[test]
    fn time_going_backwards_or_nan_does_not_panic() {
        let mut c = plain();
        c.dofs[0].rate_limit = Some(1.0);
        let mut s = armed(c, &[0.0, 5.0]);
        let mut out = [0.0; 2];
        s.step(0.05, Some(&[1.0, 5.0]), &mut out);
        let a = out[0];
        s.step(0.01, Some(&[1.0, 5.0]), &mut out);
        assert_eq!(out[0], a, "no time passed: no movement");
        s.step(f64::NAN, Some(&[1.0, 5.0]), &mut out);
        assert!(out.iter().all(|v| v.is_finite()));
    }

    #[test]
    fn losing_calibration_disarms() {
        let mut s = armed(plain(), &[0.0, 5.0]);
        s.set_calibrated(false);
        let mut out = [0.0; 2];
        let st = s.step(0.01, Some(&[0.5, 6.0]), &mut out);
        assert_eq!(st.reason(), Some(FailsafeReason::NotCalibrated));
        assert_eq!(out, [0.0, 5.0]);
    }

    #[test]
    fn bad_configs_are_rejected() {
        let p = profile();
        let mut c = plain();
        c.dofs[1].deadzone = -1.0;
        assert!(Shaper::new(&p, c).is_err());
        let mut c = plain();
        c.dofs.pop();
        assert!(Shaper::new(&p, c).is_err());
        let mut c = plain();
        c.stale_timeout = 0.0;
        assert!(Shaper::new(&p, c).is_err());
        let mut c = plain();
        c.one_euro = Some(OneEuroConfig {
            min_cutoff: 0.0,
            ..Default::default()
        });
        assert!(Shaper::new(&p, c).is_err());
        let mut c = plain();
        c.dofs[0].rate_limit = Some(f64::INFINITY);
        assert!(Shaper::new(&p, c).is_err());
        assert!(Shaper::new(&p, ShaperConfig::for_profile(&p)).is_ok());
    }

    #[test]
    fn per_dof_parameters_from_text() {
        let p = profile();
        let names = p.dof_names();
        let mut c = ShaperConfig::for_profile(&p);
        c.set_per_dof(DofParam::Deadzone, "0.1", &names).unwrap();
        assert!(c.dofs.iter().all(|d| d.deadzone == 0.1));
        let pair = format!("{}=2.5", names[1]);
        c.set_per_dof(DofParam::Gain, &pair, &names).unwrap();
        assert_eq!((c.dofs[0].gain, c.dofs[1].gain), (1.0, 2.5));
        c.set_per_dof(DofParam::RateLimit, "off", &names).unwrap();
        assert!(c.dofs.iter().all(|d| d.rate_limit.is_none()));
        for (param, text, needle) in [
            (DofParam::Gain, "fast", "not a number"),
            (DofParam::Gain, "off", "not a number"),
            (DofParam::Deadzone, "-1", "deadzone must be"),
            (DofParam::Deadzone, "tail=0.1", "no DoF `tail`"),
            (DofParam::RateLimit, "0", "rate limit must be"),
        ] {
            let e = c.set_per_dof(param, text, &names).unwrap_err().to_string();
            assert!(e.contains(needle), "{text}: {e}");
        }
        let f = OneEuroConfig::parse("1.5, 0.01").unwrap();
        assert_eq!((f.min_cutoff, f.beta, f.d_cutoff), (1.5, 0.01, 1.0));
        for bad in ["1.5", "a,b", "0,0.1", "1,-1"] {
            assert!(OneEuroConfig::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn the_stale_deadline_follows_the_last_valid_command() {
        let mut s = armed(plain(), &[0.0, 0.0]);
        let t = s.stale_deadline().unwrap();
        let mut out = [0.0; 2];
        s.step(t - 0.05, Some(&[0.0, 0.0]), &mut out);
        assert!(
            (s.stale_deadline().unwrap() - (t - 0.05 + s.config().stale_timeout)).abs() < 1e-12
        );
    }
}
