//! The MotoROS simple_message subset (docs/PROTOCOL.md): framing, the five message types
//! a Motoman controller and a ROS-Industrial client exchange, commands, results and subcodes.
//!
//! A frame is `int32 length` (header + body bytes) then the header `msg_type, comm_type,
//! reply_code` and the body; every field is a little-endian `int32` or `float32`. Bodies carry
//! ten joint slots. [`FrameReader`] reassembles frames from reads that split or join them and
//! refuses a length it cannot trust, so a server can close a stream it cannot resynchronise.

/// Joint slots in every body.
pub const SLOTS: usize = 10;
/// Header bytes (msg_type, comm_type, reply_code).
pub const HEADER_BYTES: usize = 12;
/// The largest frame the controller accepts (`length`); MOTO_MOTION_REPLY (72) and
/// JOINT_TRAJ_PT_FULL (148) are the largest known, so anything past this is not simple_message.
pub const MAX_FRAME: usize = 1024;

/// Message type ids.
pub mod msg {
    /// PING (client → controller, motion port): a header without a body, answered by the same
    /// header as a SERVICE_REPLY.
    pub const PING: i32 = 1;
    /// ROBOT_STATUS (controller → client, state port).
    pub const ROBOT_STATUS: i32 = 13;
    /// JOINT_TRAJ_PT_FULL (client → controller, motion port).
    pub const JOINT_TRAJ_PT_FULL: i32 = 14;
    /// JOINT_FEEDBACK (controller → client, state port).
    pub const JOINT_FEEDBACK: i32 = 15;
    /// MOTO_MOTION_CTRL (client → controller, motion port).
    pub const MOTO_MOTION_CTRL: i32 = 2001;
    /// MOTO_MOTION_REPLY (controller → client, motion port).
    pub const MOTO_MOTION_REPLY: i32 = 2002;
}

/// comm_type values.
pub mod comm {
    /// Invalid.
    pub const INVALID: i32 = 0;
    /// A topic (no reply expected).
    pub const TOPIC: i32 = 1;
    /// A service request.
    pub const SERVICE_REQUEST: i32 = 2;
    /// A service reply.
    pub const SERVICE_REPLY: i32 = 3;
}

/// reply_code values of the header.
pub mod reply {
    /// Invalid / unused.
    pub const INVALID: i32 = 0;
    /// Success.
    pub const SUCCESS: i32 = 1;
    /// Failure.
    pub const FAILURE: i32 = 2;
}

/// MOTO_MOTION_CTRL commands.
pub mod command {
    /// Is the controller ready for motion?
    pub const CHECK_MOTION_READY: i32 = 200101;
    /// How many increments are queued?
    pub const CHECK_QUEUE_CNT: i32 = 200102;
    /// Stop and clear the queue.
    pub const STOP_MOTION: i32 = 200111;
    /// Servo power on.
    pub const START_SERVOS: i32 = 200112;
    /// Servo power off.
    pub const STOP_SERVOS: i32 = 200113;
    /// Clear the alarm.
    pub const RESET_ALARM: i32 = 200114;
    /// Enter trajectory mode.
    pub const START_TRAJ_MODE: i32 = 200121;
    /// Leave trajectory mode.
    pub const STOP_TRAJ_MODE: i32 = 200122;
    /// Leave trajectory mode, reply, close.
    pub const DISCONNECT: i32 = 200130;
}

/// MOTO_MOTION_REPLY results.
pub mod result {
    /// Success.
    pub const SUCCESS: i32 = 0;
    /// True (the answer to CHECK_MOTION_READY and CHECK_QUEUE_CNT; the same code as SUCCESS).
    pub const TRUE: i32 = 0;
    /// Busy: resend later.
    pub const BUSY: i32 = 1;
    /// Failure.
    pub const FAILURE: i32 = 2;
    /// False (the same code as FAILURE).
    pub const FALSE: i32 = 2;
    /// Invalid request (subcode says why).
    pub const INVALID: i32 = 3;
    /// Alarm.
    pub const ALARM: i32 = 4;
    /// Not ready (subcode says why).
    pub const NOT_READY: i32 = 5;
    /// MotoPlus failure.
    pub const MP_FAILURE: i32 = 6;
}

