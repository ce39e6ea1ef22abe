//! Control tables as data: for each model the registers with address, size, access, memory
//! area, default, valid range and the unit that turns raw values into SI. The driver reads
//! and writes by [`Reg`] name; the simulated servos are built from the same tables.

use super::ServoModel;
use super::model::rpm_to_rad_s;

/// Who may write a register.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Access {
    /// Read only.
    Read,
    /// Read and write.
    ReadWrite,
}

/// Where a register lives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Area {
    /// Kept across power cycles; written rarely (it wears).
    Eeprom,
    /// Lost at power off.
    Ram,
}

/// How a raw value maps to SI.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// A count or code with no physical unit.
    Raw,
    /// Position ticks: radians from the centre tick.
    Position,
    /// Moving speed: value x the model's speed unit (0 = maximum).
    Speed,
    /// Present speed: 0-1023 counter-clockwise, bit 10 set for clockwise.
    SignedSpeed,
    /// Load: 0-1023 of maximum torque, bit 10 set for clockwise.
    SignedLoad,
    /// Torque as 0-1023 of maximum.
    TorqueFraction,
    /// Tenths of a volt.
    DeciVolt,
    /// Degrees Celsius.
    Celsius,
    /// Return delay: 2 microseconds per unit.
    TwoMicros,
}

/// Named registers the driver and the simulator use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[allow(missing_docs)]
pub enum Reg {
    ModelNumber,
    Firmware,
    Id,
    BaudRate,
    ReturnDelay,
    CwAngleLimit,
    CcwAngleLimit,
    MaxTorque,
    StatusReturnLevel,
    TorqueEnable,
    Led,
    GoalPosition,
    MovingSpeed,
    TorqueLimit,
    PresentPosition,
    PresentSpeed,
    PresentLoad,
    PresentVoltage,
    PresentTemperature,
    Registered,
    Moving,
    HardwareError,
    Other(&'static str),
}

/// One register.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Register {
    /// Name.
    pub reg: Reg,
    /// Name as in the ROBOTIS manual.
    pub label: &'static str,
    /// Address.
    pub address: u16,
    /// Size in bytes (1 or 2).
    pub size: u8,
    /// Access.
    pub access: Access,
    /// Memory area.
    pub area: Area,
    /// Factory default.
    pub default: u16,
    /// Smallest valid value.
    pub min: u16,
    /// Largest valid value.
    pub max: u16,
    /// Unit of the value.
    pub unit: Unit,
}

use Access::{Read as R, ReadWrite as RW};
use Area::{Eeprom as E, Ram as M};

#[allow(clippy::too_many_arguments)]
const fn r(
    reg: Reg,
    label: &'static str,
    address: u16,
    size: u8,
    access: Access,
    area: Area,
    default: u16,
    min: u16,
    max: u16,
    unit: Unit,
) -> Register {
    Register {
        reg,
        label,
        address,
        size,
        access,
        area,
        default,
        min,
        max,
        unit,
    }
}

