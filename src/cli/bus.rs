//! `armlab scan` and `armlab sim-bus`: the bus from the command line.

use super::CliError;
use super::faults::FaultArgs;
use crate::bus::{Bus, BusConfig, BusError, Found, SerialTransport, Transport, TransportError};
use crate::clock::{SharedClock, WallClock};
use crate::config::ArmConfig;
use crate::dynamixel::Protocol;
use crate::sim::SimWorld;
use crate::sim::bus::pty::PtyError;
use crate::sim::bus::{ServoLine, SimLink, serve_pty};
use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::{Arc, Mutex};
use std::time::Duration;

/// Which protocols to scan.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum ProtocolArg {
    /// Protocol 1.0 (AX, MX).
    #[value(name = "1")]
    V1,
    /// Protocol 2.0 (XL-320, X series).
    #[value(name = "2")]
    V2,
    /// Both, 1.0 first.
    Both,
}

/// Arguments of `armlab scan`. The bus is the one the console would drive: `--port` and
/// `--baud` (before or after `scan`), else `port` and `baud` in the config file, else the
/// built-in simulated arm.
#[derive(Debug, clap::Args)]
pub struct ScanArgs {
    /// Protocols to try.
    #[arg(long, value_enum, default_value_t = ProtocolArg::Both)]
    pub protocol: ProtocolArg,
    /// First ID to try.
    #[arg(long, default_value_t = 0)]
    pub from: u8,
    /// Last ID to try (at most 252).
    #[arg(long, default_value_t = 252)]
    pub to: u8,
    /// How long to wait for each answer, milliseconds (default: the console's --timeout-ms).
    #[arg(long)]
    pub timeout_ms: Option<u64>,
    /// The adapter echoes what it sends.
    #[arg(long)]
    pub skip_echo: bool,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// The bus a scan runs on, from the flags and the config file.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScanBus {
    /// The serial port, or None for the built-in simulated arm.
    pub port: Option<String>,
    /// Baud rate.
    pub baud: u32,
    /// How long to wait for each answer, milliseconds.
    pub timeout_ms: u64,
    /// The adapter echoes what it sends.
    pub skip_echo: bool,
}

/// What the command line says for the bus outside the subcommand's own flags.
#[derive(Debug, Clone, Default)]
pub struct GlobalBusFlags {
    /// `--port`.
    pub port: Option<String>,
    /// `--baud`.
    pub baud: Option<u32>,
    /// `--timeout-ms` before the subcommand.
    pub timeout_ms: u64,
    /// `--skip-echo` before the subcommand.
    pub skip_echo: bool,
}

impl ScanBus {
    /// The scan's bus: the flags, then the config file's `port` and `baud`, then the
    /// simulated arm at 1000000 baud.
    pub fn resolve(
        global: &GlobalBusFlags,
        a: &ScanArgs,
        config_port: Option<&str>,
        config_baud: Option<u32>,
    ) -> ScanBus {
        ScanBus {
            port: global
                .port
                .clone()
                .or_else(|| config_port.map(str::to_string)),
            baud: global.baud.or(config_baud).unwrap_or(1_000_000),
            timeout_ms: a.timeout_ms.unwrap_or(global.timeout_ms),
            skip_echo: a.skip_echo || global.skip_echo,
        }
    }
}

/// Arguments of `armlab sim-bus`.
#[derive(Debug, clap::Args)]
pub struct SimBusArgs {
    /// Where to put the symlink to the pseudo-terminal (for example /tmp/armlab-bus).
    #[arg(long)]
    pub link: PathBuf,
    /// Faults to inject.
    #[command(flatten)]
    pub faults: FaultArgs,
}

