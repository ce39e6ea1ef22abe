//! The arm over a Dynamixel bus: joints mapped to servos from `calibration/arm.toml`, set up
//! on connect (return delay 0, angle limits, torque limit), then every tick: one bulk read
//! for the MX-28s, one read per AX-12A (Protocol 1.0 has no sync read), one sync read for the
//! XL-320s, and one sync write per protocol for goals and speeds. A servo that fails a read
//! comes back stale with its last good values; a port that vanishes is reopened. The torque
//! state is the servos' own: read on connect, after every switch, and one servo in turn every
//! tenth cycle.

use super::hardware::{Alarms, ArmHardware, JointGoal, JointReading, LinkStats};
use armlab_core::config::ArmConfig;
use armlab_dynamixel::bus::{Bus, BusConfig, BusError, Reply, Transport, TransportError};
use armlab_dynamixel::control_table::{ControlTable, Reg};
use armlab_dynamixel::model::rpm_to_rad_s;
use armlab_dynamixel::{Protocol, ServoModel};
use armlab_kinematics::{JOINT_COUNT, Joint};
use std::time::{Duration, Instant};

/// Protocol 1.0 block read every tick: present position (36) to moving (46).
const V1_BLOCK: (u16, u16) = (36, 11);
/// XL-320 block: present position (37) to hardware error status (50).
const V2_BLOCK: (u16, u16) = (37, 14);

/// What can go wrong driving the arm over the bus.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BusArmError {
    /// The link is down (port vanished, adapter unplugged).
    #[error("{0}")]
    Link(#[from] BusError),
    /// No servo answered this cycle.
    #[error("no servo answers on {port}: is the arm powered and the cable in?")]
    Silent {
        /// The port.
        port: String,
    },
    /// A servo is not the model `arm.toml` says.
    #[error(
        "{joint} expects {expected} at ID {id}, but ID {id} is model {found}; fix calibration/arm.toml or the servo's ID"
    )]
    WrongModel {
        /// Joint.
        joint: Joint,
        /// Bus ID.
        id: u8,
        /// Configured model.
        expected: ServoModel,
        /// Model number found.
        found: u16,
    },
    /// Reopening the port failed.
    #[error("reconnecting failed: {0}")]
    Reconnect(TransportError),
    /// A servo's torque reads back other than it was just switched.
    #[error(
        "the {joint} servo (ID {id}) reads torque {} after it was switched {}: check its power and cable",
        if *wanted { "off" } else { "on" },
        if *wanted { "on" } else { "off" }
    )]
    TorqueNotSwitched {
        /// Joint.
        joint: Joint,
        /// Bus ID.
        id: u8,
        /// The state it was switched to.
        wanted: bool,
    },
}

/// Every this many read cycles one servo's torque enable is read back, in turn: a servo that
/// switched its torque off by itself (an alarm's shutdown, a reset after a power dip) shows
/// within a few tenths of a second, at one small read every tenth cycle.
const TORQUE_READ_EVERY_CYCLES: u64 = 10;

/// Opens the transport again after it vanished.
pub type Reopen<T> = Box<dyn FnMut() -> Result<T, TransportError> + Send>;

/// The arm on a bus.
pub struct BusArm<T: Transport> {
    bus: Bus<T>,
    arm: ArmConfig,
    last: [JointReading; JOINT_COUNT],
    set_up: bool,
    link_down: bool,
    reopen: Option<Reopen<T>>,
    next_reopen: Instant,
    reconnects: u64,
    window: (Instant, u64, u64),
    rates: (f64, f64),
    /// Read cycles so far: which one reads a servo's torque enable back.
    cycles: u64,
}

impl<T: Transport> std::fmt::Debug for BusArm<T> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BusArm")
            .field("port", &self.bus.transport().describe())
            .field("set_up", &self.set_up)
            .finish()
    }
}

fn word(d: &[u8], i: usize) -> u16 {
    u16::from_le_bytes([d[i], d[i + 1]])
}

