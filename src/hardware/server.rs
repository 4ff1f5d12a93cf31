//! The simulated controller on sockets: the motion server (one connection at a time) and the
//! state server (up to four), over a [`Controller`] advanced by an explicit clock.
//!
//! Clocks: real time (optionally sped up: one interpolation period every period / N of wall
//! time) on a thread of its own, or stepped: simulated time moves only when
//! [`Server::advance`] or [`Server::advance_to_feedback`] is called, so a test or a study
//! runs as fast as the CPU allows and gets the same messages every time. Feedback produced in
//! a step is written to the state connections before the step returns.
//!
//! Robustness: a frame whose length cannot be trusted closes that connection (the stream
//! cannot be resynchronised); an unknown type or a wrong body size gets INVALID with its
//! subcode; a client that disconnects mid-trajectory stops the motion; a second motion
//! connection is closed at once; the listeners keep serving the next client.

use std::io::{ErrorKind, Read, Write};
use std::net::{IpAddr, SocketAddr, TcpListener, TcpStream};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use super::controller::Controller;
use super::protocol::{comm, command, msg, ping_reply, result, subcode, DecodeError, FrameReader, Message, MotionReply, SLOTS};

/// How simulated time passes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClockMode {
    /// Wall-clock time × `speedup` (1 = real time).
    RealTime {
        /// Simulated seconds per wall second.
        speedup: f64,
    },
    /// Only when stepped.
    Step,
}

/// Where and how a server runs.
#[derive(Debug, Clone)]
pub struct ServerConfig {
    /// Address to bind (loopback by default).
    pub bind: IpAddr,
    /// Motion port (0: any free port).
    pub motion_port: u16,
    /// State port (0: any free port).
    pub state_port: u16,
    /// The clock.
    pub clock: ClockMode,
}

impl Default for ServerConfig {
    fn default() -> Self {
        Self { bind: IpAddr::from([127, 0, 0, 1]), motion_port: 50240, state_port: 50241, clock: ClockMode::RealTime { speedup: 1.0 } }
    }
}

/// The largest number of state connections.
pub const MAX_STATE_CLIENTS: usize = 4;
const POLL: Duration = Duration::from_millis(2);
const READ_TIMEOUT: Duration = Duration::from_millis(20);
const WRITE_TIMEOUT: Duration = Duration::from_secs(2);

struct Shared {
    ctrl: Mutex<Controller>,
    state_clients: Mutex<Vec<TcpStream>>,
    motion_busy: AtomicBool,
    stop: AtomicBool,
    log: Mutex<Vec<String>>,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A thread that panicked while holding the lock leaves consistent-enough state for a
    // simulator; keep serving.
    m.lock().unwrap_or_else(|e| e.into_inner())
}

impl Shared {
    fn note(&self, line: String) {
        lock(&self.log).push(line);
    }

    /// One interpolation period; feedback goes to every state connection (ones that fail are
    /// dropped).
    fn tick(&self) -> bool {
        let out = lock(&self.ctrl).tick();
        let Some((fb, st)) = out else { return false };
        // One message per write, as MotoROS's state task sends each with its own mpSend
        // (StateServer.c, Ros_StateServer_SendMsgToAllClient): a client that parses one
        // message per recv gets whole messages (the sockets are TCP_NODELAY).
        let frames = [Message::Feedback(fb).encode(), Message::RobotStatus(st).encode()];
        lock(&self.state_clients).retain_mut(|s| write_each(s, &frames));
        true
    }
}

/// Writes each frame with a write of its own; false when the peer is gone.
fn write_each(w: &mut impl Write, frames: &[Vec<u8>]) -> bool {
    frames.iter().all(|f| w.write_all(f).is_ok() && w.flush().is_ok())
}

/// A running simulated controller.
pub struct Server {
    shared: Arc<Shared>,
    threads: Vec<JoinHandle<()>>,
    motion: SocketAddr,
    state: SocketAddr,
    clock: ClockMode,
}

