//! A MotoROS client, usable against any controller that speaks the simple_message subset
//! (a real Motoman through MotoROS, or [`super::server`]): connect both ports, check
//! readiness, start trajectory mode, stream a time-parameterised path (resending on BUSY),
//! watch the state stream until the motion ends, stop. The sequence is ROS-Industrial's
//! `joint_trajectory_streamer` (docs/PROTOCOL.md).
//!
//! Waiting goes through a [`Clock`]: [`WallClock`] sleeps; [`StepClock`] advances a stepped
//! simulated controller instead, so a study's executions are fast and reproducible.

use std::io::{Read, Write};
use std::net::{SocketAddr, TcpStream};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError};
use std::sync::Arc;
use std::time::Duration;

use super::protocol::{command, result, valid, FrameReader, JointFeedback, Message, MotionCtrl, MotionReply, RobotStatus, TrajPoint, SLOTS};
use super::server::Server;

/// How a client waits.
pub trait Clock {
    /// Lets `seconds` pass (before resending a point the controller was busy with).
    fn sleep(&self, seconds: f64);
    /// Called before each state message is awaited (a stepped controller advances to it).
    fn await_feedback(&self) {}
}

/// Real time.
#[derive(Debug, Clone, Copy, Default)]
pub struct WallClock;

impl Clock for WallClock {
    fn sleep(&self, seconds: f64) {
        std::thread::sleep(Duration::from_secs_f64(seconds.max(0.0)));
    }
}

/// The simulated time of a stepped [`Server`] in this process.
#[derive(Clone)]
pub struct StepClock(pub Arc<Server>);

impl Clock for StepClock {
    fn sleep(&self, seconds: f64) {
        self.0.advance(seconds);
    }
    fn await_feedback(&self) {
        self.0.advance_to_feedback();
    }
}

