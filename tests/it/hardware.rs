//! The hardware stage: the simulated controller's checks (in MotoROS's order), interpolation,
//! servo and feedback, contact alarms, its sockets under bad input, the client end to end, and
//! the hardware study's rows at any thread count.

use crate::common;
use std::io::{Read, Write};
use std::net::TcpStream;
use std::path::Path;
use std::sync::Arc;
use std::time::Duration;

use reachgrasp::hardware::client::{time_parameterize, MotoClient, Outcome, Profile, StepClock, WallClock};
use reachgrasp::hardware::controller::Controller;
use reachgrasp::hardware::protocol::{comm, command, msg, result, subcode, valid, FrameReader, Message, MotionCtrl, MotionReply, TrajPoint, SLOTS};
use reachgrasp::hardware::server::{ClockMode, Server, ServerConfig};
use reachgrasp::hardware::world::{Contact, PhysicalWorld};
use reachgrasp::robot::SerialChain;
use reachgrasp::Layout;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn up6() -> SerialChain {
    SerialChain::by_name(&Layout::new(root()), "up6").unwrap()
}

fn ctrl_msg(command: i32, sequence: i32) -> MotionCtrl {
    MotionCtrl { group: 0, sequence, command, data: [0.0; SLOTS] }
}

fn point(sequence: i32, time: f32, q_deg: &[f64]) -> TrajPoint {
    let mut p = TrajPoint { group: 0, sequence, valid_fields: valid::TIME | valid::POSITION | valid::VELOCITY, time, ..Default::default() };
    for (j, v) in q_deg.iter().enumerate() {
        p.pos[j] = v.to_radians() as f32;
    }
    p
}

fn code(r: &MotionReply) -> (i32, i32) {
    (r.result, r.subcode)
}

/// A controller in trajectory mode at rest at zero.
fn ready() -> Controller {
    let mut c = Controller::new(&up6(), &[0.0; 6], None);
    assert_eq!(code(&c.handle_ctrl(&ctrl_msg(command::START_TRAJ_MODE, 1))), (result::SUCCESS, 0));
    c
}