impl Server {
    /// Binds both ports and starts serving `ctrl`.
    pub fn start(ctrl: Controller, cfg: &ServerConfig) -> std::io::Result<Self> {
        let motion_l = TcpListener::bind((cfg.bind, cfg.motion_port))?;
        let state_l = TcpListener::bind((cfg.bind, cfg.state_port))?;
        motion_l.set_nonblocking(true)?;
        state_l.set_nonblocking(true)?;
        let (motion, state) = (motion_l.local_addr()?, state_l.local_addr()?);
        let shared = Arc::new(Shared {
            ctrl: Mutex::new(ctrl),
            state_clients: Mutex::new(Vec::new()),
            motion_busy: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            log: Mutex::new(Vec::new()),
        });
        let mut threads = Vec::new();
        let sh = shared.clone();
        threads.push(std::thread::spawn(move || accept_motion(&sh, &motion_l)));
        let sh = shared.clone();
        threads.push(std::thread::spawn(move || accept_state(&sh, &state_l)));
        if let ClockMode::RealTime { speedup } = cfg.clock {
            let sh = shared.clone();
            threads.push(std::thread::spawn(move || run_clock(&sh, speedup)));
        }
        Ok(Self { shared, threads, motion, state, clock: cfg.clock })
    }

    /// The motion server's address.
    pub fn motion_addr(&self) -> SocketAddr {
        self.motion
    }

    /// The state server's address.
    pub fn state_addr(&self) -> SocketAddr {
        self.state
    }

    /// Whether the clock is stepped.
    pub fn is_stepped(&self) -> bool {
        self.clock == ClockMode::Step
    }

    /// Step mode: advances simulated time by `seconds` (whole interpolation periods, at least
    /// one). Does nothing on a real-time clock.
    pub fn advance(&self, seconds: f64) {
        if !self.is_stepped() {
            return;
        }
        let dt = lock(&self.shared.ctrl).params().interpolation_period_s;
        for _ in 0..((seconds / dt).round() as u64).max(1) {
            self.shared.tick();
        }
    }

    /// Step mode: advances until the next feedback message has been sent.
    pub fn advance_to_feedback(&self) {
        if self.is_stepped() {
            while !self.shared.tick() {}
        }
    }

    /// Waits (at most `limit`) until `n` state connections are being served.
    pub fn wait_for_state_clients(&self, n: usize, limit: Duration) -> bool {
        let until = Instant::now() + limit;
        while lock(&self.shared.state_clients).len() < n {
            if Instant::now() > until {
                return false;
            }
            std::thread::sleep(Duration::from_micros(200));
        }
        true
    }

    /// Runs `f` on the controller (its records, alarms, trace).
    pub fn with_controller<R>(&self, f: impl FnOnce(&mut Controller) -> R) -> R {
        f(&mut lock(&self.shared.ctrl))
    }

    /// What the server noticed (refused connections, bad frames, disconnects).
    pub fn log(&self) -> Vec<String> {
        lock(&self.shared.log).clone()
    }

    /// Stops every thread and closes every socket.
    pub fn shutdown(mut self) {
        self.stop_threads();
    }

    fn stop_threads(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        lock(&self.shared.state_clients).clear();
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop_threads();
    }
}

fn run_clock(sh: &Shared, speedup: f64) {
    let dt = lock(&sh.ctrl).params().interpolation_period_s;
    let wall = Duration::from_secs_f64(dt / speedup.max(1e-6));
    let mut next = Instant::now();
    while !sh.stop.load(Ordering::SeqCst) {
        next += wall;
        let now = Instant::now();
        if next > now {
            std::thread::sleep(next - now);
        } else if now - next > Duration::from_secs(1) {
            // Far behind (a suspended process): do not try to catch up in a burst.
            next = now;
        }
        sh.tick();
    }
}

fn accept_state(sh: &Shared, l: &TcpListener) {
    while !sh.stop.load(Ordering::SeqCst) {
        match l.accept() {
            Ok((s, peer)) => {
                let mut clients = lock(&sh.state_clients);
                if clients.len() >= MAX_STATE_CLIENTS {
                    sh.note(format!("state: refused {peer} (already {MAX_STATE_CLIENTS} connections)"));
                    continue;
                }
                let ok = s.set_nonblocking(false).is_ok() && s.set_nodelay(true).is_ok() && s.set_write_timeout(Some(WRITE_TIMEOUT)).is_ok();
                if ok {
                    clients.push(s);
                }
            }
            Err(e) if e.kind() == ErrorKind::WouldBlock => std::thread::sleep(POLL),
            Err(_) => std::thread::sleep(POLL),
        }
    }
}

