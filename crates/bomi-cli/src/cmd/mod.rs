//! One module per subcommand; shared helpers here.

pub mod apply;
pub mod demo;
pub mod evaluate;
pub mod export;
pub mod fit;
pub mod import;
pub mod inspect;
pub mod protocol;
pub mod recover;
pub mod report;
pub mod robots;
pub mod run;
pub mod simulate;
pub mod studio;
pub mod study;
pub mod synth;

use std::path::Path;

use anyhow::{Context, Result};
use bomi_core::robot::RobotProfile;

use crate::args::RobotChoice;

/// The robot chosen on the command line: a TOML file, or a built-in profile.
pub fn load_robot(choice: &RobotChoice) -> Result<RobotProfile> {
    match &choice.robot_file {
        Some(path) => {
            let text = std::fs::read_to_string(path)
                .with_context(|| format!("reading robot profile {}", path.display()))?;
            RobotProfile::from_toml_str(&text)
                .with_context(|| format!("robot profile {}", path.display()))
        }
        None => Ok(RobotProfile::builtin(&choice.robot)?),
    }
}

/// Writes `text` to `path`, naming the file on failure.
pub fn write_file(path: &Path, text: &str) -> Result<()> {
    std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}