#[test]
fn trajectory_points_are_checked_in_motoros_order() {
    let arm = up6();
    let ppd = arm.file.controller.pulses_per_degree.clone();
    let mut c = Controller::new(&arm, &[0.0; 6], None);
    let p0 = point(0, 0.0, &[0.0; 6]);
    // Not ready: servos off, then trajectory mode not started.
    assert_eq!(code(&c.handle_point(&p0)), (result::NOT_READY, subcode::NOT_READY_SERVO_OFF));
    assert_eq!(code(&c.handle_ctrl(&ctrl_msg(command::START_SERVOS, 1))), (result::SUCCESS, 0));
    assert_eq!(code(&c.handle_point(&p0)), (result::NOT_READY, subcode::NOT_READY_NOT_STARTED));
    let mut c = ready();
    // A point wrong in every way gets the first check's answer: the group.
    let mut bad = point(-3, 20_000.0, &[0.0; 6]);
    bad.group = 1;
    bad.valid_fields = valid::TIME;
    assert_eq!(code(&c.handle_point(&bad)), (result::INVALID, subcode::GROUPNO));
    bad.group = 0;
    assert_eq!(code(&c.handle_point(&bad)), (result::INVALID, subcode::DATA_INSUFFICIENT));
    bad.valid_fields = valid::TIME | valid::POSITION | valid::VELOCITY;
    assert_eq!(code(&c.handle_point(&bad)), (result::INVALID, subcode::DATA_TIME), "time ≥ 14,400 s");
    // Point 0 within 30 pulses of the commanded position on every axis, not 31.
    let near: Vec<f64> = (0..6).map(|j| if j == 2 { 29.0 / ppd[j] } else { 0.0 }).collect();
    let far: Vec<f64> = (0..6).map(|j| if j == 2 { 31.5 / ppd[j] } else { 0.0 }).collect();
    assert_eq!(code(&c.handle_point(&point(0, 0.0, &far))), (result::INVALID, subcode::DATA_START_POS));
    assert_eq!(code(&c.handle_point(&point(0, 0.0, &near))), (result::SUCCESS, 0));
    // Over the limit (S ±170°) and over speed (S 140°/s).
    assert_eq!(code(&c.handle_point(&point(1, 1.0, &[171.0, 0.0, 0.0, 0.0, 0.0, 0.0]))), (result::INVALID, subcode::DATA_POSITION));
    let mut fast = point(1, 1.0, &[10.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    fast.vel[0] = 141f64.to_radians() as f32;
    assert_eq!(code(&c.handle_point(&fast)), (result::INVALID, subcode::DATA_SPEED));
    let mut nan = point(1, 1.0, &[10.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
    nan.pos[3] = f32::NAN;
    assert_eq!(code(&c.handle_point(&nan)), (result::INVALID, subcode::DATA_POSITION));
    nan.pos[3] = 0.0;
    nan.vel[1] = f32::NAN;
    assert_eq!(code(&c.handle_point(&nan)), (result::INVALID, subcode::DATA_SPEED));
    // A 2 s segment is 500 increments: 200 fit, the rest wait, so the next point is BUSY (a
    // negative sequence is not a next point: INVALID).
    assert_eq!(code(&c.handle_point(&point(1, 2.0, &[20.0, 0.0, 0.0, 0.0, 0.0, 0.0]))), (result::SUCCESS, 0));
    assert_eq!(c.queue_len(), 200);
    assert_eq!(code(&c.handle_point(&point(2, 3.0, &[20.0, 5.0, 0.0, 0.0, 0.0, 0.0]))), (result::BUSY, 0));
    assert_eq!(code(&c.handle_point(&point(-1, 3.0, &[20.0, 5.0, 0.0, 0.0, 0.0, 0.0]))), (result::INVALID, subcode::SEQUENCE));
    for _ in 0..310 {
        c.tick();
    }
    assert_eq!(code(&c.handle_point(&point(-1, 3.0, &[20.0, 5.0, 0.0, 0.0, 0.0, 0.0]))), (result::INVALID, subcode::SEQUENCE));
    assert_eq!(code(&c.handle_point(&point(3, 3.0, &[20.0, 5.0, 0.0, 0.0, 0.0, 0.0]))), (result::INVALID, subcode::SEQUENCE), "a skipped number");
    assert_eq!(code(&c.handle_point(&point(2, 2.0, &[20.0, 5.0, 0.0, 0.0, 0.0, 0.0]))), (result::INVALID, subcode::DATA_TIME), "time running backwards");
    assert_eq!(code(&c.handle_point(&point(2, 3.0, &[20.0, 5.0, 0.0, 0.0, 0.0, 0.0]))), (result::SUCCESS, 0));
    // Commands: the queue count, an unknown command. Controller-wide commands do not look
    // at the group (clients send −1) and echo it; only the queue count needs a real group.
    let q = c.handle_ctrl(&ctrl_msg(command::CHECK_QUEUE_CNT, 7));
    assert_eq!((q.result, q.subcode, q.sequence, q.command), (result::TRUE, c.queue_len() as i32, 7, command::CHECK_QUEUE_CNT));
    assert_eq!(code(&c.handle_ctrl(&ctrl_msg(123, 8))), (result::INVALID, subcode::COMMAND));
    let mut g = ctrl_msg(command::CHECK_MOTION_READY, 9);
    g.group = -1;
    let r = c.handle_ctrl(&g);
    assert_eq!((r.group, r.sequence, r.command, r.result, r.subcode), (-1, 9, command::CHECK_MOTION_READY, result::TRUE, 0));
    g.command = command::CHECK_QUEUE_CNT;
    g.group = 2;
    let r = c.handle_ctrl(&g);
    assert_eq!((r.group, r.result, r.subcode), (2, result::FAILURE, -1));
    // STOP_TRAJ_MODE is refused while increments are queued (MotoROS: FAILURE).
    assert!(c.queue_len() > 0);
    assert_eq!(code(&c.handle_ctrl(&ctrl_msg(command::STOP_TRAJ_MODE, 9))), (result::FAILURE, 0));
    // STOP_MOTION empties the queue; a new trajectory must start at point 0 again.
    assert_eq!(code(&c.handle_ctrl(&ctrl_msg(command::STOP_MOTION, 10))), (result::SUCCESS, 0));
    assert_eq!(c.queue_len(), 0);
    assert_eq!(code(&c.handle_point(&point(3, 4.0, &[20.0, 5.0, 0.0, 0.0, 0.0, 0.0]))), (result::INVALID, subcode::SEQUENCE));
}

#[test]
fn interpolation_follows_the_cubic_in_pulses_and_the_servo_lags_it() {
    let arm = up6();
    let ptor: Vec<f64> = arm.file.controller.pulses_per_degree.iter().map(|p| p * 180.0 / std::f64::consts::PI).collect();
    let mut c = ready();
    let goal = [30.0, -10.0, 15.0, 40.0, -20.0, 90.0];
    let t1 = 1.5f64;
    assert_eq!(c.handle_point(&point(0, 0.0, &[0.0; 6])).result, result::SUCCESS);
    assert_eq!(c.handle_point(&point(1, t1 as f32, &goal)).result, result::SUCCESS);
    let (dt, tau) = (arm.file.controller.interpolation_period_s, arm.file.controller.servo_time_constant_s);
    let (mut feedbacks, mut max_lag, mut k) = (0, 0.0f64, 0usize);
    while c.in_motion() || k == 0 {
        k += 1;
        if c.tick().is_some() {
            feedbacks += 1;
        }
        let t = (k as f64 * dt).min(t1);
        let cmd = c.commanded();
        for j in 0..6 {
            // Rest to rest: p(t) = Δp (3 s² − 2 s³), s = t / T, truncated to pulses.
            let s = t / t1;
            let want = goal[j].to_radians() * (3.0 * s * s - 2.0 * s * s * s);
            assert!(((cmd[j] - want) * ptor[j]).abs() <= 1.0 + 1e-6, "tick {k} axis {j}: {} vs {want} rad", cmd[j]);
            max_lag = max_lag.max((cmd[j] - c.executed()[j]).abs());
        }
        assert!(k < 1000, "the motion ends");
    }
    // The steepest axis (T, 90° in 1.5 s: 90° s⁻¹ peak) lags about v·τ behind.
    let peak = 1.5 * 90f64.to_radians() / t1;
    assert!(max_lag > 0.8 * peak * tau && max_lag < 1.2 * peak * tau, "lag {max_lag} rad against v·τ {}", peak * tau);
    let fb = c.feedback();
    for j in 0..6 {
        let pulses = fb.pos[j] as f64 * ptor[j];
        assert!((pulses - pulses.round()).abs() < 0.05 * pulses.abs().max(1.0) / 100.0 + 0.02, "feedback counts whole pulses");
        assert!((fb.pos[j] as f64 - goal[j].to_radians()).abs() * ptor[j] < 3.0, "settled at the goal");
    }
    // One state message per 25 ms of simulated time.
    let sim = k as f64 * dt;
    assert!((feedbacks as f64 - sim / 0.025).abs() <= 1.0, "{feedbacks} feedbacks in {sim} s");
}

struct Wall(f64);

impl PhysicalWorld for Wall {
    fn contact(&self, q: &[f64]) -> Option<Contact> {
        (q[0] > self.0).then(|| Contact { code: 4011, text: "link 1 touched a wall".into() })
    }
}

#[test]
fn a_contact_raises_an_alarm_that_stops_the_arm_until_reset() {
    let mut c = Controller::new(&up6(), &[0.0; 6], Some(Box::new(Wall(10f64.to_radians()))));
    c.handle_ctrl(&ctrl_msg(command::START_TRAJ_MODE, 1));
    c.handle_point(&point(0, 0.0, &[0.0; 6]));
    c.handle_point(&point(1, 2.0, &[40.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    for _ in 0..600 {
        c.tick();
    }
    let st = c.status();
    assert_eq!((st.in_error, st.e_stopped, st.error_code, st.drives_powered, st.in_motion, st.motion_possible), (1, 0, 4011, 0, 0, 0));
    let a = c.alarm().unwrap().clone();
    assert!(a.q_deg[0] > 10.0 && a.q_deg[0] < 11.0, "stopped where it touched: {}", a.q_deg[0]);
    assert_eq!(c.executed()[0].to_degrees(), a.q_deg[0], "and stays there");
    assert_eq!(c.records().last().unwrap().alarm.as_ref().map(|x| x.code), Some(4011));
    assert_eq!(code(&c.handle_point(&point(0, 0.0, &a.q_deg))), (result::NOT_READY, subcode::NOT_READY_ALARM));
    assert_eq!(code(&c.handle_ctrl(&ctrl_msg(command::CHECK_MOTION_READY, 2))), (result::FALSE, subcode::NOT_READY_ALARM));
    // Servo power cannot come on under an alarm; RESET_ALARM clears it (servos stay off).
    assert_eq!(code(&c.handle_ctrl(&ctrl_msg(command::START_SERVOS, 3))), (result::FAILURE, 0));
    assert_eq!(c.handle_ctrl(&ctrl_msg(command::RESET_ALARM, 4)).result, result::SUCCESS);
    let st = c.status();
    assert_eq!((st.in_error, st.error_code, st.drives_powered, st.motion_possible), (0, 0, 0, 0));
    assert_eq!(code(&c.handle_ctrl(&ctrl_msg(command::CHECK_MOTION_READY, 5))), (result::FALSE, subcode::NOT_READY_SERVO_OFF));
    // START_TRAJ_MODE resets an alarm itself and switches servo power on, as MotoROS does.
    let mut c = Controller::new(&up6(), &[0.0; 6], Some(Box::new(Wall(10f64.to_radians()))));
    c.handle_ctrl(&ctrl_msg(command::START_TRAJ_MODE, 1));
    c.handle_point(&point(0, 0.0, &[0.0; 6]));
    c.handle_point(&point(1, 2.0, &[40.0, 0.0, 0.0, 0.0, 0.0, 0.0]));
    for _ in 0..600 {
        c.tick();
    }
    assert_eq!(c.status().error_code, 4011);
    assert_eq!(code(&c.handle_ctrl(&ctrl_msg(command::START_TRAJ_MODE, 6))), (result::SUCCESS, 0));
    let st = c.status();
    assert_eq!((st.in_error, st.error_code, st.drives_powered, st.motion_possible), (0, 0, 1, 1));
}

fn stepped() -> Arc<Server> {
    let cfg = ServerConfig { motion_port: 0, state_port: 0, clock: ClockMode::Step, ..Default::default() };
    Arc::new(Server::start(Controller::new(&up6(), &[0.0; 6], None), &cfg).unwrap())
}

fn path() -> Vec<Vec<f64>> {
    vec![vec![0.0; 6], vec![20.0, 10.0, -5.0, 0.0, 30.0, 0.0], vec![35.0, 5.0, 0.0, 10.0, 20.0, -45.0]]
}

#[test]
fn a_trajectory_runs_end_to_end_over_loopback_on_both_clocks() {
    let arm = up6();
    let pts = time_parameterize(&path(), &arm.file.max_speed_deg_s, 0.5, Profile::StopAtVertices, 0.04);
    assert_eq!(pts.len(), 3);
    assert!(pts.iter().all(|p| p.vel.iter().all(|v| *v == 0.0)) && pts[1].time > 0.0 && pts[2].time > pts[1].time);
    let server = stepped();
    let mut client = MotoClient::connect(server.motion_addr(), server.state_addr(), StepClock(server.clone())).unwrap();
    assert!(server.wait_for_state_clients(1, Duration::from_secs(5)));
    let ex = client.execute(&pts).unwrap();
    client.close().unwrap();
    assert_eq!(ex.outcome, Outcome::Completed);
    for (j, v) in path()[2].iter().enumerate() {
        assert!((ex.final_position[j].to_degrees() - v).abs() < 0.01, "axis {j}");
    }
    let rec = server.with_controller(|c| c.records().to_vec());
    assert_eq!(rec.len(), 1);
    assert!(rec[0].end_s - rec[0].start_s >= pts[2].time as f64 && rec[0].max_tracking_error_deg > 0.1);
    // The same trajectory, stepped again: the same states, message for message.
    let again = stepped();
    let mut c2 = MotoClient::connect(again.motion_addr(), again.state_addr(), StepClock(again.clone())).unwrap();
    assert!(again.wait_for_state_clients(1, Duration::from_secs(5)));
    let ex2 = c2.execute(&pts).unwrap();
    assert_eq!(ex.states, ex2.states);
    // Blended points through the middle vertex where both segments move an axis the same way.
    let b = time_parameterize(&path(), &arm.file.max_speed_deg_s, 0.5, Profile::Blended, 0.04);
    assert!(b[1].vel[0] > 0.0 && b[1].vel[2] == 0.0 && b[0].vel[0] == 0.0);
    // Sped-up real time (20×): the outcome is the same.
    let cfg = ServerConfig { motion_port: 0, state_port: 0, clock: ClockMode::RealTime { speedup: 20.0 }, ..Default::default() };
    let rt = Server::start(Controller::new(&up6(), &[0.0; 6], None), &cfg).unwrap();
    let mut c3 = MotoClient::connect(rt.motion_addr(), rt.state_addr(), WallClock).unwrap();
    let ex3 = c3.execute(&pts).unwrap();
    c3.close().unwrap();
    assert_eq!(ex3.outcome, Outcome::Completed);
    assert!((ex3.final_position[0].to_degrees() - 35.0).abs() < 0.01);
}

/// A minimal MotoROS client of the kind small third-party libraries are: frames packed by
/// hand, group −1 on every controller-wide command, and one message per `recv` (a reply
/// must come whole in one read; the state thread parses the first message of each read and
/// dies on a fragment).
mod naive {
    use std::io::{Read, Write};
    use std::net::TcpStream;
    use std::sync::mpsc;

    pub fn ctrl(group: i32, sequence: i32, cmd: i32) -> Vec<u8> {
        let mut v = Vec::new();
        for x in [64, 2001, 2, 0, group, sequence, cmd] {
            v.extend_from_slice(&x.to_le_bytes());
        }
        v.extend_from_slice(&[0u8; 40]);
        v
    }

    pub fn point(sequence: i32, time: f32, pos: &[f32], vel: &[f32]) -> Vec<u8> {
        let mut v = Vec::new();
        for x in [148, 14, 2, 0, 0, sequence, 7] {
            v.extend_from_slice(&x.to_le_bytes());
        }
        v.extend_from_slice(&time.to_le_bytes());
        for slots in [pos, vel, &[]] {
            for k in 0..10 {
                v.extend_from_slice(&slots.get(k).copied().unwrap_or(0.0).to_le_bytes());
            }
        }
        v
    }

    fn word(b: &[u8], k: usize) -> i32 {
        i32::from_le_bytes(b[4 * k..4 * k + 4].try_into().unwrap())
    }

    /// Sends a request and reads its reply with one `recv`: (group, sequence, command, result,
    /// subcode). Panics unless that read holds exactly one MOTO_MOTION_REPLY.
    pub fn request(s: &mut TcpStream, bytes: &[u8]) -> (i32, i32, i32, i32, i32) {
        s.write_all(bytes).unwrap();
        let mut buf = [0u8; 1024];
        let n = s.read(&mut buf).unwrap();
        assert_eq!(n, 76, "one whole reply per recv, got {n} bytes");
        assert_eq!((word(&buf, 0), word(&buf, 1), word(&buf, 2)), (72, 2002, 3));
        (word(&buf, 4), word(&buf, 5), word(&buf, 6), word(&buf, 7), word(&buf, 8))
    }

    /// The state thread: each read's first message, sent to `tx` as (type, bytes read,
    /// JOINT_FEEDBACK positions). Ends with Err on a read that does not begin with a whole
    /// message.
    pub fn state(mut s: TcpStream, tx: mpsc::Sender<(i32, usize, [f32; 6])>) -> Result<usize, String> {
        let mut buf = [0u8; 1024];
        let mut reads = 0;
        loop {
            let n = s.read(&mut buf).map_err(|e| e.to_string())?;
            if n == 0 {
                return Ok(reads);
            }
            reads += 1;
            if n < 4 || n < 4 + word(&buf, 0) as usize {
                return Err(format!("a fragment: {n} bytes"));
            }
            let t = word(&buf, 1);
            let pos: [f32; 6] = match t {
                15 => std::array::from_fn(|j| f32::from_le_bytes(buf[28 + 4 * j..32 + 4 * j].try_into().unwrap())),
                13 => [0.0; 6],
                t => return Err(format!("unexpected type {t}")),
            };
            if tx.send((t, n, pos)).is_err() {
                return Ok(reads);
            }
        }
    }
}

#[test]
fn a_third_party_client_with_group_minus_one_and_one_message_per_recv_runs_a_trajectory() {
    let arm = up6();
    let server = stepped();
    let st = TcpStream::connect(server.state_addr()).unwrap();
    assert!(server.wait_for_state_clients(1, Duration::from_secs(5)));
    let (tx, rx) = std::sync::mpsc::channel();
    let state = std::thread::spawn(move || naive::state(st, tx));
    let mut m = connect(&server);
    // Controller-wide commands with group −1: answered, the group echoed.
    assert_eq!(
        naive::request(&mut m, &naive::ctrl(-1, 1, command::CHECK_MOTION_READY)),
        (-1, 1, command::CHECK_MOTION_READY, result::FALSE, subcode::NOT_READY_SERVO_OFF)
    );
    assert_eq!(naive::request(&mut m, &naive::ctrl(-1, 2, command::START_TRAJ_MODE)), (-1, 2, command::START_TRAJ_MODE, result::SUCCESS, 0));
    assert_eq!(naive::request(&mut m, &naive::ctrl(-1, 3, command::CHECK_MOTION_READY)).3, result::TRUE);
    // A 3-point trajectory (group 0, as points must name their group).
    let pts = time_parameterize(&path(), &arm.file.max_speed_deg_s, 0.5, Profile::StopAtVertices, 0.04);
    for p in &pts {
        let bytes = naive::point(p.sequence, p.time, &p.pos[..6], &p.vel[..6]);
        loop {
            let r = naive::request(&mut m, &bytes);
            assert_eq!((r.1, r.2), (p.sequence, msg::JOINT_TRAJ_PT_FULL));
            if r.3 == result::BUSY {
                server.advance(0.1);
                continue;
            }
            assert_eq!(r.3, result::SUCCESS, "point {}: {r:?}", p.sequence);
            break;
        }
    }
    // Watch the feedback until the arm is within 0.05° of the last point on every axis.
    let goal: Vec<f64> = path()[2].clone();
    let mut arrived = None;
    for k in 0..4000 {
        server.advance_to_feedback();
        // This period's JOINT_FEEDBACK (148 bytes) and ROBOT_STATUS (44), read in one recv or
        // two, each read beginning with a whole message; all of it read before time moves on.
        let mut pos = None;
        let mut bytes = 0;
        while bytes < 192 {
            let (t, n, p) = rx.recv_timeout(Duration::from_secs(5)).expect("the state thread reads every message");
            assert!(matches!((t, n, bytes), (15, 148 | 192, 0) | (13, 44, 148)), "type {t}, {n} bytes read after {bytes}");
            if t == 15 {
                pos = Some(p);
            }
            bytes += n;
        }
        let pos = pos.unwrap();
        let err = (0..6).map(|j| (pos[j] as f64).to_degrees() - goal[j]).fold(0.0f64, |a, e| a.max(e.abs()));
        if err <= 0.05 {
            arrived = Some((k, err));
            break;
        }
    }
    let (periods, err) = arrived.expect("the arm arrives");
    assert!(periods as f64 * 0.025 >= pts[2].time as f64 - 0.05, "not before the trajectory's end: {periods} periods, {err}°");
    // Out of trajectory mode and away, still with group −1.
    assert_eq!(naive::request(&mut m, &naive::ctrl(-1, 4, command::STOP_TRAJ_MODE)), (-1, 4, command::STOP_TRAJ_MODE, result::SUCCESS, 0));
    assert_eq!(naive::request(&mut m, &naive::ctrl(-1, 5, command::DISCONNECT)).3, result::SUCCESS);
    let mut buf = [0u8; 8];
    assert_eq!(m.read(&mut buf).unwrap_or(0), 0, "the controller closes after DISCONNECT");
    drop(rx);
    // Shutting the controller down closes the state connection: the thread ends.
    drop(server);
    let reads = state.join().unwrap().expect("the state thread never saw a fragment");
    assert!(reads > 10, "{reads}");
}

/// Sends raw bytes and reads one reply (None: the controller closed the connection).
fn exchange(s: &mut TcpStream, bytes: &[u8]) -> Option<MotionReply> {
    s.write_all(bytes).ok()?;
    read_reply(s)
}

fn read_reply(s: &mut TcpStream) -> Option<MotionReply> {
    let mut r = FrameReader::new();
    let mut buf = [0u8; 512];
    loop {
        if let Some(f) = r.next_frame().ok()? {
            assert_eq!((f.header.msg_type, f.header.comm_type, f.header.reply_code), (msg::MOTO_MOTION_REPLY, comm::SERVICE_REPLY, 1));
            return match Message::decode(f.header.msg_type, &f.body) {
                Ok(Message::MotionReply(m)) => Some(m),
                _ => None,
            };
        }
        let n = s.read(&mut buf).ok()?;
        if n == 0 {
            return None;
        }
        r.push(&buf[..n]);
    }
}

fn connect(server: &Server) -> TcpStream {
    let s = TcpStream::connect(server.motion_addr()).unwrap();
    s.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    s
}

/// Connects once the controller has noticed that the previous client left (a connection
/// made before that is closed at once, as the real motion server does): retries, bounded.
fn reconnect(server: &Server, req: &[u8]) -> (TcpStream, MotionReply) {
    for _ in 0..500 {
        let mut s = connect(server);
        if let Some(r) = exchange(&mut s, req) {
            return (s, r);
        }
        std::thread::sleep(Duration::from_millis(2));
    }
    panic!("the motion port stays busy");
}

fn frame(len: i32, msg_type: i32, comm_type: i32, body: &[u8]) -> Vec<u8> {
    let mut v = Vec::new();
    for x in [len, msg_type, comm_type, 0] {
        v.extend_from_slice(&x.to_le_bytes());
    }
    v.extend_from_slice(body);
    v
}

#[test]
fn the_controller_survives_bad_frames_and_bad_clients() {
    let server = stepped();
    // A request that succeeds in any state: the queue count.
    let ready_req = Message::MotionCtrl(ctrl_msg(command::CHECK_QUEUE_CNT, 41)).encode();
    // Unknown type: INVALID/3003 echoing the type, with group and sequence −1.
    let mut s = connect(&server);
    let r = exchange(&mut s, &frame(12 + 8, 99, comm::SERVICE_REQUEST, &[0; 8])).unwrap();
    assert_eq!((r.group, r.sequence, r.command, r.result, r.subcode), (-1, -1, 99, result::INVALID, subcode::MSGTYPE));
    // A known type with the wrong body size: INVALID/3001.
    let r = exchange(&mut s, &frame(12 + 48, msg::MOTO_MOTION_CTRL, comm::SERVICE_REQUEST, &[0; 48])).unwrap();
    assert_eq!((r.command, r.result, r.subcode), (msg::MOTO_MOTION_CTRL, result::INVALID, subcode::MSGSIZE));
    // A state message sent to the motion port: INVALID/3003.
    let r = exchange(&mut s, &Message::RobotStatus(Default::default()).encode()).unwrap();
    assert_eq!((r.command, r.subcode), (msg::ROBOT_STATUS, subcode::MSGTYPE));
    // A SERVICE_REPLY gets no reply: the next reply is the next request's.
    let mut quiet = Message::MotionCtrl(ctrl_msg(command::CHECK_MOTION_READY, 40)).encode_with(comm::SERVICE_REPLY, 1);
    quiet.extend(&ready_req);
    let r = exchange(&mut s, &quiet).unwrap();
    assert_eq!((r.sequence, r.result), (41, result::SUCCESS));
    // One frame split over many writes is one request.
    for chunk in ready_req.chunks(5) {
        s.write_all(chunk).unwrap();
        std::thread::sleep(Duration::from_millis(1));
    }
    assert_eq!(read_reply(&mut s).unwrap().sequence, 41);
    // A second motion connection is closed at once; the first still works.
    let mut second = connect(&server);
    assert!(exchange(&mut second, &ready_req).is_none(), "second connection refused");
    assert_eq!(exchange(&mut s, &ready_req).unwrap().result, result::SUCCESS);
    // A length it cannot trust closes the connection; the next client is served.
    assert!(exchange(&mut s, &frame(-5, 2001, 2, &[])).is_none());
    let mut s = connect(&server);
    assert!(exchange(&mut s, &frame(1 << 20, 2001, 2, &[])).is_none(), "a huge length");
    let mut s = connect(&server);
    // A truncated frame, then the client goes away.
    s.write_all(&ready_req[..30]).unwrap();
    drop(s);
    let (mut s, r) = reconnect(&server, &ready_req);
    assert_eq!(r.result, result::SUCCESS);
    // A client that disconnects mid-trajectory: the motion stops and the queue empties.
    assert_eq!(exchange(&mut s, &Message::MotionCtrl(ctrl_msg(command::START_TRAJ_MODE, 1)).encode()).unwrap().result, result::SUCCESS);
    assert_eq!(exchange(&mut s, &Message::TrajPoint(point(0, 0.0, &[0.0; 6])).encode()).unwrap().result, result::SUCCESS);
    assert_eq!(exchange(&mut s, &Message::TrajPoint(point(1, 3.0, &[40.0, 0.0, 0.0, 0.0, 0.0, 0.0])).encode()).unwrap().result, result::SUCCESS);
    server.advance(0.5);
    drop(s);
    let (mut s, r) = reconnect(&server, &ready_req);
    assert_eq!(r.result, result::SUCCESS, "served after the disconnect");
    server.advance(0.5);
    let (q, moving) = server.with_controller(|c| (c.executed()[0].to_degrees(), c.in_motion()));
    assert!(!moving && q > 0.5 && q < 20.0, "stopped part way: {q}");
    // DISCONNECT replies, then closes.
    let r = exchange(&mut s, &Message::MotionCtrl(ctrl_msg(command::DISCONNECT, 77)).encode()).unwrap();
    assert_eq!((r.sequence, r.command, r.result), (77, command::DISCONNECT, result::SUCCESS));
    let mut buf = [0u8; 8];
    assert_eq!(s.read(&mut buf).unwrap_or(0), 0);
    let log = server.log();
    assert!(log.iter().any(|l| l.contains("one motion connection at a time")) && log.iter().filter(|l| l.contains("closing")).count() == 2, "{log:?}");
}

#[test]
fn the_controller_serve_command_answers_and_quits_in_step_mode() {
    use std::io::{BufRead, BufReader};
    use std::process::{Command, Stdio};
    let mut child = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
        .current_dir(root())
        .args(["controller", "serve", "--step", "--motion-port", "0", "--state-port", "0", "--scene", "home-3", "--target", "mug"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let mut err = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    err.read_line(&mut line).unwrap();
    // "controller `up6`: motion 127.0.0.1:P state 127.0.0.1:Q (...)"
    let addr = |key: &str| line.split_whitespace().skip_while(|w| *w != key).nth(1).unwrap().to_string();
    let mut m = TcpStream::connect(addr("motion")).unwrap();
    m.set_read_timeout(Some(Duration::from_secs(5))).unwrap();
    let r = exchange(&mut m, &Message::MotionCtrl(ctrl_msg(command::CHECK_MOTION_READY, 3)).encode()).unwrap();
    assert_eq!((r.sequence, r.result, r.subcode), (3, result::FALSE, subcode::NOT_READY_SERVO_OFF), "not ready before START_TRAJ_MODE");
    let mut stdin = child.stdin.take().unwrap();
    writeln!(stdin, "step 0.1").unwrap();
    writeln!(stdin, "quit").unwrap();
    let mut out = BufReader::new(child.stdout.take().unwrap());
    let mut status = String::new();
    out.read_line(&mut status).unwrap();
    assert!(status.starts_with("time 0.100 in_motion 0 in_error 0"), "{status}");
    assert!(child.wait().unwrap().success());
    // Bad flags: one line, exit 2.
    let o =
        Command::new(env!("CARGO_BIN_EXE_reachgrasp")).current_dir(root()).args(["controller", "serve", "--speedup=-2", "--seconds", "1"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    let e = String::from_utf8_lossy(&o.stderr);
    assert_eq!(e.lines().count(), 1, "{e}");
    assert!(e.contains("--speedup"), "{e}");
}

/// A small tree of its own: the UP6 and the home gripper, a can (a cylinder whose grasp model
/// learns in seconds) on home #3's table, and a hardware study of it.
pub(crate) fn mini(dir: &Path) -> std::path::PathBuf {
    let e = dir.join("experiments");
    for sub in ["robots", "grippers", "objects", "scenes"] {
        std::fs::create_dir_all(e.join(sub)).unwrap();
    }
    std::fs::copy(root().join("experiments/robots/up6.toml"), e.join("robots/up6.toml")).unwrap();
    std::fs::copy(root().join("experiments/grippers/home.toml"), e.join("grippers/home.toml")).unwrap();
    std::fs::write(
        e.join("objects/can.toml"),
        r#"name = "can"
unit = "mm"
gripper = "home"
friction = 0.5
on_surface = true
parts = [{ kind = "cylinder", center = [0.0, 0.0, 50.0], radius = 35.0, half_height = 50.0 }]
map = "contacts"
map_spacing = 12.0
map_rolls = 12
map_depths = [-10.0, 0.0, 10.0]
"#,
    )
    .unwrap();
    let home3 = std::fs::read_to_string(root().join("experiments/scenes/home-3.toml")).unwrap();
    let scene = home3.split("[[targets]]").next().unwrap().to_string()
        + "[[targets]]\nname = \"can\"\nlevel = \"object\"\nobject = \"can\"\nposition = [780.0, -150.0, 720.0]\n";
    std::fs::write(e.join("scenes/bench.toml"), scene).unwrap();
    let text = r#"[study]
name = "hw-mini"
master_seed = 11
[world]
kind = "hardware"
scenes_dir = "scenes"
[planner]
epsilon_deg = 10.0
resolution_deg = 5.0
max_iterations = 20000
[smoothing]
methods = ["triple"]
[[blocks]]
name = "main"
repetitions = 3
factors = { algorithm = ["gr-rrt"], scene = ["bench"], target = ["can"], approach = ["none", "final"], d_min = [10] }
"#;
    let p = e.join("hw.toml");
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn hardware_rows_record_executions_and_do_not_depend_on_threads() {
    use reachgrasp::hardware::study::HardwareStudy;
    use reachgrasp::runner::{self, RunOptions};
    let dir = common::tempdir();
    let p = mini(dir.path());
    let study: HardwareStudy = runner::load(&p, &RunOptions { quiet: true, ..Default::default() }).unwrap();
    let one = runner::sweep(&study, &RunOptions { threads: Some(1), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let two = runner::sweep(&study, &RunOptions { threads: Some(2), repetitions: None, quiet: true, ..Default::default() }).unwrap();
    let strip = |r: &reachgrasp::hardware::study::HardwareRow| {
        let mut r = r.clone();
        r.core.planning_time_s = 0.0;
        r.core.smoothing_time_s = None;
        r.core.total_time_s = None;
        r
    };
    assert_eq!(one.rows.len(), 6);
    assert!(one.rows.iter().zip(&two.rows).all(|(a, b)| strip(a) == strip(b)), "same rows at 1 and 2 threads");
    assert_eq!(one.paths, two.paths);
    for r in &one.rows {
        let h = &r.kind.1;
        assert!(r.success, "{}", r.trial_key);
        assert_eq!(h.approach, if r.trial_key.contains("approach=final") { "final" } else { "none" });
        match h.execution.as_str() {
            "completed" => {
                assert!(h.executed && h.final_error_deg.unwrap() < 0.01 && h.tracking_error_max_deg.unwrap() > 0.0);
                assert!(h.execution_time_s.unwrap() >= h.planned_duration_s.unwrap());
                assert_eq!(h.executed_grasp_success, h.executed_grade.unwrap() >= 0.7);
            }
            "alarm" => assert!(!h.executed && h.alarm_code.is_some() && h.alarm.as_deref().is_some_and(|a| a.contains("touched")) && h.contact.is_some()),
            other => panic!("{}: unexpected execution `{other}`", r.trial_key),
        }
        // The final approach is stored and ends 2 × the finger length further along the
        // approach axis than the planned path.
        let approach: Vec<_> = one.paths.iter().filter(|v| v.trial == r.trial && v.path == "triple+approach").collect();
        assert_eq!(approach.len(), if h.approach == "final" { 16 } else { 0 });
        if let (Some(last), Some(off)) = (approach.last(), one.paths.iter().rfind(|v| v.trial == r.trial && v.path == "triple")) {
            let arm = study.res.arm_for(&study.trials[r.trial as usize].levels.reach);
            let rad = |q: &[f64]| q.iter().map(|v| v.to_radians()).collect::<Vec<_>>();
            let (a, b) = (arm.tcp(&rad(&off.q_deg)), arm.tcp(&rad(&last.q_deg)));
            let d = a.inverse() * b;
            assert!((d.translation.z - 160.0).abs() < 1e-6 && d.translation.x.abs() < 1e-6 && d.rotation.angle() < 1e-9);
        }
    }
}

#[test]
fn a_bad_hardware_experiment_names_its_field() {
    use std::process::Command;
    let dir = common::tempdir();
    let text = std::fs::read_to_string(mini(dir.path())).unwrap();
    for (from, to, field) in [
        (r#"approach = ["none", "final"]"#, r#"approach = ["sideways"]"#, "blocks[0].factors.approach"),
        ("d_min = [10]", "d_min = [-5]", "blocks[0].factors.d_min"),
        (r#"kind = "hardware""#, "kind = \"hardware\"\nspeed_scale = 1.5", "world.speed_scale"),
    ] {
        let p = dir.path().join("experiments/bad.toml");
        std::fs::write(&p, text.replace(from, to)).unwrap();
        let o = Command::new(env!("CARGO_BIN_EXE_reachgrasp"))
            .current_dir(root())
            .args(["run", p.to_str().unwrap(), "--quiet", "--out"])
            .arg(dir.path().join("out"))
            .output()
            .unwrap();
        let e = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{e}");
        assert!(e.lines().count() == 1 && e.contains(field) && e.contains("bad.toml"), "{e}");
        assert!(!dir.path().join("out").exists(), "no partial output");
    }
}

#[test]
fn the_object_aware_approach_refuses_blocked_approaches_while_planning() {
    // Beyond the thesis (object-aware reaching): with the target object in the planner's model
    // and each goal's straight approach checked before the goal becomes a root, no execution ends
    // in a finger–object alarm and no approach is found blocked after planning; the planner
    // refuses such goals itself. Its none and final trials are the hardware study's, row for row.
    use reachgrasp::hardware::account::approach_goals;
    use reachgrasp::hardware::study::{HardwareRow, HardwareStudy};
    use reachgrasp::runner::{self, RunOptions};
    std::env::set_current_dir(root()).unwrap();
    let opts = RunOptions { quiet: true, repetitions: Some(2), ..Default::default() };
    let load = |name: &str| -> HardwareStudy { runner::load(&root().join("experiments").join(name), &opts).unwrap() };
    let beyond = runner::sweep(&load("beyond-reaching.toml"), &opts).unwrap();
    let thesis = runner::sweep(&load("hardware.toml"), &opts).unwrap();
    // 2 scenes x 2 objects x 2 d_min x (3 approaches with GR-RRT + object-aware with GR-RRT-all) x 2.
    assert_eq!(beyond.rows.len(), 64);
    let aware: Vec<&HardwareRow> = beyond.rows.iter().filter(|r| r.kind.1.approach == "object-aware").collect();
    assert_eq!(aware.len(), 32);
    for r in &aware {
        assert!(r.success, "{}: every object-aware trial finds a path", r.trial_key);
        assert_ne!(r.kind.1.execution, "approach_blocked", "{}", r.trial_key);
        assert_ne!(r.kind.1.contact.as_deref(), Some("finger-object"), "{}", r.trial_key);
        let approach = beyond.paths.iter().filter(|v| v.trial == r.trial && v.path == "triple+approach").count();
        assert_eq!(approach, 16, "{}: the checked approach is executed", r.trial_key);
    }
    let refused: u64 = aware.iter().map(|r| r.kind.1.approaches_refused).sum();
    assert!(refused > 0, "some goals' approaches are blocked and refused");
    assert!(beyond.rows.iter().filter(|r| r.kind.1.approach != "object-aware").all(|r| r.kind.1.approaches_refused == 0));
    // The same seeds: the none and final trials equal the hardware study's (timing aside).
    let strip = |r: &HardwareRow| {
        let mut r = r.clone();
        (r.core.planning_time_s, r.core.smoothing_time_s, r.core.total_time_s) = (0.0, None, None);
        (r.core.study, r.core.trial) = (String::new(), 0);
        r
    };
    let by_key: std::collections::BTreeMap<&str, &HardwareRow> = thesis.rows.iter().map(|r| (r.trial_key.as_str(), r)).collect();
    let mut matched = 0;
    for r in beyond.rows.iter().filter(|r| r.kind.1.approach != "object-aware") {
        assert_eq!(strip(r), strip(by_key[r.trial_key.as_str()]), "{}", r.trial_key);
        matched += 1;
    }
    assert_eq!(matched, thesis.rows.len());
    // The goals are judged for both clearances.
    let goals = approach_goals(&beyond.rows).expect("final and object-aware trials to compare");
    for d in ["10", "50"] {
        assert_eq!(goals.lines().filter(|l| l.starts_with(&format!("| {d} |"))).count(), 3, "{goals}");
    }
}

#[test]
fn hardware_trials_are_drawn_with_the_commanded_and_the_executed_arm() {
    use reachgrasp::hardware::study::HardwareRow;
    use std::process::Command;
    let dir = common::tempdir();
    let p = mini(dir.path());
    let run =
        Command::new(env!("CARGO_BIN_EXE_reachgrasp")).current_dir(dir.path()).args(["run", p.to_str().unwrap(), "--quiet", "--out", "out"]).output().unwrap();
    assert!(run.status.success(), "{}", String::from_utf8_lossy(&run.stderr));
    let runs = dir.path().join("out/runs.parquet");
    let json = dir.path().join("view.json");
    let o =
        Command::new(env!("CARGO_BIN_EXE_reachgrasp")).current_dir(dir.path()).arg("view").arg(&runs).args(["--json", "--out"]).arg(&json).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let views: Vec<serde_json::Value> = serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    let rows: Vec<HardwareRow> = reachgrasp::runner::read_rows(&runs).unwrap();
    // The median and slowest plans, then one trial per outcome of the rows.
    let mut outcomes: Vec<String> =
        rows.iter().map(|r| format!("{}{}", r.kind.1.execution, r.kind.1.contact.as_ref().map(|c| format!(", {c}")).unwrap_or_default())).collect();
    outcomes.dedup();
    outcomes.sort();
    outcomes.dedup();
    for o in &outcomes {
        assert!(views.iter().any(|v| v["label"].as_str().unwrap().split("; ").any(|l| l.starts_with(&format!("{o} (")))), "no view of outcome {o}");
    }
    for v in &views {
        let row = rows.iter().find(|r| r.core.trial_key == v["key"].as_str().unwrap()).unwrap();
        assert_eq!(v["rerun_differs"].as_array().unwrap().len(), 0, "{}", v["rerun_differs"]);
        let m = &v["motions"][0];
        assert!(m["name"].as_str().unwrap().starts_with("execution (triple): "), "{}", m["name"]);
        let arms = m["arms"].as_array().unwrap();
        assert_eq!(
            arms.iter().map(|a| (a["name"].as_str().unwrap(), a["ghost"].as_bool().unwrap())).collect::<Vec<_>>(),
            [("commanded", true), ("executed", false)]
        );
        let frames = m["times"].as_array().unwrap().len();
        assert!(frames > 10);
        for a in arms {
            assert_eq!(a["poses"].as_array().unwrap().len(), frames * 7 * 7, "the UP6's base and 6 joint frames per frame");
        }
        // The goal roots are the goal tree's, as many as the row counts.
        let roots = v["markers"].as_array().unwrap().iter().find(|m| m["name"] == "goal roots").unwrap();
        assert_eq!(roots["points"].as_array().unwrap().len() as u64, 3 * row.kind.0.goal_roots);
        assert!(!v["boxes"].as_array().unwrap().is_empty(), "the can's grasp regions");
        // An alarm's contact is marked where the executed arm stopped: near the can for a finger.
        let contact = v["markers"].as_array().unwrap().iter().find(|m| m["name"].as_str().unwrap().starts_with("contact (triple)"));
        assert_eq!(contact.is_some(), row.kind.1.execution == "alarm", "{}", v["label"]);
        if let (Some(c), Some("finger-object")) = (contact, row.kind.1.contact.as_deref()) {
            let p: Vec<f64> = c["points"].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect();
            let d = ((p[0] - 780.0).powi(2) + (p[1] + 150.0).powi(2)).sqrt();
            assert!(d < 60.0 && p[2] > 715.0 && p[2] < 850.0, "{p:?}");
        }
    }
}