impl<T: Transport> BusArm<T> {
    /// The arm on `transport`; `reopen` (if any) is used to reconnect after the port
    /// vanishes.
    pub fn new(transport: T, config: BusConfig, arm: ArmConfig, reopen: Option<Reopen<T>>) -> Self {
        BusArm {
            bus: Bus::new(transport, config),
            arm,
            last: [JointReading::default(); JOINT_COUNT],
            set_up: false,
            link_down: false,
            reopen,
            next_reopen: Instant::now(),
            reconnects: 0,
            window: (Instant::now(), 0, 0),
            rates: (0.0, 0.0),
            cycles: 0,
        }
    }

    /// Reads `j`'s torque enable from its servo.
    fn read_torque(&mut self, j: Joint) -> Result<bool, BusError> {
        let c = self.arm.joint(j);
        let (proto, id) = (c.servo.spec().protocol, c.id);
        let Some(r) = ControlTable::of(c.servo).get(Reg::TorqueEnable) else {
            return Ok(self.last[j.index()].torque_on);
        };
        let reply = self.bus.read(proto, id, r.address, 1)?;
        Ok(reply.data.first().is_some_and(|&v| v != 0))
    }

    /// The driver.
    pub fn bus(&self) -> &Bus<T> {
        &self.bus
    }

    /// The driver, mutably.
    pub fn bus_mut(&mut self) -> &mut Bus<T> {
        &mut self.bus
    }

    fn joints_of(&self, pred: impl Fn(ServoModel) -> bool) -> Vec<Joint> {
        Joint::ALL
            .into_iter()
            .filter(|&j| pred(self.arm.joint(j).servo))
            .collect()
    }

    fn id(&self, j: Joint) -> u8 {
        self.arm.joint(j).id
    }

    /// Checks each servo's model and writes the set-up registers when they differ.
    fn setup(&mut self) -> Result<(), BusArmError> {
        for j in Joint::ALL {
            let c = self.arm.joint(j).clone();
            let proto = c.servo.spec().protocol;
            let info = self.bus.ping(proto, c.id)?;
            if info.model_number != c.servo.spec().model_number {
                return Err(BusArmError::WrongModel {
                    joint: j,
                    id: c.id,
                    expected: c.servo,
                    found: info.model_number,
                });
            }
            let table = ControlTable::of(c.servo);
            let lim = self.arm.limits();
            let a = self.arm.joint_to_tick(j, lim.min_rad[j.index()]);
            let b = self.arm.joint_to_tick(j, lim.max_rad[j.index()]);
            let wanted = [
                (Reg::ReturnDelay, 0u16),
                (Reg::CwAngleLimit, a.min(b)),
                (Reg::CcwAngleLimit, a.max(b)),
                (Reg::TorqueLimit, 1023),
            ];
            for (reg, value) in wanted {
                let Some(r) = table.get(reg) else { continue };
                let now = self.bus.read(proto, c.id, r.address, u16::from(r.size))?;
                let current = if r.size == 2 {
                    word(&now.data, 0)
                } else {
                    u16::from(now.data[0])
                };
                if current != value {
                    let bytes = value.to_le_bytes();
                    self.bus
                        .write(proto, c.id, r.address, &bytes[..usize::from(r.size)])?;
                }
            }
        }
        // What the servos say, not what armlab last asked for: a servo powered up on its own
        // (or left on by another program) may hold torque already.
        for j in Joint::ALL {
            self.last[j.index()].torque_on = self.read_torque(j)?;
        }
        self.set_up = true;
        Ok(())
    }

