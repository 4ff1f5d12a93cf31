//! `reachgrasp controller serve`: the simulated controller as a standalone service for any
//! MotoROS client, until SIGINT/SIGTERM, `--seconds` of wall time, or (in step mode) `quit`
//! on stdin. Step mode reads one command per line from stdin: `step <seconds>`, `feedback`
//! (to the next state message), `status`, `quit`; each answers one line on stdout.

use std::io::BufRead;
use std::net::IpAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use super::controller::Controller;
use super::server::{ClockMode, Server, ServerConfig};
use super::world::{PhysicalWorld, SceneWorld};
use crate::base::{Error, InputError, Layout, Result};
use crate::grasp::object::GraspObject;
use crate::robot::SerialChain;
use crate::world::scene::SceneFile;

/// Options of `controller serve`.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// Bind address.
    pub bind: IpAddr,
    /// Motion port.
    pub motion_port: u16,
    /// State port.
    pub state_port: u16,
    /// Robot name (experiments/robots/<name>.toml).
    pub robot: String,
    /// Simulated seconds per wall second (real-time clock).
    pub speedup: f64,
    /// Step mode (commands on stdin).
    pub step: bool,
    /// A scene to check contacts against (and its q_init as the start).
    pub scene: Option<String>,
    /// The target object the gripper reaches for in that scene.
    pub target: Option<String>,
    /// Stop after this many wall seconds.
    pub seconds: Option<f64>,
}

static STOP: AtomicBool = AtomicBool::new(false);

#[cfg(unix)]
extern "C" fn on_signal(_: libc::c_int) {
    STOP.store(true, Ordering::SeqCst);
}

/// SIGINT and SIGTERM end the service cleanly (elsewhere the process just ends).
fn stop_on_signals() {
    #[cfg(unix)]
    // SAFETY: the handler only stores to an atomic.
    unsafe {
        libc::signal(libc::SIGINT, on_signal as *const () as libc::sighandler_t);
        libc::signal(libc::SIGTERM, on_signal as *const () as libc::sighandler_t);
    }
}

/// Builds the controller the options describe.
pub fn build(layout: &Layout, o: &ServeOptions) -> Result<Controller> {
    let mut arm = SerialChain::by_name(layout, &o.robot)?;
    let Some(scene_name) = &o.scene else {
        if o.target.is_some() {
            return Err(InputError::flag("--target", "needs --scene").into());
        }
        let q = vec![0.0; arm.dof()];
        return Ok(Controller::new(&arm, &q, None));
    };
    let path = layout.scene(scene_name);
    let scene = SceneFile::read(&path)?;
    let mut world_target = None;
    if let Some(t) = &o.target {
        let ti =
            scene.targets.iter().position(|x| &x.name == t).ok_or_else(|| InputError::flag("--target", format!("scene `{scene_name}` has no target `{t}`")))?;
        let obj_name = scene.targets[ti].object.clone().ok_or_else(|| InputError::new(&path, format!("targets.{t}.object"), "names no object model"))?;
        let obj = GraspObject::load(layout, &obj_name)?;
        arm.tool = obj.gripper.tool_transform();
        world_target = Some((ti, obj));
    }
    arm.base = crate::robot::pose(scene.robot_base, [0.0; 3]);
    let world = SceneWorld::new(&scene, &path, arm.clone(), world_target.as_ref().map(|(i, o)| (*i, o)))?;
    if scene.q_init_deg.len() != arm.dof() {
        return Err(InputError::new(&path, "q_init_deg", format!("has {} values for a {}-joint arm", scene.q_init_deg.len(), arm.dof())).into());
    }
    Ok(Controller::new(&arm, &scene.q_init_deg, Some(Box::new(world) as Box<dyn PhysicalWorld>)))
}

/// Serves until stopped; returns what happened (alarms, refused connections, bad frames).
pub fn serve(layout: &Layout, o: &ServeOptions) -> Result<String> {
    if !(o.speedup.is_finite() && o.speedup > 0.0) {
        return Err(InputError::flag("--speedup", format!("must be a positive number, got {}", o.speedup)).into());
    }
    let ctrl = build(layout, o)?;
    let clock = if o.step { ClockMode::Step } else { ClockMode::RealTime { speedup: o.speedup } };
    let cfg = ServerConfig { bind: o.bind, motion_port: o.motion_port, state_port: o.state_port, clock };
    let server = Server::start(ctrl, &cfg).map_err(|e| -> Error {
        let what = format!("cannot listen on {}:{}/{}: {e}", o.bind, o.motion_port, o.state_port);
        match e.kind() {
            // A port another program holds, or one this user may not bind: move it with the flags.
            std::io::ErrorKind::AddrInUse | std::io::ErrorKind::PermissionDenied | std::io::ErrorKind::AddrNotAvailable => crate::base::InputError::flag(
                "--motion-port/--state-port",
                format!("{what} (choose free ports with --motion-port and --state-port, or another --bind)"),
            )
            .into(),
            _ => Error::failed(what),
        }
    })?;
    stop_on_signals();
    eprintln!(
        "controller `{}`: motion {} state {} ({})",
        o.robot,
        server.motion_addr(),
        server.state_addr(),
        if o.step { "step mode: commands on stdin".to_string() } else { format!("{}x real time", o.speedup) }
    );
    let started = Instant::now();
    let expired = || o.seconds.is_some_and(|s| started.elapsed().as_secs_f64() >= s);
    if o.step {
        let stdin = std::io::stdin();
        for line in stdin.lock().lines() {
            let Ok(line) = line else { break };
            let words: Vec<&str> = line.split_whitespace().collect();
            match words.as_slice() {
                ["step", s] => match s.parse::<f64>() {
                    Ok(v) if v.is_finite() && v >= 0.0 => server.advance(v),
                    _ => {
                        println!("error: step needs a number of seconds");
                        continue;
                    }
                },
                ["feedback"] => server.advance_to_feedback(),
                ["status"] => {}
                ["quit"] => break,
                [] => continue,
                _ => {
                    println!("error: commands are `step <seconds>`, `feedback`, `status`, `quit`");
                    continue;
                }
            }
            let (t, st) = server.with_controller(|c| (c.time_s(), c.status()));
            println!("time {t:.3} in_motion {} in_error {} error_code {}", st.in_motion, st.in_error, st.error_code);
            if STOP.load(Ordering::SeqCst) || expired() {
                break;
            }
        }
    } else {
        while !STOP.load(Ordering::SeqCst) && !expired() {
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    let mut out = String::new();
    let (t, alarms) = server.with_controller(|c| (c.time_s(), c.alarms().to_vec()));
    out += &format!("stopped at simulated time {t:.3} s\n");
    for a in alarms {
        out += &format!("alarm {} at {:.3} s: {}\n", a.code, a.time_s, a.text);
    }
    for l in server.log() {
        out += &format!("{l}\n");
    }
    server.shutdown();
    Ok(out)
}
