//! The WebSocket protocol between the studio and its pages.
//!
//! Each page opens one socket, `/ws?role=console` or `/ws?role=participant`. The
//! server sends JSON text messages:
//!
//! * `{"type":"session", …}` — the session as a whole (participant, robot, scene,
//!   review, trials, log), whenever it changes and once at connection;
//! * `{"type":"state", …}` — the live state ([`crate::engine::view`]), at every engine
//!   tick (100 Hz), with `t_ms`, the server's wall clock (ms since the Unix epoch) when
//!   it was made, so that a page can measure the delay;
//! * `{"type":"error","message":…}` and `{"type":"ok","action":…}` — the answer to an
//!   action of that socket.
//!
//! Pages send [`Action`]s, `{"action":"setup", …}`. Only the console may act: the
//! participant display is a viewer, and in particular can never arm a sink.

use serde::Deserialize;

/// Which page a socket belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The operator console: may act.
    Console,
    /// The participant display: only watches.
    Participant,
}

impl Role {
    /// Parses `console` or `participant`.
    pub fn parse(s: &str) -> Result<Role, String> {
        match s {
            "console" => Ok(Role::Console),
            "participant" => Ok(Role::Participant),
            other => Err(format!(
                "unknown role `{other}` (the socket is /ws?role=console or /ws?role=participant)"
            )),
        }
    }

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Role::Console => "console",
            Role::Participant => "participant",
        }
    }
}

/// An operator action.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(tag = "action", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Action {
    /// Starts a session: participant (a number or a name), robot (a built-in profile),
    /// source spec (default: the studio's).
    Setup {
        /// The participant: `3`, `sub-03` or a name.
        participant: String,
        /// A built-in robot profile's name.
        robot: String,
        /// The source spec; the studio's default when absent or empty.
        #[serde(default)]
        source: Option<String>,
    },
    /// Runs the imitation protocol while the source is recorded. `speed` > 1 runs it
    /// faster than real time, which only a synthetic source can follow.
    Imitate {
        /// Time-lapse factor (1 = real time).
        #[serde(default = "one")]
        speed: f64,
    },
    /// Fits every method to the recording and compares them.
    Fit,
    /// Chooses the interface for the trials.
    Choose {
        /// A method name (`synergy-reduced`, `least-squares`, …).
        method: String,
    },
    /// Starts a teleoperation trial: `bomi` (the chosen interface) or `gamepad` (the
    /// remote condition).
    Trial {
        /// `bomi` or `gamepad`.
        condition: String,
        /// Time-lapse factor (1 = real time; > 1 only for a synthetic participant).
        #[serde(default = "one")]
        speed: f64,
    },
    /// The gamepad's axes, each in [−1, 1], one per DoF in the robot's order.
    Gamepad {
        /// The axes.
        axes: Vec<f64>,
    },
    /// Stops the running imitation or trial (a stopped trial is saved as not completed).
    Stop,
    /// Arms the sink (real robots need it).
    Arm,
    /// Disarms the sink.
    Disarm,
    /// Stores the session participant's NASA-TLX answer about a condition run in the
    /// session (the server scores it).
    Tlx {
        /// The condition the answer is about (`synergy-reduced`, `remote`, …).
        condition: String,
        /// The six ratings, 0–100, in `bomi_core`'s subscale order (mental, physical,
        /// temporal, performance, effort, frustration).
        ratings: Vec<f64>,
        /// The winners of the 15 pairwise comparisons, in the form's order; absent
        /// for the raw TLX only.
        #[serde(default)]
        comparisons: Option<Vec<Option<String>>>,
    },
    /// Stores which condition run in the session the participant preferred for its
    /// robot.
    Preference {
        /// The preferred condition.
        preferred: String,
    },
}

fn one() -> f64 {
    1.0
}

impl Action {
    /// The action's name, as sent.
    pub fn name(&self) -> &'static str {
        match self {
            Action::Setup { .. } => "setup",
            Action::Imitate { .. } => "imitate",
            Action::Fit => "fit",
            Action::Choose { .. } => "choose",
            Action::Trial { .. } => "trial",
            Action::Gamepad { .. } => "gamepad",
            Action::Stop => "stop",
            Action::Arm => "arm",
            Action::Disarm => "disarm",
            Action::Tlx { .. } => "tlx",
            Action::Preference { .. } => "preference",
        }
    }

    /// Whether a socket of `role` may send this action: the console may send all, the
    /// participant display none.
    pub fn allowed_for(&self, role: Role) -> bool {
        role == Role::Console
    }
}

/// The answer to an action, as a JSON text message.
pub fn reply_json(action: &str, result: &Result<(), String>) -> String {
    match result {
        Ok(()) => serde_json::json!({"type": "ok", "action": action}).to_string(),
        Err(message) => {
            serde_json::json!({"type": "error", "action": action, "message": message}).to_string()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn actions_parse_and_only_the_console_acts() {
        let a: Action = serde_json::from_str(r#"{"action":"arm"}"#).unwrap();
        assert_eq!(a, Action::Arm);
        assert!(a.allowed_for(Role::Console));
        assert!(!a.allowed_for(Role::Participant));
        let a: Action = serde_json::from_str(r#"{"action":"imitate","speed":20}"#).unwrap();
        assert_eq!(a, Action::Imitate { speed: 20.0 });
        let a: Action = serde_json::from_str(r#"{"action":"trial","condition":"bomi"}"#).unwrap();
        assert_eq!(a.name(), "trial");
        assert!(serde_json::from_str::<Action>(r#"{"action":"launch"}"#).is_err());
        let a: Action = serde_json::from_str(
            r#"{"action":"tlx","condition":"remote","ratings":[1,2,3,4,5,6],"comparisons":[null,"mental"]}"#,
        )
        .unwrap();
        assert_eq!(a.name(), "tlx");
        assert!(!a.allowed_for(Role::Participant));
        // An answer is always the session participant's: there is no field to name another.
        let other = r#"{"action":"preference","preferred":"remote","participant":"sub-02"}"#;
        assert!(serde_json::from_str::<Action>(other).is_err());
        assert!(Role::parse("admin").is_err());
    }
}