/// Subcodes of INVALID and NOT_READY.
pub mod subcode {
    /// No subcode.
    pub const NONE: i32 = 0;
    /// INVALID: unspecified.
    pub const INVALID_UNSPECIFIED: i32 = 3000;
    /// INVALID: message size.
    pub const MSGSIZE: i32 = 3001;
    /// INVALID: message header.
    pub const MSGHEADER: i32 = 3002;
    /// INVALID: message type.
    pub const MSGTYPE: i32 = 3003;
    /// INVALID: group number.
    pub const GROUPNO: i32 = 3004;
    /// INVALID: sequence.
    pub const SEQUENCE: i32 = 3005;
    /// INVALID: command.
    pub const COMMAND: i32 = 3006;
    /// INVALID: data.
    pub const DATA: i32 = 3010;
    /// INVALID: start position.
    pub const DATA_START_POS: i32 = 3011;
    /// INVALID: position.
    pub const DATA_POSITION: i32 = 3012;
    /// INVALID: speed.
    pub const DATA_SPEED: i32 = 3013;
    /// INVALID: acceleration.
    pub const DATA_ACCEL: i32 = 3014;
    /// INVALID: insufficient data.
    pub const DATA_INSUFFICIENT: i32 = 3015;
    /// INVALID: time.
    pub const DATA_TIME: i32 = 3016;
    /// INVALID: tool number.
    pub const DATA_TOOLNO: i32 = 3017;
    /// NOT_READY: unspecified.
    pub const NOT_READY_UNSPECIFIED: i32 = 5000;
    /// NOT_READY: alarm.
    pub const NOT_READY_ALARM: i32 = 5001;
    /// NOT_READY: error.
    pub const NOT_READY_ERROR: i32 = 5002;
    /// NOT_READY: e-stop.
    pub const NOT_READY_ESTOP: i32 = 5003;
    /// NOT_READY: not in PLAY mode.
    pub const NOT_READY_NOT_PLAY: i32 = 5004;
    /// NOT_READY: not in REMOTE mode.
    pub const NOT_READY_NOT_REMOTE: i32 = 5005;
    /// NOT_READY: servo off.
    pub const NOT_READY_SERVO_OFF: i32 = 5006;
    /// NOT_READY: hold.
    pub const NOT_READY_HOLD: i32 = 5007;
    /// NOT_READY: trajectory mode not started.
    pub const NOT_READY_NOT_STARTED: i32 = 5008;
    /// NOT_READY: waiting for ROS.
    pub const NOT_READY_WAITING_ROS: i32 = 5009;
}

/// validFields bits of a trajectory point or feedback.
pub mod valid {
    /// Time.
    pub const TIME: i32 = 1;
    /// Position.
    pub const POSITION: i32 = 2;
    /// Velocity.
    pub const VELOCITY: i32 = 4;
    /// Acceleration.
    pub const ACCELERATION: i32 = 8;
}

/// A frame's header.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Header {
    /// Message type id.
    pub msg_type: i32,
    /// comm_type.
    pub comm_type: i32,
    /// reply_code.
    pub reply_code: i32,
}

/// ROBOT_STATUS (13): each field −1 unknown, 1 true, 0 false; `mode` 1 TEACH, 2 PLAY;
/// `error_code` the alarm number.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct RobotStatus {
    /// Servo power on.
    pub drives_powered: i32,
    /// Emergency stop.
    pub e_stopped: i32,
    /// Alarm number (0: none).
    pub error_code: i32,
    /// An alarm or error is active.
    pub in_error: i32,
    /// The arm is moving (or has queued motion).
    pub in_motion: i32,
    /// 1 TEACH, 2 PLAY.
    pub mode: i32,
    /// A trajectory would be accepted now.
    pub motion_possible: i32,
}

