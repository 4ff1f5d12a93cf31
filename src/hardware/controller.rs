//! The simulated controller's core: the state machine behind the motion server, the
//! interpolator and increment queue, the servo, and the contact alarms. Sockets and clocks
//! live in [`super::server`]; this type only advances when told ([`Controller::tick`]), so
//! the same code runs in real time, sped up, or stepped by a test.
//!
//! Per interpolation period: the point being decomposed feeds the queue (cubic Hermite
//! samples converted to pulses, as increments), one increment moves the commanded position,
//! the servo follows it as a first-order lag, and the executed arm is checked against the
//! physical world. Every feedback period the state server's JOINT_FEEDBACK and ROBOT_STATUS
//! are produced.

use std::collections::VecDeque;

use super::protocol::{command, result, subcode, valid, JointFeedback, Message, MotionCtrl, MotionReply, RobotStatus, TrajPoint, SLOTS};
use super::world::{Contact, PhysicalWorld};
use crate::robot::{ControllerParams, SerialChain};

/// Trajectory times at or past this are refused (INVALID/3016), seconds.
pub const MAX_TRAJ_TIME_S: f64 = 14_400.0;

/// An active alarm.
#[derive(Debug, Clone, PartialEq)]
pub struct Alarm {
    /// Alarm number (ROBOT_STATUS.error_code).
    pub code: i32,
    /// What happened, e.g. `finger-left touched mug`.
    pub text: String,
    /// Simulated time it was raised, seconds.
    pub time_s: f64,
    /// Executed joint angles then, degrees.
    pub q_deg: Vec<f64>,
}

/// One motion from its first increment until the arm settles (or an alarm stops it).
#[derive(Debug, Clone, PartialEq)]
pub struct MotionRecord {
    /// Simulated time of the first increment, seconds.
    pub start_s: f64,
    /// Simulated time the arm settled or stopped.
    pub end_s: f64,
    /// Largest |commanded − executed| over joints and time, degrees.
    pub max_tracking_error_deg: f64,
    /// The alarm that ended it, if one did.
    pub alarm: Option<Alarm>,
}

/// One tick of the optional trace (for figures).
#[derive(Debug, Clone, PartialEq)]
pub struct TraceSample {
    /// Simulated time, seconds.
    pub time_s: f64,
    /// Commanded joint angles, degrees.
    pub commanded_deg: Vec<f64>,
    /// Executed (servo) joint angles, degrees.
    pub executed_deg: Vec<f64>,
}

/// A point being decomposed into increments.
#[derive(Debug, Clone)]
struct Segment {
    p0: Vec<f64>,
    v0: Vec<f64>,
    c1: Vec<f64>,
    c2: Vec<f64>,
    duration: f64,
    samples: usize,
    next: usize,
    prev_pulses: Vec<i64>,
}

impl Segment {
    fn new(from: &TrajPoint, to: &TrajPoint, n: usize, dt: f64, ptor: &[f64]) -> Self {
        let t = (to.time - from.time) as f64;
        let (mut p0, mut v0, mut c1, mut c2) = (vec![], vec![], vec![], vec![]);
        for j in 0..n {
            let (a, b, va, vb) = (from.pos[j] as f64, to.pos[j] as f64, from.vel[j] as f64, to.vel[j] as f64);
            let dp = b - a;
            p0.push(a);
            v0.push(va);
            c1.push(6.0 * dp / (t * t) - 2.0 * (vb + 2.0 * va) / t);
            c2.push(-12.0 * dp / (t * t * t) + 6.0 * (vb + va) / (t * t));
        }
        let samples = ((t / dt) - 1e-9).ceil().max(1.0) as usize;
        let prev_pulses = (0..n).map(|j| to_pulses(from.pos[j] as f64, ptor[j])).collect();
        Self { p0, v0, c1, c2, duration: t, samples, next: 1, prev_pulses }
    }

    /// Position of axis `j` at `t` into the segment.
    fn at(&self, j: usize, t: f64) -> f64 {
        self.p0[j] + self.v0[j] * t + self.c1[j] * t * t / 2.0 + self.c2[j] * t * t * t / 6.0
    }
}

/// `(int)(rad · PtoR)`, as MotoROS converts.
fn to_pulses(rad: f64, ptor: f64) -> i64 {
    (rad * ptor) as i64
}