/// MX-28 (Protocol 1.0 firmware).
pub const MX28: &[Register] = &[
    r(
        Reg::ModelNumber,
        "Model Number",
        0,
        2,
        R,
        E,
        29,
        0,
        65535,
        Unit::Raw,
    ),
    r(
        Reg::Firmware,
        "Firmware Version",
        2,
        1,
        R,
        E,
        36,
        0,
        255,
        Unit::Raw,
    ),
    r(Reg::Id, "ID", 3, 1, RW, E, 1, 0, 253, Unit::Raw),
    r(
        Reg::BaudRate,
        "Baud Rate",
        4,
        1,
        RW,
        E,
        34,
        0,
        254,
        Unit::Raw,
    ),
    r(
        Reg::ReturnDelay,
        "Return Delay Time",
        5,
        1,
        RW,
        E,
        250,
        0,
        254,
        Unit::TwoMicros,
    ),
    r(
        Reg::CwAngleLimit,
        "CW Angle Limit",
        6,
        2,
        RW,
        E,
        0,
        0,
        4095,
        Unit::Position,
    ),
    r(
        Reg::CcwAngleLimit,
        "CCW Angle Limit",
        8,
        2,
        RW,
        E,
        4095,
        0,
        4095,
        Unit::Position,
    ),
    r(
        Reg::Other("temperature limit"),
        "Temperature Limit",
        11,
        1,
        RW,
        E,
        80,
        0,
        99,
        Unit::Celsius,
    ),
    r(
        Reg::Other("min voltage limit"),
        "Min Voltage Limit",
        12,
        1,
        RW,
        E,
        60,
        50,
        160,
        Unit::DeciVolt,
    ),
    r(
        Reg::Other("max voltage limit"),
        "Max Voltage Limit",
        13,
        1,
        RW,
        E,
        160,
        50,
        160,
        Unit::DeciVolt,
    ),
    r(
        Reg::MaxTorque,
        "Max Torque",
        14,
        2,
        RW,
        E,
        1023,
        0,
        1023,
        Unit::TorqueFraction,
    ),
    r(
        Reg::StatusReturnLevel,
        "Status Return Level",
        16,
        1,
        RW,
        E,
        2,
        0,
        2,
        Unit::Raw,
    ),
    r(
        Reg::Other("alarm led"),
        "Alarm LED",
        17,
        1,
        RW,
        E,
        36,
        0,
        127,
        Unit::Raw,
    ),
    r(
        Reg::Other("shutdown"),
        "Shutdown",
        18,
        1,
        RW,
        E,
        36,
        0,
        127,
        Unit::Raw,
    ),
    r(
        Reg::Other("multi turn offset"),
        "Multi Turn Offset",
        20,
        2,
        RW,
        E,
        0,
        0,
        65535,
        Unit::Raw,
    ),
    r(
        Reg::Other("resolution divider"),
        "Resolution Divider",
        22,
        1,
        RW,
        E,
        1,
        1,
        4,
        Unit::Raw,
    ),
    r(
        Reg::TorqueEnable,
        "Torque Enable",
        24,
        1,
        RW,
        M,
        0,
        0,
        1,
        Unit::Raw,
    ),
    r(Reg::Led, "LED", 25, 1, RW, M, 0, 0, 1, Unit::Raw),
    r(
        Reg::Other("d gain"),
        "D Gain",
        26,
        1,
        RW,
        M,
        0,
        0,
        254,
        Unit::Raw,
    ),
    r(
        Reg::Other("i gain"),
        "I Gain",
        27,
        1,
        RW,
        M,
        0,
        0,
        254,
        Unit::Raw,
    ),
    r(
        Reg::Other("p gain"),
        "P Gain",
        28,
        1,
        RW,
        M,
        32,
        0,
        254,
        Unit::Raw,
    ),
    r(
        Reg::GoalPosition,
        "Goal Position",
        30,
        2,
        RW,
        M,
        2048,
        0,
        4095,
        Unit::Position,
    ),
    r(
        Reg::MovingSpeed,
        "Moving Speed",
        32,
        2,
        RW,
        M,
        0,
        0,
        1023,
        Unit::Speed,
    ),
    r(
        Reg::TorqueLimit,
        "Torque Limit",
        34,
        2,
        RW,
        M,
        1023,
        0,
        1023,
        Unit::TorqueFraction,
    ),
    r(
        Reg::PresentPosition,
        "Present Position",
        36,
        2,
        R,
        M,
        2048,
        0,
        4095,
        Unit::Position,
    ),
    r(
        Reg::PresentSpeed,
        "Present Speed",
        38,
        2,
        R,
        M,
        0,
        0,
        2047,
        Unit::SignedSpeed,
    ),
    r(
        Reg::PresentLoad,
        "Present Load",
        40,
        2,
        R,
        M,
        0,
        0,
        2047,
        Unit::SignedLoad,
    ),
    r(
        Reg::PresentVoltage,
        "Present Voltage",
        42,
        1,
        R,
        M,
        120,
        0,
        255,
        Unit::DeciVolt,
    ),
    r(
        Reg::PresentTemperature,
        "Present Temperature",
        43,
        1,
        R,
        M,
        32,
        0,
        255,
        Unit::Celsius,
    ),
    r(
        Reg::Registered,
        "Registered",
        44,
        1,
        R,
        M,
        0,
        0,
        1,
        Unit::Raw,
    ),
    r(Reg::Moving, "Moving", 46, 1, R, M, 0, 0, 1, Unit::Raw),
    r(Reg::Other("lock"), "Lock", 47, 1, RW, M, 0, 0, 1, Unit::Raw),
    r(
        Reg::Other("punch"),
        "Punch",
        48,
        2,
        RW,
        M,
        0,
        0,
        1023,
        Unit::Raw,
    ),
    r(
        Reg::Other("goal acceleration"),
        "Goal Acceleration",
        73,
        1,
        RW,
        M,
        0,
        0,
        254,
        Unit::Raw,
    ),
];