/// Why `armlab scan` or `armlab sim-bus` failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BusCommandError {
    /// The serial port cannot be opened (the message names it and what to check).
    #[error(transparent)]
    OpenPort(#[from] TransportError),
    /// The link failed in the middle of a scan.
    #[error("the scan in Protocol {protocol} stopped: {source}")]
    Scan {
        /// The protocol being scanned.
        protocol: Protocol,
        /// What the bus said.
        source: BusError,
    },
    /// The simulated servos cannot be served on a pseudo-terminal (the message names the
    /// link and what to do).
    #[error(transparent)]
    Serve(#[from] PtyError),
}

fn protocols(p: ProtocolArg) -> Vec<Protocol> {
    match p {
        ProtocolArg::V1 => vec![Protocol::V1],
        ProtocolArg::V2 => vec![Protocol::V2],
        ProtocolArg::Both => vec![Protocol::V1, Protocol::V2],
    }
}

fn scan_on<T: Transport>(bus: &mut Bus<T>, a: &ScanArgs) -> Result<Vec<Found>, BusCommandError> {
    let mut found = Vec::new();
    let to = a.to.min(252);
    let total = u32::from(to.saturating_sub(a.from)) + 1;
    for p in protocols(a.protocol) {
        let mut err = std::io::stderr().lock();
        let r = bus.scan(p, a.from..=to, |id| {
            let done = u32::from(id - a.from) + 1;
            let _ = write!(
                err,
                "\rscanning Protocol {p}: ID {id:>3} ({done}/{total})   "
            );
            let _ = err.flush();
        });
        let _ = writeln!(err);
        found.extend(r.map_err(|source| BusCommandError::Scan {
            protocol: p,
            source,
        })?);
    }
    Ok(found)
}

/// `armlab scan`: what answers on the bus `on` (ID, model, firmware, protocol).
pub fn scan(arm: &ArmConfig, a: &ScanArgs, on: &ScanBus) -> Result<ExitCode, CliError> {
    let config = BusConfig {
        timeout: Duration::from_millis(on.timeout_ms.max(1)),
        retries: 0,
        skip_echo: on.skip_echo,
    };
    let found = match &on.port {
        Some(port) => {
            eprintln!("scanning {port} at {} baud", on.baud);
            let t = SerialTransport::open(port, on.baud).map_err(BusCommandError::from)?;
            scan_on(&mut Bus::new(t, config), a)?
        }
        None => {
            eprintln!(
                "scanning the built-in simulated arm (no --port given, and no port in the config file)"
            );
            let clock: SharedClock = Arc::new(WallClock::new());
            let world = Arc::new(Mutex::new(SimWorld::new(arm)));
            let link = SimLink::new(ServoLine::new(arm, world, clock), on.baud, true);
            scan_on(&mut Bus::new(link, config), a)?
        }
    };
    print_found(&found, a.json)?;
    Ok(if found.is_empty() {
        ExitCode::from(1)
    } else {
        ExitCode::SUCCESS
    })
}

/// The scan's findings on stdout: a JSON array, a table, or what to check when nothing
/// answered.
fn print_found(found: &[Found], json: bool) -> std::io::Result<()> {
    let mut out = std::io::stdout().lock();
    if json {
        let rows: Vec<serde_json::Value> = found
            .iter()
            .map(|f| {
                serde_json::json!({
                    "id": f.id,
                    "model_number": f.model_number,
                    "model": f.model.map(|m| m.to_string()),
                    "firmware": f.firmware,
                    "protocol": f.protocol.to_string(),
                })
            })
            .collect();
        writeln!(out, "{}", serde_json::Value::Array(rows))?;
    } else if found.is_empty() {
        writeln!(
            out,
            "nothing answered. Check power, cable, --baud and the IDs range; an FTDI adapter may need a longer --timeout-ms"
        )?;
    } else {
        writeln!(out, " ID  model            firmware  protocol")?;
        for f in found {
            let name = f
                .model
                .map_or_else(|| "unknown".to_string(), |m| m.to_string());
            writeln!(
                out,
                "{:>3}  {:<16} {:>8}  {}",
                f.id,
                format!("{name} ({})", f.model_number),
                f.firmware,
                f.protocol
            )?;
        }
    }
    Ok(())
}

/// `armlab sim-bus`: serve the simulated arm's servos on a pseudo-terminal until interrupted.
pub fn sim_bus(
    arm: &ArmConfig,
    servos: Option<crate::sim::config::ServoProfile>,
    baud: u32,
    a: &SimBusArgs,
) -> Result<ExitCode, CliError> {
    let faults = a.faults.to_faults()?;
    let clock: SharedClock = Arc::new(WallClock::new());
    let mut sim = crate::sim::config::SimConfig::builtin();
    if let Some(p) = servos {
        sim.servos.profile = p;
    }
    let world = Arc::new(Mutex::new(SimWorld::with_config(arm, &sim)));
    let _stepper =
        crate::sim::spawn_stepper(world.clone(), clock.clone(), Duration::from_millis(2));
    let mut line = ServoLine::new(arm, world, clock);
    line.inject(&faults);
    let server = serve_pty(line, &a.link, baud).map_err(BusCommandError::from)?;
    println!(
        "serving the simulated arm's six {} servos on {} -> {} at {} baud (IDs {}); Ctrl-C stops",
        sim.servos.profile,
        server.link.display(),
        server.device,
        baud,
        arm.joints
            .iter()
            .map(|j| format!("{} {} {}", j.id, j.servo, j.name))
            .collect::<Vec<_>>()
            .join(", ")
    );
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()?;
    rt.block_on(async {
        let mut term = tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())?;
        tokio::select! {
            r = tokio::signal::ctrl_c() => r,
            _ = term.recv() => Ok(()),
        }
    })?;
    let served = server.served.load(std::sync::atomic::Ordering::Relaxed);
    let stats = server.stop().map(|l| l.stats()).unwrap_or_default();
    println!(
        "stopped after {served} instruction packets ({} with a bad checksum or CRC ignored, {} reply bytes faulted)",
        stats.integrity_errors, stats.faulted_bytes
    );
    Ok(ExitCode::SUCCESS)
}