    fn decode(&self, j: Joint, reply: &Reply) -> Option<JointReading> {
        let c = self.arm.joint(j);
        let spec = c.servo.spec();
        let dir = f64::from(c.direction);
        let d = &reply.data;
        let (pos, speed, load, volt, temp, moving, alarms) = match spec.protocol {
            Protocol::V1 => (
                word(d, 0),
                word(d, 2),
                word(d, 4),
                d[6],
                d[7],
                d[10],
                reply.error & 0x7F,
            ),
            Protocol::V2 => {
                let hw = d[13];
                let mut a = 0;
                if hw & 1 != 0 {
                    a |= Alarms::OVERLOAD;
                }
                if hw & 2 != 0 {
                    a |= Alarms::OVERHEATING;
                }
                if hw & 4 != 0 {
                    a |= Alarms::VOLTAGE;
                }
                (word(d, 0), word(d, 2), word(d, 4), d[8], d[9], d[12], a)
            }
        };
        // Values a servo cannot report mean the reply is not to be trusted.
        if pos >= spec.ticks || speed > 2047 || load > 2047 {
            return None;
        }
        let signed = |v: u16| {
            let m = f64::from(v & 0x3FF);
            if v & 0x400 != 0 { -m } else { m }
        };
        Some(JointReading {
            position_rad: self.arm.tick_to_joint(j, pos),
            speed_rad_s: signed(speed) * rpm_to_rad_s(spec.speed_unit_rpm) * dir,
            load_frac: signed(load) / 1023.0 * dir,
            voltage_v: f64::from(volt) / 10.0,
            temperature_c: f64::from(temp),
            torque_on: self.last[j.index()].torque_on,
            moving: moving != 0,
            alarms: Alarms(alarms),
            fresh: true,
        })
    }

    fn try_reconnect(&mut self) -> Result<(), BusArmError> {
        let now = Instant::now();
        if now < self.next_reopen {
            return Err(BusArmError::Silent {
                port: self.bus.transport().describe(),
            });
        }
        self.next_reopen = now + Duration::from_secs(1);
        let Some(reopen) = self.reopen.as_mut() else {
            return Err(BusArmError::Silent {
                port: self.bus.transport().describe(),
            });
        };
        let t = reopen().map_err(BusArmError::Reconnect)?;
        self.bus.replace_transport(t);
        self.reconnects += 1;
        self.link_down = false;
        self.set_up = false;
        Ok(())
    }

    fn read_cycle(&mut self) -> Result<[JointReading; JOINT_COUNT], BusArmError> {
        let mut out = self.last.map(|r| JointReading { fresh: false, ..r });
        let mut results: Vec<(Joint, Result<Reply, BusError>)> = Vec::new();
        let mx = self.joints_of(|m| m == ServoModel::Mx28);
        if !mx.is_empty() {
            let entries: Vec<_> = mx
                .iter()
                .map(|&j| (self.id(j), V1_BLOCK.0, V1_BLOCK.1))
                .collect();
            let replies = self.bus.bulk_read_v1(&entries)?;
            results.extend(mx.iter().copied().zip(replies.into_iter().map(|(_, r)| r)));
        }
        for j in self.joints_of(|m| m.spec().protocol == Protocol::V1 && m != ServoModel::Mx28) {
            let r = match self
                .bus
                .read(Protocol::V1, self.id(j), V1_BLOCK.0, V1_BLOCK.1)
            {
                Err(e) if e.is_link_down() => return Err(e.into()),
                r => r,
            };
            results.push((j, r));
        }
        let v2 = self.joints_of(|m| m.spec().protocol == Protocol::V2);
        if !v2.is_empty() {
            let ids: Vec<u8> = v2.iter().map(|&j| self.id(j)).collect();
            let replies = self.bus.sync_read(V2_BLOCK.0, V2_BLOCK.1, &ids)?;
            results.extend(v2.iter().copied().zip(replies.into_iter().map(|(_, r)| r)));
        }
        let mut any = false;
        for (j, r) in results {
            if let Ok(reply) = r {
                if let Some(reading) = self.decode(j, &reply) {
                    out[j.index()] = reading;
                    any = true;
                }
            }
        }
        if !any {
            return Err(BusArmError::Silent {
                port: self.bus.transport().describe(),
            });
        }
        self.cycles += 1;
        if self.cycles % TORQUE_READ_EVERY_CYCLES == 0 {
            let turn = (self.cycles / TORQUE_READ_EVERY_CYCLES) as usize % JOINT_COUNT;
            let j = Joint::ALL[turn];
            match self.read_torque(j) {
                Ok(on) => out[j.index()].torque_on = on,
                Err(e) if e.is_link_down() => return Err(e.into()),
                // A missed reply keeps what was known; the next turn reads it again.
                Err(_) => {}
            }
        }
        self.last = out;
        Ok(out)
    }

