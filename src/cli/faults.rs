//! `--fault-rate`, `--drop-rate`, `--mute` and `--alarm`: the faults to inject into the
//! simulated bus (`armlab sim-bus`, `armlab task` and the console on the simulator).

use crate::sim::bus::{FaultConfig, SimFaults};
use std::num::ParseIntError;

/// Fault injection on the simulated bus (`armlab sim-bus` and the console on the simulator).
#[derive(Debug, Clone, clap::Args)]
pub struct FaultArgs {
    /// Simulator: fraction of reply bytes to corrupt, 0..1 (0.01 = 1 %).
    #[arg(long, default_value_t = 0.0)]
    pub fault_rate: f64,
    /// Simulator: fraction of reply bytes to drop, 0..1.
    #[arg(long, default_value_t = 0.0)]
    pub drop_rate: f64,
    /// Simulator: a servo ID that stops answering (repeatable).
    #[arg(long = "mute", value_name = "ID")]
    pub mute: Vec<u8>,
    /// Simulator: raise an error flag on a servo, ID=FLAG with FLAG one of overload,
    /// overheating, voltage, angle-limit (repeatable).
    #[arg(long = "alarm", value_name = "ID=FLAG", value_parser = parse_alarm)]
    pub alarm: Vec<(u8, u8)>,
    /// Simulator: seed of the fault generator.
    #[arg(long, default_value_t = 1)]
    pub fault_seed: u64,
}

/// A fault argument that makes no sense.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FaultArgError {
    /// An `--alarm` without its `=`.
    #[error("\"{given}\": write ID=FLAG, for example 3=overload")]
    AlarmNotIdFlag {
        /// The whole argument.
        given: String,
    },
    /// An `--alarm` whose ID is not a number that fits a servo ID.
    #[error("\"{given}\" is not a servo ID (0-252)")]
    AlarmId {
        /// The part before the `=`, as given.
        given: String,
        /// Why it does not parse.
        source: ParseIntError,
    },
    /// An `--alarm` flag that is not one of the four.
    #[error("\"{given}\" is not a flag: use overload, overheating, voltage or angle-limit")]
    AlarmFlag {
        /// The part after the `=`, trimmed.
        given: String,
    },
    /// A fault rate that is not a fraction.
    #[error("{flag} is \"{value}\"; give a fraction from 0 to 1 (0.01 = 1 %)")]
    Rate {
        /// `--fault-rate` or `--drop-rate`.
        flag: &'static str,
        /// What was given.
        value: f64,
    },
}

/// `--alarm ID=FLAG`: the servo and its error-flag bit (Protocol 1.0's error byte).
fn parse_alarm(s: &str) -> Result<(u8, u8), FaultArgError> {
    let (id, flag) = s
        .split_once('=')
        .ok_or_else(|| FaultArgError::AlarmNotIdFlag {
            given: s.to_string(),
        })?;
    let id: u8 = id.trim().parse().map_err(|source| FaultArgError::AlarmId {
        given: id.to_string(),
        source,
    })?;
    let bit = match flag.trim() {
        "voltage" => 1 << 0,
        "angle-limit" => 1 << 1,
        "overheating" => 1 << 2,
        "overload" => 1 << 5,
        other => {
            return Err(FaultArgError::AlarmFlag {
                given: other.to_string(),
            });
        }
    };
    Ok((id, bit))
}

impl FaultArgs {
    /// Checks the rates and turns the arguments into faults to inject.
    pub fn to_faults(&self) -> Result<SimFaults, FaultArgError> {
        for (flag, value) in [
            ("--fault-rate", self.fault_rate),
            ("--drop-rate", self.drop_rate),
        ] {
            if !(0.0..=1.0).contains(&value) {
                return Err(FaultArgError::Rate { flag, value });
            }
        }
        Ok(SimFaults {
            bytes: FaultConfig {
                corrupt_rate: self.fault_rate,
                drop_rate: self.drop_rate,
                seed: self.fault_seed,
            },
            muted: self.mute.clone(),
            alarms: self.alarm.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn message(arg: &str) -> String {
        parse_alarm(arg).map_or_else(|e| e.to_string(), |ok| format!("accepted {ok:?}"))
    }

    #[test]
    fn alarms_name_a_servo_and_one_of_four_flags() {
        assert_eq!(parse_alarm("3=overload"), Ok((3, 1 << 5)));
        assert_eq!(parse_alarm(" 6 = angle-limit "), Ok((6, 1 << 1)));
        assert_eq!(parse_alarm("1=voltage"), Ok((1, 1 << 0)));
        assert_eq!(parse_alarm("2=overheating"), Ok((2, 1 << 2)));
    }

    #[test]
    fn a_bad_alarm_says_what_was_given_and_what_to_write() {
        assert_eq!(
            message("3overload"),
            "\"3overload\": write ID=FLAG, for example 3=overload"
        );
        // The ID as given, spaces and all; the flag trimmed.
        assert_eq!(message("x =overload"), "\"x \" is not a servo ID (0-252)");
        assert_eq!(
            message("3= hot "),
            "\"hot\" is not a flag: use overload, overheating, voltage or angle-limit"
        );
        assert!(matches!(
            parse_alarm("300=overload"),
            Err(FaultArgError::AlarmId { ref given, .. }) if given == "300"
        ));
    }

    #[test]
    fn rates_must_be_fractions() {
        let args = |fault_rate, drop_rate| FaultArgs {
            fault_rate,
            drop_rate,
            mute: vec![4],
            alarm: vec![(3, 1 << 5)],
            fault_seed: 7,
        };
        assert_eq!(
            args(0.01, 1.0).to_faults(),
            Ok(SimFaults {
                bytes: FaultConfig {
                    corrupt_rate: 0.01,
                    drop_rate: 1.0,
                    seed: 7,
                },
                muted: vec![4],
                alarms: vec![(3, 1 << 5)],
            })
        );
        let e = args(1.5, 0.0).to_faults().map(|_| ()).unwrap_err();
        assert_eq!(
            e.to_string(),
            "--fault-rate is \"1.5\"; give a fraction from 0 to 1 (0.01 = 1 %)"
        );
        let e = args(0.0, -0.1).to_faults().map(|_| ());
        assert_eq!(
            e,
            Err(FaultArgError::Rate {
                flag: "--drop-rate",
                value: -0.1
            })
        );
    }
}