fn accept_motion(sh: &Arc<Shared>, l: &TcpListener) {
    let mut sessions: Vec<JoinHandle<()>> = Vec::new();
    while !sh.stop.load(Ordering::SeqCst) {
        match l.accept() {
            Ok((s, peer)) => {
                if sh.motion_busy.swap(true, Ordering::SeqCst) {
                    sh.note(format!("motion: refused {peer} (one motion connection at a time)"));
                    let _ = s.shutdown(std::net::Shutdown::Both);
                    continue;
                }
                let shc = sh.clone();
                sessions.push(std::thread::spawn(move || serve_motion(&shc, s)));
                sessions.retain(|t| !t.is_finished());
            }
            Err(_) => std::thread::sleep(POLL),
        }
    }
    for t in sessions {
        let _ = t.join();
    }
}

/// The reply to a frame the controller could not decode.
fn refusal(msg_type: i32, sub: i32) -> MotionReply {
    MotionReply { group: -1, sequence: -1, command: msg_type, result: result::INVALID, subcode: sub, data: [0.0; SLOTS] }
}

fn serve_motion(sh: &Shared, mut s: TcpStream) {
    let peer = s.peer_addr().map(|a| a.to_string()).unwrap_or_default();
    if s.set_nonblocking(false).is_err() || s.set_read_timeout(Some(READ_TIMEOUT)).is_err() || s.set_nodelay(true).is_err() {
        return;
    }
    let _ = s.set_write_timeout(Some(WRITE_TIMEOUT));
    let mut reader = FrameReader::new();
    let mut buf = [0u8; 4096];
    'conn: while !sh.stop.load(Ordering::SeqCst) {
        let n = match s.read(&mut buf) {
            Ok(0) => {
                if reader.pending() > 0 {
                    sh.note(format!("motion: {peer} closed inside a frame ({} bytes)", reader.pending()));
                }
                break;
            }
            Ok(n) => n,
            Err(e) if matches!(e.kind(), ErrorKind::WouldBlock | ErrorKind::TimedOut | ErrorKind::Interrupted) => continue,
            Err(_) => break,
        };
        reader.push(&buf[..n]);
        loop {
            let frame = match reader.next_frame() {
                Ok(Some(f)) => f,
                Ok(None) => break,
                Err(bad) => {
                    sh.note(format!("motion: {peer}: {bad}; closing"));
                    break 'conn;
                }
            };
            if frame.header.comm_type == comm::SERVICE_REPLY {
                continue;
            }
            if frame.header.msg_type == msg::PING && frame.body.is_empty() {
                if s.write_all(&ping_reply()).is_err() {
                    break 'conn;
                }
                continue;
            }
            let (reply, disconnect) = match Message::decode(frame.header.msg_type, &frame.body) {
                Ok(m) => {
                    let r = lock(&sh.ctrl).handle(&m);
                    // MotoROS closes after a DISCONNECT it could honour (whatever the group).
                    let bye = matches!(&m, Message::MotionCtrl(c) if c.command == command::DISCONNECT) && r.result == result::SUCCESS;
                    (r, bye)
                }
                Err(DecodeError::UnknownType(t)) => (refusal(t, subcode::MSGTYPE), false),
                Err(DecodeError::Size { msg_type, .. }) => (refusal(msg_type, subcode::MSGSIZE), false),
            };
            // One reply per write (its own mpSend in MotoROS).
            if s.write_all(&Message::MotionReply(reply).encode()).is_err() {
                break 'conn;
            }
            if disconnect {
                break 'conn;
            }
        }
    }
    // However the connection ended, a trajectory in progress stops.
    lock(&sh.ctrl).end_trajectory_mode();
    // Free for the next client before this one sees the close.
    sh.motion_busy.store(false, Ordering::SeqCst);
    let _ = s.shutdown(std::net::Shutdown::Both);
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Records the bytes of every write call.
    struct Writes(Vec<Vec<u8>>);

    impl Write for Writes {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.push(buf.to_vec());
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn state_messages_go_out_one_per_write() {
        use super::super::protocol::{JointFeedback, RobotStatus};
        let frames = [Message::Feedback(JointFeedback::default()).encode(), Message::RobotStatus(RobotStatus::default()).encode()];
        let mut w = Writes(Vec::new());
        assert!(write_each(&mut w, &frames));
        assert_eq!(w.0.iter().map(Vec::len).collect::<Vec<_>>(), [148, 44], "JOINT_FEEDBACK, then ROBOT_STATUS, each its own write");
        assert_eq!(w.0, frames);
    }
}
