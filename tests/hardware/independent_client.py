#!/usr/bin/env python3
"""An independent MotoROS simple_message client, written only from the protocol's description
(docs/PROTOCOL.md: framing, message layouts, commands, result codes and the ROS-I client
sequence, themselves read off MotoROS's MotionServer.c), sharing no code with reachgrasp. It drives a controller through a
trajectory and through bad frames and prints each reply next to what the document says.

    reachgrasp controller serve --speedup 10 &
    python3 tests/hardware/independent_client.py [HOST] [MOTION_PORT] [STATE_PORT]

Exit status 0 when every reply is the documented one. Not part of the test suite (the suite
runs without Python); run by hand when the server changes.
"""
import math
import socket
import struct
import sys
import time

HOST = sys.argv[1] if len(sys.argv) > 1 else "127.0.0.1"
MOTION = int(sys.argv[2]) if len(sys.argv) > 2 else 50240
STATE = int(sys.argv[3]) if len(sys.argv) > 3 else 50241

# Types, comm types, commands, results, subcodes (PROTOCOL.md "Messages").
ROBOT_STATUS, TRAJ_PT_FULL, FEEDBACK, MOTION_CTRL, MOTION_REPLY = 13, 14, 15, 2001, 2002
TOPIC, REQUEST, REPLY = 1, 2, 3
CHECK_MOTION_READY, CHECK_QUEUE_CNT, STOP_MOTION = 200101, 200102, 200111
START_TRAJ_MODE, STOP_TRAJ_MODE, DISCONNECT = 200121, 200122, 200130
SUCCESS, BUSY, FAILURE, INVALID, NOT_READY = 0, 1, 2, 3, 5

failures = []


def check(what, got, want):
    ok = got == want
    print(f"{'ok  ' if ok else 'FAIL'} {what}: got {got}, documented {want}")
    if not ok:
        failures.append(what)


def frame(msg_type, comm, body, reply_code=0):
    return struct.pack("<iiii", 12 + len(body), msg_type, comm, reply_code) + body


def ctrl(seq, cmd, group=0):
    return frame(MOTION_CTRL, REQUEST, struct.pack("<iii", group, seq, cmd) + b"\0" * 40)


def point(seq, t, pos, vel=None, valid=7, group=0):
    vel = vel or [0.0] * 6
    pos = list(pos) + [0.0] * (10 - len(pos))
    vel = list(vel) + [0.0] * (10 - len(vel))
    return frame(TRAJ_PT_FULL, REQUEST, struct.pack("<iiif", group, seq, valid, t) + struct.pack("<10f", *pos) + struct.pack("<10f", *vel) + b"\0" * 40)


def recv_exact(s, n):
    b = b""
    while len(b) < n:
        c = s.recv(n - len(b))
        if not c:
            return None
        b += c
    return b


def read_frame(s):
    head = recv_exact(s, 4)
    if head is None:
        return None
    (length,) = struct.unpack("<i", head)
    rest = recv_exact(s, length)
    if rest is None:
        return None
    msg_type, comm, code = struct.unpack("<iii", rest[:12])
    return msg_type, comm, code, rest[12:]


def reply(s):
    f = read_frame(s)
    if f is None:
        return None
    msg_type, comm, code, body = f
    assert (msg_type, comm, code) == (MOTION_REPLY, REPLY, 1), f
    assert len(body) == 60, len(body)
    return struct.unpack("<iiiii", body[:20])  # group, sequence, command, result, subcode


def state_pair(st):
    """The next JOINT_FEEDBACK and the ROBOT_STATUS after it."""
    fb = None
    while True:
        msg_type, _, _, body = read_frame(st)
        if msg_type == FEEDBACK:
            assert len(body) == 132
            fb = struct.unpack("<iif10f", body[:52])
        elif msg_type == ROBOT_STATUS and fb is not None:
            assert len(body) == 28
            return fb, struct.unpack("<7i", body)


def connect(port):
    s = socket.create_connection((HOST, port), timeout=10)
    s.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)
    return s


st = connect(STATE)
m = connect(MOTION)
fb, status = state_pair(st)
check("ROBOT_STATUS mode PLAY, no alarm", (status[5], status[2]), (2, 0))
start = list(fb[3:9])
r = reply(m.sendall(ctrl(1, CHECK_MOTION_READY, group=-1)) or m)
check("CHECK_MOTION_READY (group -1) echoes group, sequence, command; FALSE / servo off", tuple(r[:5]), (-1, 1, CHECK_MOTION_READY, FAILURE, 5006))
r = reply(m.sendall(ctrl(2, START_TRAJ_MODE, group=-1)) or m)
check("START_TRAJ_MODE (group -1)", r[3], SUCCESS)
r = reply(m.sendall(ctrl(3, CHECK_MOTION_READY, group=-1)) or m)
check("then CHECK_MOTION_READY -> TRUE", r[3], SUCCESS)