/// The controller.
pub struct Controller {
    params: ControllerParams,
    dof: usize,
    /// Pulses per radian.
    ptor: Vec<f64>,
    limits: Vec<(f64, f64)>,
    max_speed: Vec<f64>,
    world: Option<Box<dyn PhysicalWorld>>,
    time_s: f64,
    next_feedback_s: f64,
    servos_on: bool,
    traj_mode: bool,
    alarm: Option<Alarm>,
    cmd_pulses: Vec<i64>,
    servo: Vec<f64>,
    servo_vel: Vec<f64>,
    queue: VecDeque<Vec<i64>>,
    pending: Option<Segment>,
    last_point: Option<TrajPoint>,
    motion: Option<MotionRecord>,
    records: Vec<MotionRecord>,
    alarms: Vec<Alarm>,
    trace: Option<Vec<TraceSample>>,
}

impl Controller {
    /// A controller for `arm` (its limits, speeds and `[controller]` parameters) at rest at
    /// `q_deg`, servos off, checking contacts against `world` when given.
    pub fn new(arm: &SerialChain, q_deg: &[f64], world: Option<Box<dyn PhysicalWorld>>) -> Self {
        let params = arm.file.controller.clone();
        let dof = arm.dof().min(SLOTS);
        let ptor: Vec<f64> = params.pulses_per_degree.iter().map(|p| p * 180.0 / std::f64::consts::PI).collect();
        let q: Vec<f64> = q_deg.iter().map(|v| v.to_radians()).collect();
        let cmd_pulses = (0..dof).map(|j| to_pulses(q[j], ptor[j])).collect::<Vec<_>>();
        let servo = (0..dof).map(|j| cmd_pulses[j] as f64 / ptor[j]).collect();
        Self {
            dof,
            limits: arm.limits(),
            max_speed: arm.file.max_speed_deg_s.iter().map(|v| v.to_radians()).collect(),
            world,
            time_s: 0.0,
            next_feedback_s: params.feedback_period_s,
            servos_on: false,
            traj_mode: false,
            alarm: None,
            cmd_pulses,
            servo,
            servo_vel: vec![0.0; dof],
            queue: VecDeque::new(),
            pending: None,
            last_point: None,
            motion: None,
            records: Vec::new(),
            alarms: Vec::new(),
            trace: None,
            ptor,
            params,
        }
    }

    /// Keeps a per-tick trace of commanded and executed joints (for figures).
    pub fn with_trace(mut self) -> Self {
        self.trace = Some(Vec::new());
        self
    }

    /// The parameters.
    pub fn params(&self) -> &ControllerParams {
        &self.params
    }

    /// Simulated time, seconds.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// The active alarm.
    pub fn alarm(&self) -> Option<&Alarm> {
        self.alarm.as_ref()
    }

    /// Every alarm raised so far.
    pub fn alarms(&self) -> &[Alarm] {
        &self.alarms
    }

    /// Finished motions so far.
    pub fn records(&self) -> &[MotionRecord] {
        &self.records
    }

    /// The trace, if kept.
    pub fn trace(&self) -> Option<&[TraceSample]> {
        self.trace.as_deref()
    }

    /// Increments queued.
    pub fn queue_len(&self) -> usize {
        self.queue.len()
    }

    /// The commanded position, radians (from the pulse count).
    pub fn commanded(&self) -> Vec<f64> {
        (0..self.dof).map(|j| self.cmd_pulses[j] as f64 / self.ptor[j]).collect()
    }

    /// The executed (servo) position, radians.
    pub fn executed(&self) -> &[f64] {
        &self.servo
    }

    fn settled(&self) -> bool {
        (0..self.dof).all(|j| (self.cmd_pulses[j] as f64 - self.servo[j] * self.ptor[j]).abs() <= self.params.settle_pulses)
    }

    /// Whether the arm moves or has motion queued.
    pub fn in_motion(&self) -> bool {
        !self.queue.is_empty() || self.pending.is_some() || !self.settled()
    }

    fn not_ready(&self) -> Option<i32> {
        if self.alarm.is_some() {
            Some(subcode::NOT_READY_ALARM)
        } else if !self.servos_on {
            Some(subcode::NOT_READY_SERVO_OFF)
        } else if !self.traj_mode {
            Some(subcode::NOT_READY_NOT_STARTED)
        } else {
            None
        }
    }

