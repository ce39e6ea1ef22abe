//! The command line: `armlab` (the console), `fk`, `ik`, `scan`, `sim-bus`, `sim`, `detect`.

mod accuracy;
mod bus;
mod detect;
mod faults;
mod kin;
mod repeat;
pub mod sim;
mod task;

use crate::config::{
    ArmConfig, CameraSpec, ConfigError, GraphicsChoice, UserConfig, calibration_dir,
};
use crate::tui::{ArmSource, ConsoleError, ConsoleOptions, run_console};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// armlab: operator console and simulator for a 6-DOF Dynamixel block-sorting arm.
#[derive(Debug, Parser)]
#[command(name = "armlab", version, about, long_about = None)]
pub struct Cli {
    /// Directory with arm.toml (default: $ARMLAB_CALIBRATION, ./calibration, or the built-in one).
    #[arg(long, global = true, value_name = "DIR")]
    pub calibration: Option<PathBuf>,
    /// Console theme: dark (default), light, high-contrast, or a file in ~/.config/armlab/themes/.
    #[arg(long)]
    pub theme: Option<String>,
    /// Drive a real arm on this serial port (for example /dev/ttyUSB0) instead of the simulator
    /// (the console and `scan`; default: `port` in the config file).
    #[arg(long, global = true)]
    pub port: Option<String>,
    /// Baud rate of the bus (default: `baud` in the config file, else 1000000).
    #[arg(long, global = true)]
    pub baud: Option<u32>,
    /// Camera: sim (the default on the simulator), none, files:RGB.png,DEPTH.png, dir:PATH,
    /// v4l2:/dev/video0 or openni2:0.
    #[arg(long, value_name = "SOURCE")]
    pub camera: Option<CameraSpec>,
    /// How camera pictures are drawn: auto (ask the terminal), sixel, kitty, iterm, halfblocks
    /// or ascii.
    #[arg(long, value_name = "MODE")]
    pub graphics: Option<GraphicsChoice>,
    /// The USB adapter echoes what it sends (some home-made half-duplex adapters).
    #[arg(long)]
    pub skip_echo: bool,
    /// How long to wait for a servo's reply, milliseconds.
    #[arg(long, default_value_t = 25)]
    pub timeout_ms: u64,
    /// Faults to inject into the simulated bus.
    #[command(flatten)]
    pub faults: faults::FaultArgs,
    /// The console's calibration of the simulated camera: corners (found in its frames, as
    /// the Calibrate wizard's procedure takes them), picked (the true corners with a seeded
    /// 1.5 px picking error), truth (the simulator's own cameras) or a camera.toml FILE.
    /// Default: the one made on the simulator with the wizard, if camera.toml is that, else
    /// corners.
    #[arg(long, value_name = "corners|picked|truth|FILE")]
    pub camera_calibration: Option<crate::rig::calibrate::CalibrationChoice>,
    /// Simulated servos: bench (as the real ones: they sag under load, play and differ) or
    /// ideal (they reach their goal whatever the load). Default: sim.toml's [servos] profile.
    #[arg(long, global = true, value_name = "PROFILE")]
    pub servos: Option<crate::sim::config::ServoProfile>,
    /// What to do; without one, the console opens on the simulator.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Forward kinematics: the tool pose for four joint angles in degrees.
    #[command(allow_negative_numbers = true)]
    Fk(kin::FkArgs),
    /// Inverse kinematics: joint angles for a tip position in mm.
    #[command(allow_negative_numbers = true)]
    Ik(kin::IkArgs),
    /// Run a competition task headless on the simulator and report.
    Task(task::TaskArgs),
    /// Replay a taught path headless on the simulator's target holes and report.
    Repeat(repeat::RepeatArgs),
    /// The paper's motion-accuracy test (Table IV) on the simulator.
    Accuracy(accuracy::AccuracyArgs),
    /// List the servos that answer on a bus (ID, model, firmware, protocol).
    Scan(bus::ScanArgs),
    /// Serve the simulated arm's servos on a pseudo-terminal for other programs.
    SimBus(bus::SimBusArgs),
    /// The simulator from the command line: render test frames, print task layouts.
    Sim(sim::SimArgs),
    /// Detect blocks in an RGB PNG and a 16-bit depth PNG.
    Detect(detect::DetectArgs),
}