/// AX-12A.
pub const AX12A: &[Register] = &[
    r(
        Reg::ModelNumber,
        "Model Number",
        0,
        2,
        R,
        E,
        12,
        0,
        65535,
        Unit::Raw,
    ),
    r(
        Reg::Firmware,
        "Firmware Version",
        2,
        1,
        R,
        E,
        24,
        0,
        255,
        Unit::Raw,
    ),
    r(Reg::Id, "ID", 3, 1, RW, E, 1, 0, 253, Unit::Raw),
    r(
        Reg::BaudRate,
        "Baud Rate",
        4,
        1,
        RW,
        E,
        1,
        0,
        254,
        Unit::Raw,
    ),
    r(
        Reg::ReturnDelay,
        "Return Delay Time",
        5,
        1,
        RW,
        E,
        250,
        0,
        254,
        Unit::TwoMicros,
    ),
    r(
        Reg::CwAngleLimit,
        "CW Angle Limit",
        6,
        2,
        RW,
        E,
        0,
        0,
        1023,
        Unit::Position,
    ),
    r(
        Reg::CcwAngleLimit,
        "CCW Angle Limit",
        8,
        2,
        RW,
        E,
        1023,
        0,
        1023,
        Unit::Position,
    ),
    r(
        Reg::Other("temperature limit"),
        "Temperature Limit",
        11,
        1,
        RW,
        E,
        70,
        0,
        99,
        Unit::Celsius,
    ),
    r(
        Reg::Other("min voltage limit"),
        "Min Voltage Limit",
        12,
        1,
        RW,
        E,
        60,
        50,
        250,
        Unit::DeciVolt,
    ),
    r(
        Reg::Other("max voltage limit"),
        "Max Voltage Limit",
        13,
        1,
        RW,
        E,
        140,
        50,
        250,
        Unit::DeciVolt,
    ),
    r(
        Reg::MaxTorque,
        "Max Torque",
        14,
        2,
        RW,
        E,
        1023,
        0,
        1023,
        Unit::TorqueFraction,
    ),
    r(
        Reg::StatusReturnLevel,
        "Status Return Level",
        16,
        1,
        RW,
        E,
        2,
        0,
        2,
        Unit::Raw,
    ),
    r(
        Reg::Other("alarm led"),
        "Alarm LED",
        17,
        1,
        RW,
        E,
        36,
        0,
        127,
        Unit::Raw,
    ),
    r(
        Reg::Other("shutdown"),
        "Shutdown",
        18,
        1,
        RW,
        E,
        36,
        0,
        127,
        Unit::Raw,
    ),
    r(
        Reg::TorqueEnable,
        "Torque Enable",
        24,
        1,
        RW,
        M,
        0,
        0,
        1,
        Unit::Raw,
    ),
    r(Reg::Led, "LED", 25, 1, RW, M, 0, 0, 1, Unit::Raw),
    r(
        Reg::Other("cw compliance margin"),
        "CW Compliance Margin",
        26,
        1,
        RW,
        M,
        1,
        0,
        255,
        Unit::Raw,
    ),
    r(
        Reg::Other("ccw compliance margin"),
        "CCW Compliance Margin",
        27,
        1,
        RW,
        M,
        1,
        0,
        255,
        Unit::Raw,
    ),
    r(
        Reg::Other("cw compliance slope"),
        "CW Compliance Slope",
        28,
        1,
        RW,
        M,
        32,
        0,
        255,
        Unit::Raw,
    ),
    r(
        Reg::Other("ccw compliance slope"),
        "CCW Compliance Slope",
        29,
        1,
        RW,
        M,
        32,
        0,
        255,
        Unit::Raw,
    ),
    r(
        Reg::GoalPosition,
        "Goal Position",
        30,
        2,
        RW,
        M,
        512,
        0,
        1023,
        Unit::Position,
    ),
    r(
        Reg::MovingSpeed,
        "Moving Speed",
        32,
        2,
        RW,
        M,
        0,
        0,
        1023,
        Unit::Speed,
    ),
    r(
        Reg::TorqueLimit,
        "Torque Limit",
        34,
        2,
        RW,
        M,
        1023,
        0,
        1023,
        Unit::TorqueFraction,
    ),
    r(
        Reg::PresentPosition,
        "Present Position",
        36,
        2,
        R,
        M,
        512,
        0,
        1023,
        Unit::Position,
    ),
    r(
        Reg::PresentSpeed,
        "Present Speed",
        38,
        2,
        R,
        M,
        0,
        0,
        2047,
        Unit::SignedSpeed,
    ),
    r(
        Reg::PresentLoad,
        "Present Load",
        40,
        2,
        R,
        M,
        0,
        0,
        2047,
        Unit::SignedLoad,
    ),
    r(
        Reg::PresentVoltage,
        "Present Voltage",
        42,
        1,
        R,
        M,
        120,
        0,
        255,
        Unit::DeciVolt,
    ),
    r(
        Reg::PresentTemperature,
        "Present Temperature",
        43,
        1,
        R,
        M,
        32,
        0,
        255,
        Unit::Celsius,
    ),
    r(
        Reg::Registered,
        "Registered",
        44,
        1,
        R,
        M,
        0,
        0,
        1,
        Unit::Raw,
    ),
    r(Reg::Moving, "Moving", 46, 1, R, M, 0, 0, 1, Unit::Raw),
    r(Reg::Other("lock"), "Lock", 47, 1, RW, M, 0, 0, 1, Unit::Raw),
    r(
        Reg::Other("punch"),
        "Punch",
        48,
        2,
        RW,
        M,
        32,
        32,
        1023,
        Unit::Raw,
    ),
];

