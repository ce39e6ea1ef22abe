"""The bench servos' loads through the official ROBOTIS Python SDK.

Run against `armlab --servos bench sim-bus --link PORT`. Leans the arm out on the shoulder
(MX-28, ID 2) with the elbow (AX-12A, ID 3) level, and reads what a real arm shows: a present
load (address 40) that carries the arm's weight, in the direction that holds it up, and a
shoulder that holds a little off its goal. Exits 1 on the first failure.
"""

import sys
import time

from dynamixel_sdk import COMM_RX_TIMEOUT, COMM_SUCCESS, PacketHandler, PortHandler

PORT = sys.argv[1]


def fail(msg):
    print("FAIL:", msg)
    sys.exit(1)


def check(result, error, what, ph):
    if result != COMM_SUCCESS:
        fail(f"{what}: {ph.getTxRxResult(result)}")
    if error != 0:
        fail(f"{what}: servo error {ph.getRxPacketError(error)}")


# A status that never came (a busy machine can hold the simulator's answer past the SDK's
# 34 ms wait, or split a packet on the pseudo-terminal) is asked for again, as a script on a
# real bench would; this test is about the loads, the line's timing has tests of its own.
TRIES = 3
retries = 0


def txrx(call, *args):
    global retries
    for attempt in range(TRIES):
        out = call(port, *args)
        result = out[-2]
        if result != COMM_RX_TIMEOUT or attempt == TRIES - 1:
            return out
        retries += 1
        time.sleep(0.05)
    return out


port = PortHandler(PORT)
if not port.openPort() or not port.setBaudRate(1_000_000):
    fail(f"cannot open {PORT}")
p1 = PacketHandler(1.0)


def load_of(dxl_id):
    value, result, error = txrx(p1.read2ByteTxRx, dxl_id, 40)
    check(result, error, f"read present load of ID {dxl_id}", p1)
    magnitude = value & 0x3FF
    return -magnitude if value & 0x400 else magnitude


# Upright: gravity is on the axes, the shoulder carries next to nothing.
for dxl_id in (1, 2, 3, 4):
    result, error = txrx(p1.write1ByteTxRx, dxl_id, 24, 1)
    check(result, error, f"torque on ID {dxl_id}", p1)
time.sleep(0.5)
upright = load_of(2)

# Shoulder leaned 60 degrees (683 ticks of 0.088 deg), elbow 30 more (102 ticks of 0.29 deg).
goals = {2: 2048 + 683, 3: 512 + 102}
for dxl_id, g in goals.items():
    result, error = txrx(p1.write2ByteTxRx, dxl_id, 30, g)
    check(result, error, f"goal of ID {dxl_id}", p1)
time.sleep(2.0)
leaning = load_of(2)
pos, result, error = txrx(p1.read2ByteTxRx, 2, 36)
check(result, error, "read present position of ID 2", p1)
print(f"ok: shoulder load {upright} upright, {leaning} leaning out (0.1 % units); "
      f"at {pos}, goal {goals[2]}; {retries} status(es) asked for again")
if abs(leaning) < 40 or abs(leaning) <= abs(upright) + 30:
    fail(f"the shoulder reaching out reads a load of {leaning} (upright {upright})")
# Leaning to larger angles, gravity pulls the same way: the motor pushes back, towards the
# smaller angles (a negative, clockwise load).
if leaning > 0:
    fail(f"the shoulder's load {leaning} pushes the way gravity pulls")
# And it hangs past its goal, the way gravity pulls, by its sag (more than an encoder's tick).
if pos <= goals[2] + 1:
    fail(f"the loaded shoulder sits at {pos}, not past its goal {goals[2]} by its sag")
port.closePort()
print("all checks passed")
