//! The teach screen's replays: asking the pilot for one (when nothing stands in the way),
//! following what it reports into a [`ReplayView`], and at the end writing the samples to CSV
//! next to the path's file, one file per speed (`NAME-executed-slow.csv`), so slow and fast
//! can be compared. Also the plan the next replay would follow, for the plot.

use super::ctx::Ctx;
use super::msg::{Effect, FileError, LogLevel};
use super::outcome::Outcome;
use super::replay_view::{MAX_SAMPLES, ReplayEndView, ReplayView, TipPoint};
use super::teach::{TeachScreen, speed_name};
use crate::arm::ArmTelemetry;
use crate::autonomy::pilot::{PilotEvent, PilotRequest, ReplayRequest};
use crate::autonomy::teach::Replay;
use crate::kinematics::Kinematics;
use std::path::PathBuf;
use std::sync::Arc;

impl TeachScreen {
    /// Asks the pilot to replay the path from where the arm is, if nothing stands in the way.
    pub(super) fn start_replay(&mut self, ctx: &Ctx<'_>) -> Outcome {
        let mut out = Outcome::none();
        if self.replaying() {
            self.say(
                &mut out,
                LogLevel::Warn,
                "a replay is running: Esc stops it first",
            );
            return out;
        }
        if let Some(why) = ctx.driving.busy() {
            self.say(&mut out, LogLevel::Warn, why);
            return out;
        }
        if self.path.waypoints.is_empty() {
            self.say(
                &mut out,
                LogLevel::Warn,
                "nothing to replay: record waypoints (Enter) or load a path (l)",
            );
            return out;
        }
        let Some(t) = ctx.telemetry() else {
            self.say(&mut out, LogLevel::Warn, "no contact with the arm yet");
            return out;
        };
        if t.estop.is_some() {
            self.say(
                &mut out,
                LogLevel::Warn,
                "E-stop engaged: clear it first (c on the dashboard)",
            );
            return out;
        }
        if !t.torque_on {
            self.say(
                &mut out,
                LogLevel::Warn,
                "torque is off: t switches it on (the arm holds where it is), then p replays",
            );
            return out;
        }
        let loops = if self.looped { None } else { Some(1) };
        let mut path = self.path.clone();
        path.name = self.shown_name().to_string();
        self.replay = Some(ReplayView::new(
            path.name.clone(),
            self.speed,
            loops,
            ctx.now_s(),
        ));
        let text = format!(
            "replaying \"{}\" ({} waypoints, {}, {})",
            path.name,
            path.waypoints.len(),
            speed_name(self.speed),
            if self.looped {
                "looped until Esc"
            } else {
                "once"
            }
        );
        self.say(&mut out, LogLevel::Info, text);
        out.push(Effect::Pilot(PilotRequest::Replay(Box::new(
            ReplayRequest {
                path,
                speed: self.speed,
                loops,
            },
        ))));
        out
    }

    /// Esc: stops the replay under way.
    pub(super) fn stop_replay(&mut self) -> Outcome {
        if self.replaying() {
            return Outcome::effect(Effect::Pilot(PilotRequest::Abort(
                "stopped by the operator (Esc)".into(),
            )));
        }
        let mut out = Outcome::none();
        self.say(&mut out, LogLevel::Info, "no replay to stop");
        out
    }

    /// The tip along the replay the next `p` would make, from where the arm is now (time,
    /// x y z in mm), thinned for plotting; `None` without waypoints or telemetry.
    pub fn planned_tip_path(
        &self,
        telemetry: Option<&ArmTelemetry>,
        kinematics: &Kinematics,
    ) -> Option<Vec<(f64, [f64; 3])>> {
        let t = telemetry?;
        if self.path.waypoints.is_empty() {
            return None;
        }
        let plan = Replay::new(
            &self.path,
            &t.present_rad(),
            &self.max_speed_rad_s,
            self.speed,
            1,
            self.grip_rad,
        );
        let n = 400;
        let d = plan.duration_s();
        Some(
            (0..=n)
                .map(|k| {
                    let ts = d * f64::from(k) / f64::from(n);
                    let p = kinematics.forward(&plan.sample(ts).0);
                    (ts, [p.x_mm, p.y_mm, p.z_mm])
                })
                .collect(),
        )
    }

    /// The taught waypoints' tips (FK), x y z in mm.
    pub fn waypoint_tips(&self, kinematics: &Kinematics) -> Vec<[f64; 3]> {
        let (open, closed) = self.grip_rad;
        self.path
            .waypoints
            .iter()
            .map(|w| {
                let p = kinematics.forward(&w.joints_rad(open, closed));
                [p.x_mm, p.y_mm, p.z_mm]
            })
            .collect()
    }