/// JOINT_TRAJ_PT_FULL (14): a trajectory point (radians, rad/s, seconds from the start).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct TrajPoint {
    /// Control group (0 for a single arm).
    pub group: i32,
    /// Point number in the trajectory, from 0.
    pub sequence: i32,
    /// [`valid`] bits.
    pub valid_fields: i32,
    /// Time from the trajectory's start, seconds.
    pub time: f32,
    /// Joint positions, radians.
    pub pos: [f32; SLOTS],
    /// Joint velocities, rad/s.
    pub vel: [f32; SLOTS],
    /// Joint accelerations, rad/s².
    pub acc: [f32; SLOTS],
}

/// JOINT_FEEDBACK (15).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct JointFeedback {
    /// Control group.
    pub group: i32,
    /// [`valid`] bits.
    pub valid_fields: i32,
    /// Time (0: not used by MotoROS).
    pub time: f32,
    /// Feedback positions, radians.
    pub pos: [f32; SLOTS],
    /// Feedback velocities, rad/s.
    pub vel: [f32; SLOTS],
    /// Accelerations (unused).
    pub acc: [f32; SLOTS],
}

/// MOTO_MOTION_CTRL (2001).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotionCtrl {
    /// Control group.
    pub group: i32,
    /// Request number, echoed.
    pub sequence: i32,
    /// One of [`command`].
    pub command: i32,
    /// Unused payload.
    pub data: [f32; SLOTS],
}

/// MOTO_MOTION_REPLY (2002).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MotionReply {
    /// Control group (−1 for an unknown message).
    pub group: i32,
    /// The request's sequence.
    pub sequence: i32,
    /// The request's command (14 for a trajectory point, the type of an unknown message).
    pub command: i32,
    /// One of [`result`].
    pub result: i32,
    /// One of [`subcode`] (or the queue count for CHECK_QUEUE_CNT).
    pub subcode: i32,
    /// Unused payload.
    pub data: [f32; SLOTS],
}

/// A decoded message.
#[derive(Debug, Clone, PartialEq)]
pub enum Message {
    /// 13.
    RobotStatus(RobotStatus),
    /// 14.
    TrajPoint(TrajPoint),
    /// 15.
    Feedback(JointFeedback),
    /// 2001.
    MotionCtrl(MotionCtrl),
    /// 2002.
    MotionReply(MotionReply),
}

/// Why a frame's body did not decode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DecodeError {
    /// The type is not one of the five.
    UnknownType(i32),
    /// The body has the wrong size for its type.
    Size {
        /// The type.
        msg_type: i32,
        /// Bytes received.
        got: usize,
        /// Bytes expected.
        want: usize,
    },
}

/// Body size of each known type.
pub fn body_size(msg_type: i32) -> Option<usize> {
    match msg_type {
        msg::ROBOT_STATUS => Some(28),
        msg::JOINT_TRAJ_PT_FULL => Some(136),
        msg::JOINT_FEEDBACK => Some(132),
        msg::MOTO_MOTION_CTRL => Some(52),
        msg::MOTO_MOTION_REPLY => Some(60),
        _ => None,
    }
}

struct Writer(Vec<u8>);

impl Writer {
    fn i(&mut self, v: i32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn f(&mut self, v: f32) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
    fn fs(&mut self, v: &[f32; SLOTS]) -> &mut Self {
        for x in v {
            self.f(*x);
        }
        self
    }
}

struct Reader<'a>(&'a [u8]);

impl Reader<'_> {
    fn word(&mut self) -> [u8; 4] {
        let mut w = [0u8; 4];
        w.copy_from_slice(&self.0[..4]);
        self.0 = &self.0[4..];
        w
    }
    fn i(&mut self) -> i32 {
        i32::from_le_bytes(self.word())
    }
    fn f(&mut self) -> f32 {
        f32::from_le_bytes(self.word())
    }
    fn fs(&mut self) -> [f32; SLOTS] {
        std::array::from_fn(|_| self.f())
    }
}

impl Message {
    /// The type id.
    pub fn msg_type(&self) -> i32 {
        match self {
            Self::RobotStatus(_) => msg::ROBOT_STATUS,
            Self::TrajPoint(_) => msg::JOINT_TRAJ_PT_FULL,
            Self::Feedback(_) => msg::JOINT_FEEDBACK,
            Self::MotionCtrl(_) => msg::MOTO_MOTION_CTRL,
            Self::MotionReply(_) => msg::MOTO_MOTION_REPLY,
        }
    }

