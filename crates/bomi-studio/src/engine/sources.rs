//! The session's source spec, adapted to what the studio asks of it.
//!
//! Any `bomi_live::source` spec works. The synthetic participant is the exception that
//! makes the demo mode: it is told which robot to imitate (`robot=`, when the spec does
//! not say), it can run faster than real time (`realtime=false`, for `speed` > 1), and
//! in a trial it is the closed-loop virtual participant of `bomi_sim` rather than a
//! recording of the protocol.

use bomi_live::spec::Spec;

/// The scheme of the synthetic participant.
const SYNTHETIC: &str = "synthetic";

/// The synthetic participant a spec names: `(id, cohort seed)`, or `None` for any other
/// source.
pub fn synthetic_participant(spec: &str) -> Result<Option<(u32, u64)>, String> {
    let s = Spec::parse(spec).map_err(|e| e.to_string())?;
    if s.scheme != SYNTHETIC {
        return Ok(None);
    }
    let id: u32 =
        s.target.trim_end_matches('/').parse().map_err(|_| {
            format!("source `{spec}`: the synthetic participant id must be a number")
        })?;
    let seed: u64 = s.get_or("seed", 0).map_err(|e| e.to_string())?;
    Ok(Some((id, seed)))
}

/// The spec to open for an imitation of `robot` at time-lapse `speed`: a synthetic
/// spec gets `robot=` (unless given; a different robot is an error) and, when `speed`
/// is not 1, `realtime=false`. Other sources only run in real time.
pub fn for_imitation(spec: &str, robot: &str, speed: f64) -> Result<String, String> {
    if !(speed.is_finite() && (1.0..=1000.0).contains(&speed)) {
        return Err(format!("speed must be in [1, 1000], got {speed}"));
    }
    let s = Spec::parse(spec).map_err(|e| e.to_string())?;
    if s.scheme != SYNTHETIC {
        if speed != 1.0 {
            return Err(format!(
                "source `{spec}` runs in real time only: speed {speed} needs the synthetic participant"
            ));
        }
        return Ok(spec.to_string());
    }
    let mut params = s.params.clone();
    match s.get("robot") {
        Some(r) if r != robot => {
            return Err(format!(
                "source `{spec}` imitates robot `{r}` but the session's robot is `{robot}`"
            ))
        }
        Some(_) => {}
        None => params.push(("robot".into(), robot.into())),
    }
    if speed != 1.0 {
        match s.get("realtime") {
            Some("true") => {
                return Err(format!(
                    "source `{spec}` says realtime=true, which cannot run at speed {speed}"
                ))
            }
            Some(_) => {}
            None => params.push(("realtime".into(), "false".into())),
        }
    }
    let query: Vec<String> = params.iter().map(|(k, v)| format!("{k}={v}")).collect();
    Ok(format!("{SYNTHETIC}://{}?{}", s.target, query.join("&")))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn synthetic_specs_are_completed() {
        assert_eq!(
            for_imitation("synthetic://2", "quadrotor", 10.0).unwrap(),
            "synthetic://2?robot=quadrotor&realtime=false"
        );
        assert_eq!(
            for_imitation("synthetic://2?seed=4", "quadrotor", 1.0).unwrap(),
            "synthetic://2?seed=4&robot=quadrotor"
        );
        assert!(for_imitation("synthetic://2?robot=manipulator", "quadrotor", 1.0).is_err());
        assert!(for_imitation("synthetic://2?realtime=true", "quadrotor", 5.0).is_err());
        assert_eq!(
            for_imitation("vmc://:39539", "quadrotor", 1.0).unwrap(),
            "vmc://:39539"
        );
        assert!(for_imitation("vmc://:39539", "quadrotor", 2.0).is_err());
        assert!(for_imitation("synthetic://2", "quadrotor", 0.5).is_err());
        assert_eq!(
            synthetic_participant("synthetic://3?seed=9").unwrap(),
            Some((3, 9))
        );
        assert_eq!(synthetic_participant("vmc://:1").unwrap(), None);
    }
}
