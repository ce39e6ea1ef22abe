//! `armlab sim render` and `armlab sim layout`: test frames with their ground truth, and the
//! seeded starting layouts, from the command line.

use super::CliError;
use crate::config::{ArmConfig, atomic_write};
use crate::sim::scene::SceneRecord;
use crate::sim::{
    Layout, LayoutError, LayoutRules, SimConfig, SimKinect, SimWorld, TaskId, UnknownTask, generate,
};
use crate::vision::png::{PngError, write_depth_png, write_rgb_png};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `armlab sim`.
#[derive(Debug, clap::Args)]
pub struct SimArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: SimCommand,
}

/// `armlab sim` subcommands.
#[derive(Debug, clap::Subcommand)]
pub enum SimCommand {
    /// Render a layout as the simulated Kinect sees it: writes rgb.png, depth16.png (raw
    /// depth << 6, like the real files) and scene.toml (ground truth, camera poses and
    /// intrinsics) into --out.
    Render(RenderArgs),
    /// Print a task's starting layout for a seed as TOML (or save it with --out).
    Layout(LayoutArgs),
}

/// Arguments of `armlab sim render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// Task whose layout to render: 1-5 or teach (or a name: pick-place, line-up, ...).
    #[arg(long, value_parser = parse_task, required_unless_present = "layout")]
    pub task: Option<TaskId>,
    /// Seed of the layout.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Render this layout file instead of a generated one.
    #[arg(long, value_name = "FILE", conflicts_with = "task")]
    pub layout: Option<PathBuf>,
    /// Directory for rgb.png, depth16.png and scene.toml (created if missing).
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Light scale (1 nominal; above about 1.3 the board saturates).
    #[arg(long)]
    pub exposure: Option<f64>,
}

/// Arguments of `armlab sim layout`.
#[derive(Debug, clap::Args)]
pub struct LayoutArgs {
    /// Task: 1-5 or teach.
    #[arg(long, value_parser = parse_task)]
    pub task: TaskId,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Save to this file instead of printing.
    #[arg(long, value_name = "FILE")]
    pub out: Option<PathBuf>,
}

/// `--task`: a number (1-5) or a name; the error names what was given and the choices.
fn parse_task(s: &str) -> Result<TaskId, UnknownTask> {
    s.parse::<TaskId>()
}

/// Why a simulator command failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimCommandError {
    /// No layout could be generated.
    #[error(transparent)]
    Layout(#[from] LayoutError),
    /// A frame could not be written.
    #[error(transparent)]
    Png(#[from] PngError),
    /// The output directory could not be made.
    #[error("cannot create the output directory \"{path}\": {source}")]
    OutDir {
        /// The directory.
        path: PathBuf,
        /// What the OS said.
        source: std::io::Error,
    },
    /// Neither a task nor a layout file was given.
    #[error("nothing to render: give --task N (1-5 or teach) or --layout FILE")]
    NoLayout,
    /// An exposure that is not a positive number.
    #[error("exposure \"{given}\" is not usable; give a number from 0.05 to 5 (1 is nominal)")]
    Exposure {
        /// What was given.
        given: f64,
    },
}

/// Runs `armlab sim ...`.
pub fn run(arm: &ArmConfig, calibration: &Path, args: &SimArgs) -> Result<ExitCode, CliError> {
    let sim = SimConfig::load_from_dir(calibration)?;
    match &args.command {
        SimCommand::Render(a) => render(arm, &sim, a),
        SimCommand::Layout(a) => {
            let layout =
                generate(a.task, a.seed, &LayoutRules::default()).map_err(SimCommandError::from)?;
            match &a.out {
                Some(p) => {
                    layout.save(p)?;
                    eprintln!("wrote {}", p.display());
                }
                None => std::io::stdout().write_all(layout.to_toml().as_bytes())?,
            }
            Ok(ExitCode::SUCCESS)
        }
    }
}

fn render(arm: &ArmConfig, sim: &SimConfig, a: &RenderArgs) -> Result<ExitCode, CliError> {
    let layout = match (&a.layout, a.task) {
        (Some(p), _) => Layout::load(p)?,
        (None, Some(task)) => {
            generate(task, a.seed, &LayoutRules::default()).map_err(SimCommandError::from)?
        }
        (None, None) => return Err(SimCommandError::NoLayout.into()),
    };
    if let Some(e) = a.exposure {
        if !(0.05..=5.0).contains(&e) {
            return Err(SimCommandError::Exposure { given: e }.into());
        }
    }
    std::fs::create_dir_all(&a.out).map_err(|source| SimCommandError::OutDir {
        path: a.out.clone(),
        source,
    })?;
    let mut world = SimWorld::with_config(arm, sim);
    world.load_layout(&layout);
    // Let stacks settle the way they would on a real table before the picture.
    world.settle(3.0);
    let mut kinect = SimKinect::new(sim, layout.seed.unwrap_or(a.seed));
    if let Some(e) = a.exposure {
        kinect.set_exposure(e);
    }
    let frame = kinect.capture(&world);
    write_rgb_png(&a.out.join("rgb.png"), &frame).map_err(SimCommandError::from)?;
    write_depth_png(&a.out.join("depth16.png"), &frame).map_err(SimCommandError::from)?;
    let scene = SceneRecord::of(&world, &kinect);
    let scene_path = a.out.join("scene.toml");
    atomic_write(&scene_path, scene.to_toml().as_bytes())?;
    eprintln!(
        "wrote rgb.png, depth16.png and scene.toml ({} blocks) to {}",
        scene.blocks.len(),
        a.out.display()
    );
    Ok(ExitCode::SUCCESS)
}

impl From<SimCommandError> for CliError {
    fn from(e: SimCommandError) -> Self {
        CliError::Sim(e)
    }
}
