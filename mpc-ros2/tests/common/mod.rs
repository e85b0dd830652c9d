//! Shared test fixtures: a two-joint plant over DDS (through the crate's hardware bridge) and
//! the controller configuration that matches it.
#![allow(dead_code)]

pub mod process;

use mpc_controller::MpcController;
use mpc_ros2::hardware_bridge::{HardwareBridge, HardwareBridgeConfig};
use mpc_ros2::{DdsConfig, MpcNode, NodeConfig};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Controller step and plant model: two decoupled unit-inertia joints (double integrators),
/// exact ZOH discretisation at dt = 0.01 s: q⁺ = q + dt·q̇ + dt²/2·u, q̇⁺ = q̇ + dt·u.
pub const DT: f64 = 0.01;

pub fn controller_yaml() -> String {
    let h = DT * DT / 2.0;
    format!(
        "mpc_controller:
  ros__parameters:
    joints: [joint1, joint2]
    dt: {DT}
    prediction_horizon: 20
    A_data: [1, {DT}, 0, 0,  0, 1, 0, 0,  0, 0, 1, {DT},  0, 0, 0, 1]
    B_data: [{h}, 0,  {DT}, 0,  0, {h},  0, {DT}]
    Q_diag: [100, 1, 100, 1]
    R_diag: [0.1, 0.1]
    S_diag: [0.01, 0.01]
    input_lower: [-3, -3]
    input_upper: [3, 3]
    input_rate_lower: [-100, -100]
    input_rate_upper: [100, 100]
    state_lower: [-3.1, -5, -3.1, -5]
    state_upper: [3.1, 5, 3.1, 5]
    velocity_indices: [1, 3]
    terminal_cost: dare
"
    )
}

pub fn controller() -> MpcController {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(&controller_yaml(), Some("mpc_controller"))
        .unwrap();
    c
}

pub fn dds(domain: u16) -> DdsConfig {
    DdsConfig {
        domain_id: Some(domain),
        ..Default::default()
    }
}

pub fn start_node(domain: u16) -> MpcNode {
    let cfg = NodeConfig {
        dds: dds(domain),
        ..Default::default()
    };
    MpcNode::start(controller(), cfg).expect("node starts")
}

/// What the plant thread shares with the test.
#[derive(Debug, Default)]
pub struct PlantView {
    /// `[q1, qd1, q2, qd2]`.
    pub state: [f64; 4],
    /// Effort applied.
    pub effort: [f64; 2],
    pub commands_seen: u64,
    pub last_command_seq: u64,
}

/// A simulated robot: 1 kHz double-integrator steps, the newest command held between
/// arrivals (as JointGroupEffortController does), joint states published at 500 Hz.
pub struct Plant {
    pub view: Arc<Mutex<PlantView>>,
    /// Clear to stop publishing joint states (simulates a dead joint_state_broadcaster).
    pub publishing: Arc<AtomicBool>,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl Plant {
    pub fn start(domain: u16, x0: [f64; 4]) -> Self {
        let mut cfg = HardwareBridgeConfig::new(&["joint1", "joint2"]);
        cfg.dds = dds(domain);
        let mut bridge = HardwareBridge::start(cfg).expect("bridge starts");
        let view = Arc::new(Mutex::new(PlantView {
            state: x0,
            ..Default::default()
        }));
        let publishing = Arc::new(AtomicBool::new(true));
        let stop = Arc::new(AtomicBool::new(false));
        let (v, p, s) = (view.clone(), publishing.clone(), stop.clone());
        let thread = std::thread::spawn(move || {
            let h = 0.001;
            let mut x = x0;
            let mut u = [0.0; 2];
            let start = Instant::now();
            let mut k: u64 = 0;
            while !s.load(Ordering::Relaxed) {
                if let Some(cmd) = bridge.latest_command() {
                    u = [cmd.values[0], cmd.values[1]];
                    let mut g = v.lock().unwrap();
                    g.commands_seen = cmd.seq;
                    g.last_command_seq = cmd.seq;
                }
                for j in 0..2 {
                    let (q, qd) = (x[2 * j], x[2 * j + 1]);
                    x[2 * j] = q + h * qd + 0.5 * h * h * u[j];
                    x[2 * j + 1] = qd + h * u[j];
                }
                k += 1;
                if k % 2 == 0 && p.load(Ordering::Relaxed) {
                    bridge
                        .publish_joint_state(
                            Duration::from_millis(k),
                            &[x[0], x[2]],
                            &[x[1], x[3]],
                            &u,
                        )
                        .expect("publish");
                }
                {
                    let mut g = v.lock().unwrap();
                    g.state = x;
                    g.effort = u;
                }
                // Pace to the wall clock (soft real time).
                let due = start + Duration::from_micros(1000 * k);
                if let Some(d) = due.checked_duration_since(Instant::now()) {
                    std::thread::sleep(d);
                }
            }
        });
        Self {
            view,
            publishing,
            stop,
            thread: Some(thread),
        }
    }

    pub fn state(&self) -> [f64; 4] {
        self.view.lock().unwrap().state
    }

    pub fn effort(&self) -> [f64; 2] {
        self.view.lock().unwrap().effort
    }

    pub fn commands_seen(&self) -> u64 {
        self.view.lock().unwrap().commands_seen
    }
}

impl Drop for Plant {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

/// Polls `f` every 10 ms until it returns `Some` or `timeout` passes.
pub fn eventually<T>(timeout: Duration, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    let end = Instant::now() + timeout;
    loop {
        if let Some(v) = f() {
            return Some(v);
        }
        if Instant::now() >= end {
            return None;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}