# Bad requests first (the robot at rest).
m.sendall(frame(77, REQUEST, b"\0" * 8))
check("unknown type -> INVALID/3003, group/seq -1, command = type", reply(m), (-1, -1, 77, INVALID, 3003))
m.sendall(frame(MOTION_CTRL, REQUEST, b"\0" * 44))
check("MOTION_CTRL with a 44-byte body -> INVALID/3001", reply(m)[3:], (INVALID, 3001))
m.sendall(point(0, 0.0, start, group=3))
check("bad group -> INVALID/3004", reply(m)[3:], (INVALID, 3004))
m.sendall(point(0, 0.0, start, valid=3))
check("no velocity field -> INVALID/3015", reply(m)[3:], (INVALID, 3015))
m.sendall(point(0, 14400.0, start))
check("time 14400 s -> INVALID/3016", reply(m)[3:], (INVALID, 3016))
off = start[:]
off[0] += math.radians(1.0)  # ~1435 pulses on S
m.sendall(point(0, 0.0, off))
check("point 0 away from the current position -> INVALID/3011", reply(m)[3:], (INVALID, 3011))
m.sendall(point(0, 0.0, start))
check("point 0 at the current position", reply(m)[1:4], (0, TRAJ_PT_FULL, SUCCESS))
goal = start[:]
goal[0] += math.radians(20.0)
goal[4] += math.radians(-15.0)
m.sendall(point(1, 1.0, goal, vel=[math.radians(200.0)] + [0.0] * 5))
check("200 deg/s on S -> INVALID/3013", reply(m)[3:], (INVALID, 3013))
nan = goal[:]
nan[2] = float("nan")
m.sendall(point(1, 1.0, nan))
check("NaN position -> INVALID (controller stays up)", reply(m)[3], INVALID)
m.sendall(point(-1, 1.0, goal))
check("negative sequence -> INVALID/3005", reply(m)[3:], (INVALID, 3005))
m2 = connect(MOTION)
m2.settimeout(2)
try:
    m2.sendall(ctrl(9, CHECK_MOTION_READY))
    second = reply(m2)
except OSError:
    second = None
check("a second motion connection is closed", second, None)

# The trajectory: 1..N with increasing time, resending on BUSY.
pts = [(1, 2.0, goal), (2, 3.5, start), (3, 5.0, goal)]
busy = 0
for seq, t, q in pts:
    while True:
        r = reply(m.sendall(point(seq, t, q)) or m)
        if r[3] != BUSY:
            break
        busy += 1
        time.sleep(0.005)
    check(f"point {seq}", r[1:4], (seq, TRAJ_PT_FULL, SUCCESS))
m.sendall(point(4, 4.0, start))
r = reply(m)
check("time running backwards is refused", r[3] in (INVALID, BUSY), True)
r = reply(m.sendall(ctrl(5, CHECK_QUEUE_CNT)) or m)
check("CHECK_QUEUE_CNT -> TRUE with the count in subcode (<= 200)", (r[3], 0 <= r[4] <= 200), (SUCCESS, True))
seen_motion = False
deadline = time.time() + 60
while time.time() < deadline:
    fb, status = state_pair(st)
    seen_motion |= status[4] == 1
    if seen_motion and status[4] == 0:
        break
final = list(fb[3:9])
check("in_motion went 1 then 0", seen_motion and status[4] == 0, True)
check("arm ends at the last point (within 0.01 deg)", max(abs(math.degrees(a - b)) for a, b in zip(final, goal)) < 0.01, True)
r = reply(m.sendall(ctrl(6, STOP_TRAJ_MODE)) or m)
check("STOP_TRAJ_MODE", r[3], SUCCESS)
r = reply(m.sendall(ctrl(7, DISCONNECT)) or m)
check("DISCONNECT replies", (r[1], r[2], r[3]), (7, DISCONNECT, SUCCESS))
check("then closes", m.recv(1), b"")

# A length that cannot be trusted: the connection closes, the next client is served.
time.sleep(0.1)
m = connect(MOTION)
m.sendall(struct.pack("<i", -8))
check("negative length closes the connection", m.recv(1), b"")
time.sleep(0.1)
m = connect(MOTION)
r = reply(m.sendall(ctrl(8, CHECK_QUEUE_CNT)) or m)
check("served after the bad frame", r[3], SUCCESS)
print(f"{len(failures)} failures; {busy} BUSY replies answered by resending")
sys.exit(1 if failures else 0)