/// What went wrong talking to a controller.
#[derive(Debug, thiserror::Error)]
pub enum ClientError {
    /// A socket failed.
    #[error("connection: {0}")]
    Io(#[from] std::io::Error),
    /// The controller sent something outside the protocol.
    #[error("protocol: {0}")]
    Protocol(String),
    /// Nothing arrived in time.
    #[error("timed out waiting for {0}")]
    Timeout(&'static str),
}

/// How trajectory points get their times and velocities.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Profile {
    /// A cubic from rest to rest between vertices: the arm follows each planned straight
    /// segment exactly (as point-to-point moves through MOTOCOM did) and stops at each vertex.
    StopAtVertices,
    /// Through vertices at the slower of the two neighbouring segments' speeds where both
    /// move an axis the same way (zero where it turns): smoother and faster, with small
    /// deviations from the straight segments near vertices.
    Blended,
}

/// Turns a joint path (degrees) into trajectory points: each segment lasts long enough that
/// no axis exceeds `speed_scale` × its maximum speed (a cubic's peak is 1.5 × its mean
/// speed), positions and velocities in radians, times from 0.
pub fn time_parameterize(path_deg: &[Vec<f64>], max_speed_deg_s: &[f64], speed_scale: f64, profile: Profile, min_segment_s: f64) -> Vec<TrajPoint> {
    let n = path_deg.iter().map(Vec::len).min().unwrap_or(0).min(max_speed_deg_s.len()).min(SLOTS);
    let durations: Vec<f64> = path_deg
        .windows(2)
        .map(|w| {
            let t = (0..n).map(|j| 1.5 * (w[1][j] - w[0][j]).abs() / (speed_scale * max_speed_deg_s[j])).fold(0.0, f64::max);
            t.max(min_segment_s)
        })
        .collect();
    let seg_vel = |i: usize, j: usize| (path_deg[i + 1][j] - path_deg[i][j]) / durations[i];
    let mut out = Vec::with_capacity(path_deg.len());
    let mut time = 0.0;
    for (i, q) in path_deg.iter().enumerate() {
        let mut p =
            TrajPoint { group: 0, sequence: i as i32, valid_fields: valid::TIME | valid::POSITION | valid::VELOCITY, time: time as f32, ..Default::default() };
        for (j, qj) in q.iter().enumerate().take(n) {
            p.pos[j] = qj.to_radians() as f32;
            if profile == Profile::Blended && i > 0 && i + 1 < path_deg.len() {
                let (a, b) = (seg_vel(i - 1, j), seg_vel(i, j));
                if a * b > 0.0 {
                    p.vel[j] = (a.signum() * a.abs().min(b.abs())).to_radians() as f32;
                }
            }
        }
        out.push(p);
        if let Some(d) = durations.get(i) {
            time += d;
        }
    }
    out
}

/// How an execution ended.
#[derive(Debug, Clone, PartialEq)]
pub enum Outcome {
    /// Every point accepted and the arm came to rest.
    Completed,
    /// The controller raised an alarm (ROBOT_STATUS.error_code).
    Alarm {
        /// Alarm number.
        code: i32,
    },
    /// A request was refused.
    Rejected {
        /// The request: a point's sequence, or −command for a MOTION_CTRL.
        at: i32,
        /// Its result.
        result: i32,
        /// Its subcode.
        subcode: i32,
    },
}

/// What the client saw of one execution.
#[derive(Debug, Clone)]
pub struct Execution {
    /// How it ended.
    pub outcome: Outcome,
    /// Every state message pair received, in order.
    pub states: Vec<(JointFeedback, RobotStatus)>,
    /// BUSY replies (each answered by a resend).
    pub busy: usize,
    /// The arm's last fed-back position, radians (all ten slots).
    pub final_position: Vec<f64>,
}

/// A connection to a controller.
pub struct MotoClient<C: Clock> {
    motion: TcpStream,
    reader: FrameReader,
    states: Receiver<(JointFeedback, RobotStatus)>,
    state_stream: TcpStream,
    clock: C,
    sequence: i32,
    /// How long to wait for any one reply or state message.
    pub timeout: Duration,
    /// How long to wait before resending a point the controller was busy with, seconds.
    pub busy_wait_s: f64,
}

fn read_state(mut s: TcpStream, tx: mpsc::Sender<(JointFeedback, RobotStatus)>) {
    let mut r = FrameReader::new();
    let mut buf = [0u8; 4096];
    let mut fb: Option<JointFeedback> = None;
    while let Ok(n) = s.read(&mut buf) {
        if n == 0 {
            return;
        }
        r.push(&buf[..n]);
        while let Ok(Some(f)) = r.next_frame() {
            match Message::decode(f.header.msg_type, &f.body) {
                Ok(Message::Feedback(x)) => fb = Some(x),
                Ok(Message::RobotStatus(st)) => {
                    if let Some(x) = fb.take() {
                        if tx.send((x, st)).is_err() {
                            return;
                        }
                    }
                }
                _ => {}
            }
        }
    }
}

/// How near the last point the feedback must be for a motion to count as ended, radians
/// (0.05°; a settled servo is within a few pulses, a few thousandths of a degree).
pub const ARRIVED_RAD: f64 = 0.05 * std::f64::consts::PI / 180.0;

impl<C: Clock> MotoClient<C> {
    /// Connects to the motion and state ports.
    pub fn connect(motion: SocketAddr, state: SocketAddr, clock: C) -> Result<Self, ClientError> {
        let timeout = Duration::from_secs(5);
        let state_stream = TcpStream::connect_timeout(&state, timeout)?;
        let motion = TcpStream::connect_timeout(&motion, timeout)?;
        motion.set_nodelay(true)?;
        motion.set_read_timeout(Some(timeout))?;
        let (tx, rx) = mpsc::channel();
        let s2 = state_stream.try_clone()?;
        std::thread::spawn(move || read_state(s2, tx));
        Ok(Self { motion, reader: FrameReader::new(), states: rx, state_stream, clock, sequence: 0, timeout, busy_wait_s: 0.005 })
    }

    /// Sends one motion message and returns the controller's reply.
    pub fn request(&mut self, m: &Message) -> Result<MotionReply, ClientError> {
        self.motion.write_all(&m.encode())?;
        let mut buf = [0u8; 1024];
        loop {
            match self.reader.next_frame() {
                Ok(Some(f)) => match Message::decode(f.header.msg_type, &f.body) {
                    Ok(Message::MotionReply(r)) => return Ok(r),
                    other => return Err(ClientError::Protocol(format!("expected MOTO_MOTION_REPLY, got {other:?}"))),
                },
                Ok(None) => {}
                Err(e) => return Err(ClientError::Protocol(e.to_string())),
            }
            let n = self.motion.read(&mut buf).map_err(|e| match e.kind() {
                std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut => ClientError::Timeout("a motion reply"),
                _ => ClientError::Io(e),
            })?;
            if n == 0 {
                return Err(ClientError::Protocol("the controller closed the motion connection".into()));
            }
            self.reader.push(&buf[..n]);
        }
    }

    /// Sends MOTO_MOTION_CTRL `cmd`.
    pub fn command(&mut self, cmd: i32) -> Result<MotionReply, ClientError> {
        self.sequence += 1;
        self.request(&Message::MotionCtrl(MotionCtrl { group: 0, sequence: self.sequence, command: cmd, data: [0.0; SLOTS] }))
    }