    /// ROBOT_STATUS now.
    pub fn status(&self) -> RobotStatus {
        let b = |v: bool| v as i32;
        let alarmed = self.alarm.is_some();
        RobotStatus {
            drives_powered: b(self.servos_on),
            // An alarm is not an emergency stop (MotoROS: e_stopped is the e-stop signal,
            // in_error the alarm); the simulator has no e-stop button.
            e_stopped: 0,
            error_code: self.alarm.as_ref().map_or(0, |a| a.code),
            in_error: b(alarmed),
            in_motion: b(self.in_motion()),
            mode: 2,
            motion_possible: b(self.not_ready().is_none()),
        }
    }

    /// JOINT_FEEDBACK now: executed positions as the encoders count them, and velocities.
    pub fn feedback(&self) -> JointFeedback {
        let mut f = JointFeedback { group: 0, valid_fields: valid::POSITION | valid::VELOCITY, ..Default::default() };
        for j in 0..self.dof {
            f.pos[j] = (to_pulses(self.servo[j], self.ptor[j]) as f64 / self.ptor[j]) as f32;
            f.vel[j] = self.servo_vel[j] as f32;
        }
        f
    }

    fn reply(ctrl: &MotionCtrl, res: i32, sub: i32) -> MotionReply {
        MotionReply { group: ctrl.group, sequence: ctrl.sequence, command: ctrl.command, result: res, subcode: sub, data: [0.0; SLOTS] }
    }

    fn clear_motion(&mut self) {
        self.queue.clear();
        self.pending = None;
        self.last_point = None;
    }

    /// Handles a MOTO_MOTION_CTRL request, as MotoROS's `Ros_MotionServer_MotionCtrlProcess`
    /// (MotionServer.c) does: the command decides, not the group. Controller-wide commands
    /// ignore the group (clients send −1 for them) and every reply echoes the request's
    /// group, sequence and command; only CHECK_QUEUE_CNT reads the group. Results are TRUE
    /// / FALSE (0 / 2) for the two queries, SUCCESS / FAILURE / NOT_READY for the rest.
    pub fn handle_ctrl(&mut self, c: &MotionCtrl) -> MotionReply {
        match c.command {
            // TRUE only when a trajectory point would be accepted now (servos on, trajectory
            // mode started, no alarm); FALSE with the reason otherwise.
            command::CHECK_MOTION_READY => match self.not_ready() {
                None => Self::reply(c, result::TRUE, subcode::NONE),
                Some(sub) => Self::reply(c, result::FALSE, sub),
            },
            // TRUE with the count in the subcode; FAILURE with −1 for a group that is not ours.
            command::CHECK_QUEUE_CNT => {
                if c.group == 0 {
                    Self::reply(c, result::TRUE, self.queue.len() as i32)
                } else {
                    Self::reply(c, result::FAILURE, -1)
                }
            }
            command::STOP_MOTION => {
                self.clear_motion();
                self.hold_here();
                Self::reply(c, result::SUCCESS, subcode::NONE)
            }
            command::START_SERVOS => {
                // Servo power cannot come on while an alarm is active (mpSetServoPower
                // fails, MotoROS answers FAILURE).
                if self.alarm.is_some() {
                    return Self::reply(c, result::FAILURE, subcode::NONE);
                }
                self.servos_on = true;
                Self::reply(c, result::SUCCESS, subcode::NONE)
            }
            command::STOP_SERVOS => {
                self.servos_on = false;
                self.traj_mode = false;
                self.clear_motion();
                self.hold_here();
                Self::reply(c, result::SUCCESS, subcode::NONE)
            }
            command::RESET_ALARM => {
                self.alarm = None;
                Self::reply(c, result::SUCCESS, subcode::NONE)
            }
            command::START_TRAJ_MODE => {
                // MotoROS's Ros_MotionServer_StartTrajMode: already ready is success; an
                // alarm is reset remotely (mpResetAlarm), servo power switched on, leftover
                // queue data cleared and the INIT_ROS job started.
                if self.not_ready().is_none() {
                    return Self::reply(c, result::SUCCESS, subcode::NONE);
                }
                self.alarm = None;
                self.servos_on = true;
                self.traj_mode = true;
                self.clear_motion();
                Self::reply(c, result::SUCCESS, subcode::NONE)
            }
            command::STOP_TRAJ_MODE | command::DISCONNECT => {
                // Ros_MotionServer_StopTrajMode refuses while increments are still queued.
                if !self.queue.is_empty() || self.pending.is_some() {
                    return Self::reply(c, result::FAILURE, subcode::NONE);
                }
                self.end_trajectory_mode();
                Self::reply(c, result::SUCCESS, subcode::NONE)
            }
            _ => Self::reply(c, result::INVALID, subcode::COMMAND),
        }
    }