/// Why a command failed (exit code 2; a target the arm cannot reach is exit code 1).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CliError {
    /// A configuration file is missing or broken.
    #[error(transparent)]
    Config(#[from] ConfigError),
    /// The console failed.
    #[error(transparent)]
    Console(#[from] ConsoleError),
    /// A simulator command failed.
    #[error(transparent)]
    Sim(sim::SimCommandError),
    /// A camera frame could not be read.
    #[error(transparent)]
    Camera(#[from] crate::vision::CameraError),
    /// Detection failed.
    #[error(transparent)]
    Vision(#[from] crate::vision::VisionError),
    /// Output could not be written.
    #[error("cannot write output: {0}")]
    Output(#[from] std::io::Error),
    /// The bus could not be used.
    #[error(transparent)]
    Bus(#[from] bus::BusCommandError),
    /// A fault to inject makes no sense.
    #[error(transparent)]
    Faults(#[from] faults::FaultArgError),
    /// A headless run could not be carried out (not a task that failed: that is a report).
    #[error(transparent)]
    Headless(#[from] crate::rig::headless::HeadlessError),
    /// An argument makes no sense.
    #[error("{0}")]
    Usage(String),
}

/// The name of a command that runs on the simulator only (it refuses `--port`).
fn simulator_only(c: &Command) -> Option<&'static str> {
    match c {
        Command::Task(_) => Some("task"),
        Command::Repeat(_) => Some("repeat"),
        Command::Accuracy(_) => Some("accuracy"),
        Command::SimBus(_) => Some("sim-bus"),
        _ => None,
    }
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> Result<ExitCode, CliError> {
    let dir = cli.calibration.clone().unwrap_or_else(calibration_dir);
    if let Some(Command::Detect(a)) = &cli.command {
        return detect::run(&dir, a);
    }
    let arm = ArmConfig::load_from_dir(&dir)?;
    if let (Some(port), Some(name)) = (&cli.port, cli.command.as_ref().and_then(simulator_only)) {
        return Err(CliError::Usage(if name == "sim-bus" {
            format!(
                "armlab sim-bus serves the simulated arm on a pseudo-terminal (--link); \
                 --port {port} names a real arm's port: leave it out"
            )
        } else {
            format!(
                "armlab {name} runs on the simulator only, so --port {port} is refused. On the \
                 real arm the console runs tasks (Tasks screen), replays taught paths (Teach \
                 screen) and jogs: armlab --port {port}"
            )
        }));
    }
    match cli.command {
        None => {
            let faults = cli.faults.to_faults()?;
            // ~/.config/armlab/config.toml, overridden by the flags.
            let user = UserConfig::load_default()?;
            let source = match cli.port.or(user.port) {
                Some(path) => ArmSource::Serial {
                    path,
                    baud: cli.baud.or(user.baud).unwrap_or(1_000_000),
                    skip_echo: cli.skip_echo,
                    timeout_ms: cli.timeout_ms,
                },
                None => ArmSource::Simulator { faults },
            };
            run_console(ConsoleOptions {
                arm,
                theme: cli.theme.or(user.theme).unwrap_or_else(|| "dark".into()),
                source,
                calibration: dir,
                servos: cli.servos,
                camera: cli.camera.or(user.camera),
                graphics: cli
                    .graphics
                    .or(user.graphics)
                    .unwrap_or(GraphicsChoice::Auto),
                camera_calibration: cli.camera_calibration,
            })?;
            Ok(ExitCode::SUCCESS)
        }
        Some(Command::Fk(a)) => kin::fk(&arm, &a),
        Some(Command::Ik(a)) => kin::ik(&arm, &a),
        Some(Command::Task(a)) => task::run(&arm, &dir, cli.servos, &a),
        Some(Command::Repeat(a)) => repeat::run(&arm, &dir, cli.servos, &a),
        Some(Command::Accuracy(a)) => accuracy::run(&arm, &dir, cli.servos, &a),
        Some(Command::Scan(a)) => {
            let user = UserConfig::load_default()?;
            let global = bus::GlobalBusFlags {
                port: cli.port,
                baud: cli.baud,
                timeout_ms: cli.timeout_ms,
                skip_echo: cli.skip_echo,
            };
            let on = bus::ScanBus::resolve(&global, &a, user.port.as_deref(), user.baud);
            bus::scan(&arm, &a, &on)
        }
        Some(Command::SimBus(a)) => {
            bus::sim_bus(&arm, cli.servos, cli.baud.unwrap_or(1_000_000), &a)
        }
        Some(Command::Sim(a)) => sim::run(&arm, &dir, &a),
        Some(Command::Detect(a)) => detect::run(&dir, &a),
    }
}