/// XL-320 (Protocol 2.0).
pub const XL320: &[Register] = &[
    r(
        Reg::ModelNumber,
        "Model Number",
        0,
        2,
        R,
        E,
        350,
        0,
        65535,
        Unit::Raw,
    ),
    r(
        Reg::Firmware,
        "Firmware Version",
        2,
        1,
        R,
        E,
        29,
        0,
        255,
        Unit::Raw,
    ),
    r(Reg::Id, "ID", 3, 1, RW, E, 1, 0, 252, Unit::Raw),
    r(Reg::BaudRate, "Baud Rate", 4, 1, RW, E, 3, 0, 3, Unit::Raw),
    r(
        Reg::ReturnDelay,
        "Return Delay Time",
        5,
        1,
        RW,
        E,
        250,
        0,
        254,
        Unit::TwoMicros,
    ),
    r(
        Reg::CwAngleLimit,
        "CW Angle Limit",
        6,
        2,
        RW,
        E,
        0,
        0,
        1023,
        Unit::Position,
    ),
    r(
        Reg::CcwAngleLimit,
        "CCW Angle Limit",
        8,
        2,
        RW,
        E,
        1023,
        0,
        1023,
        Unit::Position,
    ),
    r(
        Reg::Other("control mode"),
        "Control Mode",
        11,
        1,
        RW,
        E,
        2,
        1,
        2,
        Unit::Raw,
    ),
    r(
        Reg::Other("temperature limit"),
        "Temperature Limit",
        12,
        1,
        RW,
        E,
        65,
        0,
        150,
        Unit::Celsius,
    ),
    r(
        Reg::Other("min voltage limit"),
        "Min Voltage Limit",
        13,
        1,
        RW,
        E,
        60,
        50,
        250,
        Unit::DeciVolt,
    ),
    r(
        Reg::Other("max voltage limit"),
        "Max Voltage Limit",
        14,
        1,
        RW,
        E,
        90,
        50,
        250,
        Unit::DeciVolt,
    ),
    r(
        Reg::MaxTorque,
        "Max Torque",
        15,
        2,
        RW,
        E,
        1023,
        0,
        1023,
        Unit::TorqueFraction,
    ),
    r(
        Reg::StatusReturnLevel,
        "Status Return Level",
        17,
        1,
        RW,
        E,
        2,
        0,
        2,
        Unit::Raw,
    ),
    r(
        Reg::Other("shutdown"),
        "Shutdown",
        18,
        1,
        RW,
        E,
        3,
        0,
        7,
        Unit::Raw,
    ),
    r(
        Reg::TorqueEnable,
        "Torque Enable",
        24,
        1,
        RW,
        M,
        0,
        0,
        1,
        Unit::Raw,
    ),
    r(Reg::Led, "LED", 25, 1, RW, M, 0, 0, 7, Unit::Raw),
    r(
        Reg::Other("d gain"),
        "D Gain",
        27,
        1,
        RW,
        M,
        0,
        0,
        254,
        Unit::Raw,
    ),
    r(
        Reg::Other("i gain"),
        "I Gain",
        28,
        1,
        RW,
        M,
        0,
        0,
        254,
        Unit::Raw,
    ),
    r(
        Reg::Other("p gain"),
        "P Gain",
        29,
        1,
        RW,
        M,
        32,
        0,
        254,
        Unit::Raw,
    ),
    r(
        Reg::GoalPosition,
        "Goal Position",
        30,
        2,
        RW,
        M,
        512,
        0,
        1023,
        Unit::Position,
    ),
    r(
        Reg::MovingSpeed,
        "Moving Speed",
        32,
        2,
        RW,
        M,
        0,
        0,
        2047,
        Unit::Speed,
    ),
    r(
        Reg::TorqueLimit,
        "Torque Limit",
        35,
        2,
        RW,
        M,
        1023,
        0,
        1023,
        Unit::TorqueFraction,
    ),
    r(
        Reg::PresentPosition,
        "Present Position",
        37,
        2,
        R,
        M,
        512,
        0,
        1023,
        Unit::Position,
    ),
    r(
        Reg::PresentSpeed,
        "Present Speed",
        39,
        2,
        R,
        M,
        0,
        0,
        2047,
        Unit::SignedSpeed,
    ),
    r(
        Reg::PresentLoad,
        "Present Load",
        41,
        2,
        R,
        M,
        0,
        0,
        2047,
        Unit::SignedLoad,
    ),
    r(
        Reg::PresentVoltage,
        "Present Voltage",
        45,
        1,
        R,
        M,
        74,
        0,
        255,
        Unit::DeciVolt,
    ),
    r(
        Reg::PresentTemperature,
        "Present Temperature",
        46,
        1,
        R,
        M,
        32,
        0,
        255,
        Unit::Celsius,
    ),
    r(
        Reg::Registered,
        "Registered Instruction",
        47,
        1,
        R,
        M,
        0,
        0,
        1,
        Unit::Raw,
    ),
    r(Reg::Moving, "Moving", 49, 1, R, M, 0, 0, 1, Unit::Raw),
    r(
        Reg::HardwareError,
        "Hardware Error Status",
        50,
        1,
        R,
        M,
        0,
        0,
        255,
        Unit::Raw,
    ),
    r(
        Reg::Other("punch"),
        "Punch",
        51,
        2,
        RW,
        M,
        32,
        0,
        1023,
        Unit::Raw,
    ),
];