    /// Leaves trajectory mode and stops (a DISCONNECT, or the client's connection closing).
    pub fn end_trajectory_mode(&mut self) {
        if self.in_motion() && !self.queue.is_empty() {
            self.hold_here();
        }
        self.traj_mode = false;
        self.clear_motion();
    }

    /// The command jumps to where the arm is (motion stops there).
    fn hold_here(&mut self) {
        self.cmd_pulses = (0..self.dof).map(|j| to_pulses(self.servo[j], self.ptor[j])).collect();
    }

    /// Handles a JOINT_TRAJ_PT_FULL, with the checks in MotoROS's order.
    pub fn handle_point(&mut self, p: &TrajPoint) -> MotionReply {
        let r = |res: i32, sub: i32| MotionReply { group: p.group, sequence: p.sequence, command: 14, result: res, subcode: sub, data: [0.0; SLOTS] };
        if let Some(sub) = self.not_ready() {
            return r(result::NOT_READY, sub);
        }
        if p.group != 0 {
            return r(result::INVALID, subcode::GROUPNO);
        }
        let need = valid::TIME | valid::POSITION | valid::VELOCITY;
        if p.valid_fields & need != need {
            return r(result::INVALID, subcode::DATA_INSUFFICIENT);
        }
        let t = p.time as f64;
        let backwards = p.sequence > 0 && self.last_point.is_some_and(|l| t <= l.time as f64);
        if !t.is_finite() || !(0.0..MAX_TRAJ_TIME_S).contains(&t) || backwards {
            return r(result::INVALID, subcode::DATA_TIME);
        }
        let n = self.dof;
        if p.sequence == 0 {
            let cmd = &self.cmd_pulses;
            let far = (0..n).any(|j| {
                let v = p.pos[j] as f64 * self.ptor[j];
                !v.is_finite() || (v - cmd[j] as f64).abs() > self.params.start_tolerance_pulses
            });
            if far {
                return r(result::INVALID, subcode::DATA_START_POS);
            }
        }
        let outside = (0..n).any(|j| {
            let v = p.pos[j] as f64;
            !v.is_finite() || v < self.limits[j].0 - 1e-6 || v > self.limits[j].1 + 1e-6
        });
        if outside {
            return r(result::INVALID, subcode::DATA_POSITION);
        }
        if (0..n).any(|j| !(p.vel[j] as f64).is_finite() || (p.vel[j] as f64).abs() > self.max_speed[j] * (1.0 + 1e-6)) {
            return r(result::INVALID, subcode::DATA_SPEED);
        }
        if p.sequence > 0 && self.pending.is_some() {
            return r(result::BUSY, subcode::NONE);
        }
        let follows = self.last_point.is_some_and(|l| p.sequence == l.sequence + 1);
        if p.sequence < 0 || (p.sequence > 0 && !follows) {
            return r(result::INVALID, subcode::SEQUENCE);
        }
        if p.sequence > 0 {
            if let Some(from) = self.last_point {
                self.pending = Some(Segment::new(&from, p, n, self.params.interpolation_period_s, &self.ptor));
                self.fill_queue();
            }
        }
        self.last_point = Some(*p);
        r(result::SUCCESS, subcode::NONE)
    }