    /// The comm_type a sender uses for this message (topics for state, requests for the
    /// client's motion messages, replies for the controller's).
    pub fn default_comm(&self) -> i32 {
        match self {
            Self::RobotStatus(_) | Self::Feedback(_) => comm::TOPIC,
            Self::TrajPoint(_) | Self::MotionCtrl(_) => comm::SERVICE_REQUEST,
            Self::MotionReply(_) => comm::SERVICE_REPLY,
        }
    }

    /// The whole frame (length, header, body) with the default comm_type; replies carry
    /// reply_code SUCCESS, everything else INVALID (unused).
    pub fn encode(&self) -> Vec<u8> {
        let comm = self.default_comm();
        let code = if comm == comm::SERVICE_REPLY { reply::SUCCESS } else { reply::INVALID };
        self.encode_with(comm, code)
    }

    /// The whole frame with an explicit comm_type and reply_code.
    pub fn encode_with(&self, comm_type: i32, reply_code: i32) -> Vec<u8> {
        let mut w = Writer(Vec::with_capacity(160));
        let body = body_size(self.msg_type()).unwrap_or(0);
        w.i((HEADER_BYTES + body) as i32).i(self.msg_type()).i(comm_type).i(reply_code);
        match self {
            Self::RobotStatus(s) => {
                w.i(s.drives_powered).i(s.e_stopped).i(s.error_code).i(s.in_error).i(s.in_motion).i(s.mode).i(s.motion_possible);
            }
            Self::TrajPoint(p) => {
                w.i(p.group).i(p.sequence).i(p.valid_fields).f(p.time).fs(&p.pos).fs(&p.vel).fs(&p.acc);
            }
            Self::Feedback(p) => {
                w.i(p.group).i(p.valid_fields).f(p.time).fs(&p.pos).fs(&p.vel).fs(&p.acc);
            }
            Self::MotionCtrl(c) => {
                w.i(c.group).i(c.sequence).i(c.command).fs(&c.data);
            }
            Self::MotionReply(r) => {
                w.i(r.group).i(r.sequence).i(r.command).i(r.result).i(r.subcode).fs(&r.data);
            }
        }
        w.0
    }

    /// Decodes a body of type `msg_type`.
    pub fn decode(msg_type: i32, body: &[u8]) -> Result<Self, DecodeError> {
        let want = body_size(msg_type).ok_or(DecodeError::UnknownType(msg_type))?;
        if body.len() != want {
            return Err(DecodeError::Size { msg_type, got: body.len(), want });
        }
        let mut r = Reader(body);
        Ok(match msg_type {
            msg::ROBOT_STATUS => Self::RobotStatus(RobotStatus {
                drives_powered: r.i(),
                e_stopped: r.i(),
                error_code: r.i(),
                in_error: r.i(),
                in_motion: r.i(),
                mode: r.i(),
                motion_possible: r.i(),
            }),
            msg::JOINT_TRAJ_PT_FULL => {
                Self::TrajPoint(TrajPoint { group: r.i(), sequence: r.i(), valid_fields: r.i(), time: r.f(), pos: r.fs(), vel: r.fs(), acc: r.fs() })
            }
            msg::JOINT_FEEDBACK => Self::Feedback(JointFeedback { group: r.i(), valid_fields: r.i(), time: r.f(), pos: r.fs(), vel: r.fs(), acc: r.fs() }),
            msg::MOTO_MOTION_CTRL => Self::MotionCtrl(MotionCtrl { group: r.i(), sequence: r.i(), command: r.i(), data: r.fs() }),
            _ => Self::MotionReply(MotionReply { group: r.i(), sequence: r.i(), command: r.i(), result: r.i(), subcode: r.i(), data: r.fs() }),
        })
    }
}

/// MotoROS's answer to a PING (`Ros_MotionServer_SimpleMsgProcess`): a header-only frame,
/// SERVICE_REPLY, reply code SUCCESS.
pub fn ping_reply() -> Vec<u8> {
    let mut w = Writer(Vec::with_capacity(4 + HEADER_BYTES));
    w.i(HEADER_BYTES as i32).i(msg::PING).i(comm::SERVICE_REPLY).i(reply::SUCCESS);
    w.0
}