    /// A replay event from the pilot; at the end the executed path is saved as CSV.
    pub fn on_replay_event(&mut self, e: PilotEvent, ctx: &Ctx<'_>) -> Outcome {
        let mut out = Outcome::none();
        match e {
            PilotEvent::ReplayPass {
                name,
                pass,
                loops,
                pass_s,
            } => {
                let speed = self.speed;
                let now = ctx.now_s();
                let v = self
                    .replay
                    .get_or_insert_with(|| ReplayView::new(name, speed, loops, now));
                v.pass = pass;
                v.pass_s = pass_s;
                // The pass's first sample comes a tick later; the latest one is as near.
                v.pass_started_at_s = Some(v.points.last().map_or(0.0, |p| p.t_s));
            }
            PilotEvent::ReplaySample(s) => {
                let taught = ctx.feeds.kinematics.forward(&s.commanded_rad);
                if let Some(v) = self.replay.as_mut().filter(|v| v.running()) {
                    if v.samples.len() >= MAX_SAMPLES {
                        let cut = MAX_SAMPLES / 4;
                        v.samples.drain(..cut);
                        v.points.drain(..cut);
                        v.dropped += cut;
                    }
                    v.points.push(TipPoint {
                        t_s: s.time_s,
                        taught_mm: [taught.x_mm, taught.y_mm, taught.z_mm],
                        executed_mm: s.tip_mm,
                    });
                    v.samples.push(s);
                }
            }
            PilotEvent::ReplayFinished {
                name,
                passes,
                reason,
                elapsed_s,
            } => {
                let Some(v) = self.replay.as_mut().filter(|v| v.running()) else {
                    return out;
                };
                v.end = Some(ReplayEndView {
                    reason: reason.clone(),
                    passes,
                    elapsed_s,
                });
                let worst = v.worst_gap_mm();
                let samples = Arc::new(v.samples.clone());
                let speed = v.speed;
                let text = match &reason {
                    None => format!(
                        "replay of \"{name}\" finished: {passes} pass(es) in {elapsed_s:.1} s, executed within {worst:.1} mm of the taught tip"
                    ),
                    Some(r) => format!("replay of \"{name}\" stopped after {elapsed_s:.1} s: {r}"),
                };
                let level = if reason.is_none() {
                    LogLevel::Info
                } else {
                    LogLevel::Warn
                };
                self.say(&mut out, level, text);
                if !samples.is_empty() {
                    let file = self.paths_dir().join(format!(
                        "{}-executed-{}.csv",
                        self.shown_name(),
                        speed_name(speed)
                    ));
                    out.push(Effect::SaveReplayCsv { file, samples });
                }
            }
            _ => {}
        }
        out
    }

    /// The replay's CSV was written.
    pub fn on_replay_csv_saved(
        &mut self,
        file: PathBuf,
        result: Result<usize, FileError>,
    ) -> Outcome {
        let mut out = Outcome::none();
        let Some(v) = self.replay.as_mut() else {
            return out;
        };
        match result {
            Ok(rows) => {
                v.csv = Some(Ok(file.clone()));
                out.log(
                    LogLevel::Info,
                    format!("executed path: {rows} rows in {}", file.display()),
                );
            }
            Err(e) => {
                v.csv = Some(Err(e.clone()));
                self.say(
                    &mut out,
                    LogLevel::Error,
                    format!("executed path not written: {e}"),
                );
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::autonomy::teach::{PathSample, ReplaySpeed};
    use crate::config::ArmConfig;
    use crate::tui::keys::TeachAction;
    use crate::tui::test_feeds::{feeds, holding, keys};

    #[test]
    fn a_replay_is_asked_for_followed_and_its_path_saved() {
        let f = feeds(Some(holding()));
        let mut t = TeachScreen::new(&ArmConfig::builtin(), PathBuf::from("p"));
        let out = t.update(TeachAction::Replay, &keys(&f));
        assert!(out.effects.is_empty() && out.texts()[0].contains("nothing to replay"));
        t.update(TeachAction::Record, &keys(&f));
        t.update(TeachAction::ToggleSpeed, &keys(&f));
        let out = t.update(TeachAction::Replay, &keys(&f));
        let [Effect::Pilot(PilotRequest::Replay(r))] = out.effects.as_slice() else {
            panic!("{out:?}")
        };
        assert_eq!(
            (r.path.name.as_str(), r.speed, r.loops),
            ("untitled", ReplaySpeed::Fast, Some(1))
        );
        assert!(t.replaying());
        let again = t.update(TeachAction::Replay, &keys(&f));
        assert!(again.effects.is_empty() && again.texts()[0].contains("Esc stops it first"));

        let q = f
            .telemetry
            .as_ref()
            .map(|t| t.present_rad())
            .unwrap_or_default();
        let sample = PathSample {
            time_s: 0.5,
            commanded_rad: q,
            present_rad: q,
            tip_mm: [100.0, 0.0, 50.0],
        };
        t.on_replay_event(PilotEvent::ReplaySample(sample), &keys(&f));
        let finished = PilotEvent::ReplayFinished {
            name: "untitled".into(),
            passes: 1,
            reason: None,
            elapsed_s: 2.0,
        };
        let out = t.on_replay_event(finished, &keys(&f));
        assert!(!t.replaying());
        let [Effect::SaveReplayCsv { file, samples }] = out.effects.as_slice() else {
            panic!("{out:?}")
        };
        assert_eq!(file, &PathBuf::from("p/untitled-executed-fast.csv"));
        assert_eq!(samples.len(), 1);
        assert!(out.texts()[0].contains("finished: 1 pass(es) in 2.0 s"));
        assert!(t.planned_tip_path(None, &f.kinematics).is_none());
        assert!(
            t.planned_tip_path(f.telemetry.as_ref(), &f.kinematics)
                .is_some()
        );
    }
}