    /// Decomposes the pending point into the queue while there is room.
    fn fill_queue(&mut self) {
        let Some(seg) = self.pending.as_mut() else { return };
        let dt = self.params.interpolation_period_s;
        while self.queue.len() < self.params.queue_size && seg.next <= seg.samples {
            let t = if seg.next == seg.samples { seg.duration } else { seg.next as f64 * dt };
            let mut inc = Vec::with_capacity(self.dof);
            for j in 0..self.dof {
                let pulses = to_pulses(seg.at(j, t), self.ptor[j]);
                inc.push(pulses - seg.prev_pulses[j]);
                seg.prev_pulses[j] = pulses;
            }
            self.queue.push_back(inc);
            seg.next += 1;
        }
        if seg.next > seg.samples {
            self.pending = None;
        }
    }

    /// Handles a motion-port message and returns its reply (the server decides which frames
    /// get none: those sent as SERVICE_REPLY).
    pub fn handle(&mut self, m: &Message) -> MotionReply {
        match m {
            Message::MotionCtrl(c) => self.handle_ctrl(c),
            Message::TrajPoint(p) => self.handle_point(p),
            // Messages the motion port does not take.
            other => MotionReply { group: -1, sequence: -1, command: other.msg_type(), result: result::INVALID, subcode: subcode::MSGTYPE, data: [0.0; SLOTS] },
        }
    }

    fn raise(&mut self, c: Contact) {
        let a = Alarm { code: c.code, text: c.text, time_s: self.time_s, q_deg: self.servo.iter().map(|v| v.to_degrees()).collect() };
        self.alarms.push(a.clone());
        self.alarm = Some(a.clone());
        // An emergency stop: servo power off, the queue dropped, the arm held where it is.
        self.servos_on = false;
        self.traj_mode = false;
        self.clear_motion();
        self.servo_vel = vec![0.0; self.dof];
        self.hold_here();
        if let Some(mut m) = self.motion.take() {
            m.end_s = self.time_s;
            m.alarm = Some(a);
            self.records.push(m);
        }
    }

    /// Advances one interpolation period; returns the state server's messages when a
    /// feedback period ends in it.
    pub fn tick(&mut self) -> Option<(JointFeedback, RobotStatus)> {
        let dt = self.params.interpolation_period_s;
        self.fill_queue();
        if self.servos_on {
            if let Some(inc) = self.queue.pop_front() {
                if self.motion.is_none() {
                    self.motion = Some(MotionRecord { start_s: self.time_s, end_s: self.time_s, max_tracking_error_deg: 0.0, alarm: None });
                }
                for (c, i) in self.cmd_pulses.iter_mut().zip(&inc) {
                    *c += i;
                }
            }
        }
        let cmd = self.commanded();
        if self.servos_on {
            let alpha = 1.0 - (-dt / self.params.servo_time_constant_s).exp();
            for ((s, v), c) in self.servo.iter_mut().zip(&mut self.servo_vel).zip(&cmd) {
                let step = (c - *s) * alpha;
                *s += step;
                *v = step / dt;
            }
        }
        self.time_s += dt;
        if let Some(m) = self.motion.as_mut() {
            let err = (0..self.dof).map(|j| (cmd[j] - self.servo[j]).abs().to_degrees()).fold(0.0, f64::max);
            m.max_tracking_error_deg = m.max_tracking_error_deg.max(err);
        }
        if let Some(tr) = self.trace.as_mut() {
            tr.push(TraceSample {
                time_s: self.time_s,
                commanded_deg: cmd.iter().map(|v| v.to_degrees()).collect(),
                executed_deg: self.servo.iter().map(|v| v.to_degrees()).collect(),
            });
        }
        if self.alarm.is_none() {
            let hit = self.world.as_ref().and_then(|w| w.contact(&self.servo));
            let beyond = (0..self.dof).find(|&j| cmd[j] < self.limits[j].0 - 1e-6 || cmd[j] > self.limits[j].1 + 1e-6);
            if let Some(c) = hit {
                self.raise(c);
            } else if let Some(j) = beyond {
                self.raise(Contact { code: 4090 + j as i32 + 1, text: format!("axis {} past its soft limit", j + 1) });
            }
        }
        if self.motion.is_some() && !self.in_motion() {
            if let Some(mut m) = self.motion.take() {
                m.end_s = self.time_s;
                self.records.push(m);
            }
            self.servo_vel = vec![0.0; self.dof];
        }
        if self.time_s + 1e-9 >= self.next_feedback_s {
            self.next_feedback_s += self.params.feedback_period_s;
            return Some((self.feedback(), self.status()));
        }
        None
    }
}