/// A model's control table.
#[derive(Debug, Clone, Copy)]
pub struct ControlTable {
    /// The model.
    pub model: ServoModel,
    /// Its registers, by address.
    pub registers: &'static [Register],
}

impl ControlTable {
    /// The table of a model.
    pub fn of(model: ServoModel) -> Self {
        let registers = match model {
            ServoModel::Mx28 => MX28,
            ServoModel::Ax12a => AX12A,
            ServoModel::Xl320 => XL320,
        };
        ControlTable { model, registers }
    }

    /// A named register. Every model has the registers the arm uses; `HardwareError` exists
    /// on the XL-320 only.
    pub fn get(&self, reg: Reg) -> Option<&'static Register> {
        self.registers.iter().find(|r| r.reg == reg)
    }

    /// The register starting at `address`.
    pub fn at(&self, address: u16) -> Option<&'static Register> {
        self.registers.iter().find(|r| r.address == address)
    }

    /// The register covering byte `address` (start or second byte).
    pub fn covering(&self, address: u16) -> Option<&'static Register> {
        self.registers
            .iter()
            .find(|r| address >= r.address && address < r.address + u16::from(r.size))
    }

    /// Size of the table in bytes (one past the last register).
    pub fn len(&self) -> usize {
        self.registers
            .iter()
            .map(|r| usize::from(r.address) + usize::from(r.size))
            .max()
            .unwrap_or(0)
    }

    /// Whether the table has no registers.
    pub fn is_empty(&self) -> bool {
        self.registers.is_empty()
    }

    /// The factory-default bytes of the whole table (undefined bytes are 0).
    pub fn defaults(&self) -> Vec<u8> {
        let mut bytes = vec![0u8; self.len()];
        for r in self.registers {
            let a = usize::from(r.address);
            bytes[a] = (r.default & 0xFF) as u8;
            if r.size == 2 {
                bytes[a + 1] = (r.default >> 8) as u8;
            }
        }
        bytes
    }

    /// Converts a raw value of `reg` to SI (radians, rad/s, fraction of max torque, volts,
    /// degrees Celsius, seconds), as the register's unit says.
    pub fn to_si(&self, register: &Register, raw: u16) -> f64 {
        let spec = self.model.spec();
        let signed = |raw: u16| {
            let mag = f64::from(raw & 0x3FF);
            if raw & 0x400 != 0 { -mag } else { mag }
        };
        match register.unit {
            Unit::Raw => f64::from(raw),
            Unit::Position => spec.tick_to_rad(raw),
            Unit::Speed => spec.speed_of_value(raw & 0x3FF),
            Unit::SignedSpeed => signed(raw) * rpm_to_rad_s(spec.speed_unit_rpm),
            Unit::SignedLoad => signed(raw) / 1023.0,
            Unit::TorqueFraction => f64::from(raw) / 1023.0,
            Unit::DeciVolt => f64::from(raw) / 10.0,
            Unit::Celsius => f64::from(raw),
            Unit::TwoMicros => f64::from(raw) * 2e-6,
        }
    }
}