/// A raw frame: its header and body bytes.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Frame {
    /// Header.
    pub header: Header,
    /// Body bytes.
    pub body: Vec<u8>,
}

/// A `length` field the reader cannot trust: the stream cannot be resynchronised.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BadLength(pub i32);

impl std::fmt::Display for BadLength {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "frame length {} outside [{HEADER_BYTES}, {MAX_FRAME}]", self.0)
    }
}

/// Reassembles frames from a byte stream.
#[derive(Debug, Default)]
pub struct FrameReader {
    buf: Vec<u8>,
}

impl FrameReader {
    /// An empty reader.
    pub fn new() -> Self {
        Self::default()
    }

    /// Appends bytes read from the stream.
    pub fn push(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    /// Bytes held that do not yet form a frame.
    pub fn pending(&self) -> usize {
        self.buf.len()
    }

    /// The next complete frame, `Ok(None)` when more bytes are needed, or the bad length.
    pub fn next_frame(&mut self) -> Result<Option<Frame>, BadLength> {
        if self.buf.len() < 4 {
            return Ok(None);
        }
        let len = i32::from_le_bytes([self.buf[0], self.buf[1], self.buf[2], self.buf[3]]);
        if len < HEADER_BYTES as i32 || len as usize > MAX_FRAME {
            return Err(BadLength(len));
        }
        let total = 4 + len as usize;
        if self.buf.len() < total {
            return Ok(None);
        }
        let word = |k: usize| i32::from_le_bytes([self.buf[4 + 4 * k], self.buf[5 + 4 * k], self.buf[6 + 4 * k], self.buf[7 + 4 * k]]);
        let header = Header { msg_type: word(0), comm_type: word(1), reply_code: word(2) };
        let body = self.buf[4 + HEADER_BYTES..total].to_vec();
        self.buf.drain(..total);
        Ok(Some(Frame { header, body }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lengths_match_the_reference_table() {
        let m = [
            (Message::RobotStatus(RobotStatus::default()), 40),
            (Message::TrajPoint(TrajPoint::default()), 148),
            (Message::Feedback(JointFeedback::default()), 144),
            (Message::MotionCtrl(MotionCtrl::default()), 64),
            (Message::MotionReply(MotionReply::default()), 72),
        ];
        for (msg, len) in m {
            let f = msg.encode();
            assert_eq!(f.len(), 4 + len, "{msg:?}");
            assert_eq!(i32::from_le_bytes([f[0], f[1], f[2], f[3]]) as usize, len);
        }
    }

    #[test]
    fn frames_round_trip_through_split_and_joined_reads() {
        let mut p = TrajPoint { group: 0, sequence: 3, valid_fields: 7, time: 1.25, ..Default::default() };
        p.pos[2] = -0.5;
        p.vel[5] = 0.25;
        let c = MotionCtrl { group: 0, sequence: 9, command: command::START_TRAJ_MODE, data: [0.0; SLOTS] };
        let mut bytes = Message::TrajPoint(p).encode();
        bytes.extend(Message::MotionCtrl(c).encode());
        let mut r = FrameReader::new();
        let mut got = Vec::new();
        for chunk in bytes.chunks(7) {
            r.push(chunk);
            while let Some(f) = r.next_frame().unwrap() {
                got.push(Message::decode(f.header.msg_type, &f.body).unwrap());
            }
        }
        assert_eq!(got, [Message::TrajPoint(p), Message::MotionCtrl(c)]);
        assert_eq!(r.pending(), 0);
        r.push(&(-4i32).to_le_bytes());
        assert_eq!(r.next_frame(), Err(BadLength(-4)));
        assert_eq!(Message::decode(77, &[]), Err(DecodeError::UnknownType(77)));
        assert_eq!(Message::decode(msg::MOTO_MOTION_CTRL, &[0; 48]), Err(DecodeError::Size { msg_type: 2001, got: 48, want: 52 }));
    }
}
