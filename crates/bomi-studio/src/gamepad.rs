//! The gamepad's layout for the remote condition: which stick axis or button pair of a
//! standard gamepad (the browser's Gamepad API, `mapping: "standard"`) drives each DoF
//! of each built-in robot. The console page reads the layout from the session message
//! and sends one value in [−1, 1] per DoF; every DoF has an input of its own.
//!
//! Standard mapping: axes 0 left stick x (right +), 1 left stick y (down +), 2 right
//! stick x, 3 right stick y; buttons 4/5 the left/right bumpers, 6/7 the left/right
//! triggers (analog), 12–15 the d-pad up, down, left, right. bomi's frame is x forward,
//! y left, z up, so "stick up" is a positive forward, vertical or pitch-down command
//! and "stick left" a positive lateral or yaw (turn-left) command.

use bomi_core::robot::RobotProfile;
use serde::Serialize;

/// Left stick, horizontal.
const LEFT_X: usize = 0;
/// Left stick, vertical (down is +).
const LEFT_Y: usize = 1;
/// Right stick, horizontal.
const RIGHT_X: usize = 2;
/// Right stick, vertical (down is +).
const RIGHT_Y: usize = 3;
/// Left and right bumpers.
const BUMPERS: (usize, usize) = (4, 5);
/// Left and right triggers.
const TRIGGERS: (usize, usize) = (6, 7);

/// The input that drives one DoF.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
pub enum Input {
    /// A stick axis: the DoF's value is `sign × axes[index]`.
    Axis {
        /// The axis of the standard mapping.
        index: usize,
        /// +1 or −1.
        sign: f64,
    },
    /// Two buttons: the DoF's value is `buttons[plus].value − buttons[minus].value`
    /// (a trigger's pressure, or 0/1 for a button).
    Buttons {
        /// The button for the negative direction.
        minus: usize,
        /// The button for the positive direction.
        plus: usize,
    },
}

impl Input {
    /// What the input is, for people (`left stick ↑`, `LB − / RB +`).
    pub fn describe(&self) -> String {
        match *self {
            Input::Axis { index, sign } => {
                let (stick, horizontal) = match index {
                    LEFT_X => ("left stick", true),
                    LEFT_Y => ("left stick", false),
                    RIGHT_X => ("right stick", true),
                    RIGHT_Y => ("right stick", false),
                    other => return format!("axis {other} ({sign:+})"),
                };
                // The direction that gives a positive value: + on x is right, − on y up.
                let plus = match (horizontal, sign > 0.0) {
                    (true, true) => "→",
                    (true, false) => "←",
                    (false, true) => "↓",
                    (false, false) => "↑",
                };
                format!("{stick} {plus}")
            }
            Input::Buttons { minus, plus } => {
                format!("{} − / {} +", button_name(minus), button_name(plus))
            }
        }
    }
}

/// The standard mapping's name of a button used here.
fn button_name(index: usize) -> String {
    match index {
        4 => "LB".into(),
        5 => "RB".into(),
        6 => "LT".into(),
        7 => "RT".into(),
        other => format!("button {other}"),
    }
}

const fn axis(index: usize, sign: f64) -> Input {
    Input::Axis { index, sign }
}

const fn buttons((minus, plus): (usize, usize)) -> Input {
    Input::Buttons { minus, plus }
}

/// The layout of `profile`: one input per DoF, in the profile's order.
///
/// * fixed-wing (2 or 3 DoFs): right stick roll (→ banks right) and pitch (↑ noses
///   down), left stick ↑ faster;
/// * quadrotor (mode 2): right stick forward/lateral, left stick vertical/yaw;
/// * manipulator: left stick x (↑ forward) and y (← left), right stick z (↑ up) and
///   yaw rate (← turns left), bumpers roll rate (RB +), triggers pitch rate (RT +).
///
/// Errors: a profile that is not a built-in one, or whose DoFs are not the built-in
/// ones (the message names the robot).
pub fn layout(profile: &RobotProfile) -> Result<Vec<Input>, String> {
    let table: &[(&str, Input)] = match profile.name.as_str() {
        "fixed-wing-2" | "fixed-wing" => &[
            ("roll", axis(RIGHT_X, 1.0)),
            ("pitch", axis(RIGHT_Y, -1.0)),
            ("speed", axis(LEFT_Y, -1.0)),
        ],
        "quadrotor" => &[
            ("forward", axis(RIGHT_Y, -1.0)),
            ("lateral", axis(RIGHT_X, -1.0)),
            ("vertical", axis(LEFT_Y, -1.0)),
            ("yaw_rate", axis(LEFT_X, -1.0)),
        ],
        "manipulator" => &[
            ("x", axis(LEFT_Y, -1.0)),
            ("y", axis(LEFT_X, -1.0)),
            ("z", axis(RIGHT_Y, -1.0)),
            ("roll_rate", buttons(BUMPERS)),
            ("pitch_rate", buttons(TRIGGERS)),
            ("yaw_rate", axis(RIGHT_X, -1.0)),
        ],
        other => return Err(format!("no gamepad layout for robot `{other}`")),
    };
    profile
        .dofs
        .iter()
        .map(|d| {
            table
                .iter()
                .find(|(name, _)| *name == d.name)
                .map(|(_, input)| *input)
                .ok_or_else(|| {
                    format!(
                        "no gamepad input for DoF `{}` of robot `{}`",
                        d.name, profile.name
                    )
                })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use bomi_core::robot::BUILTIN_ROBOTS;

    /// The axes and buttons an input reads.
    fn reads(input: &Input) -> Vec<(char, usize)> {
        match *input {
            Input::Axis { index, .. } => vec![('a', index)],
            Input::Buttons { minus, plus } => vec![('b', minus), ('b', plus)],
        }
    }

    #[test]
    fn every_dof_of_every_builtin_robot_has_an_input_of_its_own() {
        for name in BUILTIN_ROBOTS {
            let profile = RobotProfile::builtin(name).unwrap();
            let inputs = layout(&profile).unwrap();
            assert_eq!(inputs.len(), profile.dim(), "{name}");
            let mut used: Vec<(char, usize)> = inputs.iter().flat_map(reads).collect();
            let n = used.len();
            used.sort_unstable();
            used.dedup();
            assert_eq!(
                used.len(),
                n,
                "{name}: an input drives two DoFs: {inputs:?}"
            );
        }
    }

    #[test]
    fn the_arm_has_y_and_yaw_rate_on_different_sticks() {
        let profile = RobotProfile::builtin("manipulator").unwrap();
        let inputs = layout(&profile).unwrap();
        let of = |n: &str| inputs[profile.dofs.iter().position(|d| d.name == n).unwrap()];
        assert_eq!(of("y").describe(), "left stick ←");
        assert_eq!(of("yaw_rate").describe(), "right stick ←");
        assert_eq!(of("pitch_rate").describe(), "LT − / RT +");
    }

    #[test]
    fn unknown_robots_and_dofs_are_errors() {
        let mut p = RobotProfile::builtin("quadrotor").unwrap();
        p.dofs[0].name = "thrust".into();
        assert!(layout(&p).unwrap_err().contains("`thrust`"));
        p.name = "blimp".into();
        assert!(layout(&p).unwrap_err().contains("`blimp`"));
    }
}