/// Encodes a signed magnitude (speed or load) in the Dynamixel way: 0-1023 counter-clockwise,
/// bit 10 set for clockwise (negative).
pub fn encode_signed(value: f64, unit: f64) -> u16 {
    let mag = (value.abs() / unit).round().min(1023.0) as u16;
    if value < 0.0 && mag > 0 {
        mag | 0x400
    } else {
        mag
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arm_md_addresses_are_in_every_table() {
        let expect = |m, reg, addr| {
            let t = ControlTable::of(m);
            assert_eq!(t.get(reg).map(|r| r.address), Some(addr), "{m:?} {reg:?}");
        };
        for m in [ServoModel::Mx28, ServoModel::Ax12a] {
            expect(m, Reg::MaxTorque, 14);
            expect(m, Reg::StatusReturnLevel, 16);
            expect(m, Reg::TorqueLimit, 34);
            expect(m, Reg::PresentPosition, 36);
            expect(m, Reg::PresentVoltage, 42);
            expect(m, Reg::Moving, 46);
        }
        let x = ServoModel::Xl320;
        expect(x, Reg::MaxTorque, 15);
        expect(x, Reg::StatusReturnLevel, 17);
        expect(x, Reg::TorqueLimit, 35);
        expect(x, Reg::PresentPosition, 37);
        expect(x, Reg::PresentVoltage, 45);
        expect(x, Reg::Moving, 49);
        for m in ServoModel::ALL {
            let t = ControlTable::of(m);
            let d = t.defaults();
            let model = u16::from_le_bytes([d[0], d[1]]);
            assert_eq!(model, m.spec().model_number);
            expect(m, Reg::GoalPosition, 30);
            expect(m, Reg::MovingSpeed, 32);
            expect(m, Reg::TorqueEnable, 24);
        }
    }

    #[test]
    fn registers_do_not_overlap() {
        for m in ServoModel::ALL {
            let t = ControlTable::of(m);
            for a in t.registers {
                for b in t.registers {
                    if a.address < b.address {
                        assert!(
                            a.address + u16::from(a.size) <= b.address,
                            "{m:?}: {} overlaps {}",
                            a.label,
                            b.label
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn conversions_to_si() {
        let t = ControlTable::of(ServoModel::Ax12a);
        let load = t.get(Reg::PresentLoad).unwrap();
        assert!((t.to_si(load, 0x400 | 512) + 512.0 / 1023.0).abs() < 1e-12);
        let v = t.get(Reg::PresentVoltage).unwrap();
        assert!((t.to_si(v, 121) - 12.1).abs() < 1e-12);
        let sp = t.get(Reg::PresentSpeed).unwrap();
        let unit = rpm_to_rad_s(0.111);
        assert!((t.to_si(sp, 100) - 100.0 * unit).abs() < 1e-12);
        assert_eq!(encode_signed(-100.0 * unit, unit), 0x400 | 100);
        assert_eq!(encode_signed(0.0, unit), 0);
        let pos = t.get(Reg::GoalPosition).unwrap();
        assert!((t.to_si(pos, 512)).abs() < 1e-12);
    }
}