    /// The next state pair (JOINT_FEEDBACK, ROBOT_STATUS).
    pub fn next_state(&mut self) -> Result<(JointFeedback, RobotStatus), ClientError> {
        self.clock.await_feedback();
        self.states.recv_timeout(self.timeout).map_err(|e| match e {
            RecvTimeoutError::Timeout => ClientError::Timeout("state messages"),
            RecvTimeoutError::Disconnected => ClientError::Protocol("the controller closed the state connection".into()),
        })
    }

    /// Sends a trajectory point, waiting and resending while the controller is BUSY; returns
    /// the final reply and the number of BUSY replies.
    pub fn send_point(&mut self, p: &TrajPoint) -> Result<(MotionReply, usize), ClientError> {
        let mut busy = 0;
        loop {
            let r = self.request(&Message::TrajPoint(*p))?;
            if r.result != result::BUSY {
                return Ok((r, busy));
            }
            busy += 1;
            if busy > 1_000_000 {
                return Err(ClientError::Timeout("the controller to stop answering BUSY"));
            }
            self.clock.sleep(self.busy_wait_s);
        }
    }

    /// Executes `points` (sequence 0 the current position): readiness, trajectory mode,
    /// streaming, watching until the arm rests or an alarm stops it, STOP_TRAJ_MODE. Refusals
    /// and alarms are outcomes, not errors.
    pub fn execute(&mut self, points: &[TrajPoint]) -> Result<Execution, ClientError> {
        let mut states = Vec::new();
        let mut busy = 0;
        let refused = |at: i32, r: &MotionReply| Outcome::Rejected { at, result: r.result, subcode: r.subcode };
        let mut outcome = None;
        // As the ROS-Industrial driver does: trajectory mode is started when the controller
        // is not ready for points already (CHECK_MOTION_READY answers FALSE until it is).
        if self.command(command::CHECK_MOTION_READY)?.result != result::TRUE {
            let r = self.command(command::START_TRAJ_MODE)?;
            if r.result != result::SUCCESS {
                outcome = Some(refused(-command::START_TRAJ_MODE, &r));
            }
        }
        if outcome.is_none() {
            for p in points {
                let (r, b) = self.send_point(p)?;
                busy += b;
                states.extend(self.states.try_iter());
                if r.result != result::SUCCESS {
                    // An alarm during streaming shows as NOT_READY/ALARM; the state stream
                    // names it.
                    outcome = Some(if r.result == result::NOT_READY && r.subcode == super::protocol::subcode::NOT_READY_ALARM {
                        let st = self.next_state()?;
                        states.push(st);
                        Outcome::Alarm { code: st.1.error_code }
                    } else {
                        refused(p.sequence, &r)
                    });
                    break;
                }
            }
        }
        if outcome.is_none() {
            // Watch until the arm rests; bounded by the trajectory's duration plus a minute.
            let limit = points.last().map_or(0.0, |p| p.time as f64) + 60.0;
            let mut watched = 0.0;
            loop {
                let (fb, st) = self.next_state()?;
                states.push((fb, st));
                watched += 0.025;
                if st.in_error == 1 {
                    outcome = Some(Outcome::Alarm { code: st.error_code });
                    break;
                }
                // At rest at the last point: in_motion alone could come from a state sent
                // before the last points were queued (a real-time clock, a slow reader).
                let at_goal = points.last().is_none_or(|g| (0..SLOTS).all(|j| (fb.pos[j] - g.pos[j]).abs() as f64 <= ARRIVED_RAD));
                if st.in_motion == 0 && at_goal {
                    outcome = Some(Outcome::Completed);
                    break;
                }
                if watched > limit {
                    return Err(ClientError::Timeout("the motion to end"));
                }
            }
        }
        let stop = self.command(command::STOP_TRAJ_MODE)?;
        if stop.result != result::SUCCESS {
            return Err(ClientError::Protocol(format!("STOP_TRAJ_MODE refused: result {} subcode {}", stop.result, stop.subcode)));
        }
        // The latest state reflects the stop.
        let last = self.next_state()?;
        states.push(last);
        // All ten slots: the client does not know how many axes the group has.
        let final_position = last.0.pos.iter().map(|v| *v as f64).collect();
        Ok(Execution { outcome: outcome.unwrap_or(Outcome::Completed), states, busy, final_position })
    }

    /// DISCONNECT, wait for the controller to close the motion connection (so the next
    /// client finds it free), then close the state connection.
    pub fn close(mut self) -> Result<(), ClientError> {
        let r = self.command(command::DISCONNECT);
        let mut buf = [0u8; 256];
        while matches!(self.motion.read(&mut buf), Ok(n) if n > 0) {}
        let _ = self.state_stream.shutdown(std::net::Shutdown::Both);
        r.map(|_| ())
    }
}