    fn count_rates(&mut self) {
        let s = self.bus.stats();
        let packets = s.packets_sent + s.packets_received;
        let (start, cycles, p0) = &mut self.window;
        *cycles += 1;
        let dt = start.elapsed().as_secs_f64();
        if dt >= 1.0 {
            self.rates = (*cycles as f64 / dt, (packets - *p0) as f64 / dt);
            *start = Instant::now();
            *cycles = 0;
            *p0 = packets;
        }
    }
}

impl<T: Transport> ArmHardware for BusArm<T> {
    type Error = BusArmError;

    fn read_joints(&mut self) -> Result<[JointReading; JOINT_COUNT], Self::Error> {
        if self.link_down {
            self.try_reconnect()?;
        }
        let result = (|| {
            if !self.set_up {
                self.setup()?;
            }
            self.read_cycle()
        })();
        if let Err(BusArmError::Link(e)) = &result {
            if e.is_link_down() {
                self.link_down = true;
            }
        }
        self.count_rates();
        result
    }

    fn write_goals(&mut self, goals: &[JointGoal; JOINT_COUNT]) -> Result<(), Self::Error> {
        for proto in [Protocol::V1, Protocol::V2] {
            let entries: Vec<(u8, Vec<u8>)> = Joint::ALL
                .iter()
                .filter(|&&j| self.arm.joint(j).servo.spec().protocol == proto)
                .map(|&j| {
                    let g = goals[j.index()];
                    let spec = self.arm.joint(j).servo.spec();
                    let tick = self.arm.joint_to_tick(j, g.position_rad).to_le_bytes();
                    let speed = spec.speed_value(g.speed_rad_s).to_le_bytes();
                    (self.id(j), vec![tick[0], tick[1], speed[0], speed[1]])
                })
                .collect();
            if !entries.is_empty() {
                self.bus.sync_write(proto, 30, 4, entries)?;
            }
        }
        Ok(())
    }

    fn set_torque(&mut self, enabled: bool) -> Result<(), Self::Error> {
        for proto in [Protocol::V1, Protocol::V2] {
            let entries: Vec<(u8, Vec<u8>)> = Joint::ALL
                .iter()
                .filter(|&&j| self.arm.joint(j).servo.spec().protocol == proto)
                .map(|&j| (self.id(j), vec![u8::from(enabled)]))
                .collect();
            if !entries.is_empty() {
                self.bus.sync_write(proto, 24, 1, entries)?;
            }
        }
        // Read back: a servo that missed the sync write (it has no reply) is written again on
        // its own, and one that still reads otherwise is an error, not an assumption.
        for j in Joint::ALL {
            let mut on = self.read_torque(j)?;
            if on != enabled {
                let c = self.arm.joint(j);
                if let Some(r) = ControlTable::of(c.servo).get(Reg::TorqueEnable) {
                    let (proto, id) = (c.servo.spec().protocol, c.id);
                    self.bus.write(proto, id, r.address, &[u8::from(enabled)])?;
                }
                on = self.read_torque(j)?;
            }
            self.last[j.index()].torque_on = on;
            if on != enabled {
                return Err(BusArmError::TorqueNotSwitched {
                    joint: j,
                    id: self.id(j),
                    wanted: enabled,
                });
            }
        }
        Ok(())
    }

    fn describe(&self) -> String {
        self.bus.transport().describe()
    }

    fn link_stats(&self) -> Option<LinkStats> {
        let s = self.bus.stats();
        Some(LinkStats {
            cycle_hz: self.rates.0,
            packets_per_s: self.rates.1,
            timeouts: s.timeouts,
            integrity_errors: s.integrity_errors,
            malformed: s.malformed,
            retries: s.retries,
            garbage_bytes: s.garbage_bytes,
            reconnects: self.reconnects,
        })
    }
}
