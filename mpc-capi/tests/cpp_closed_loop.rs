//! The C++ test program `tests/cpp/closed_loop.cpp`, compiled with the system `g++ -std=c++17
//! -Wall -Wextra -Werror` against the static library, drives the RRBot closed loop through the
//! C ABI (it checks the lifecycle, the failure paths and that no heap operation happens in any
//! update, counting malloc/free on the C side). Its trace — every state it fed and every
//! command it got, as exact hexadecimal floats — is then replayed here into the Rust
//! controller, which must produce the same commands bit for bit.

use mpc_capi::{urdf_prediction_model, UrdfModelSource};
use mpc_config::params::ParamValue;
use mpc_controller::{LoanedInterfaces, MpcController};
use std::process::Command;
use std::time::Duration;

mod common;
use common::{build_program, gxx_available, scratch_dir, workspace};

const PERIOD: Duration = Duration::from_millis(1);

fn hex_float(s: &str) -> f64 {
    // C's %a: [-]0x1.<hex>p<exp>, or 0x0p+0, inf, nan.
    let (neg, s) = s.strip_prefix('-').map_or((false, s), |r| (true, r));
    let v = if let Some(body) = s.strip_prefix("0x") {
        let (mantissa, exp) = body.split_once('p').expect("exponent");
        let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        let mut m = u64::from_str_radix(int, 16).expect("integer part") as f64;
        let mut scale = 1.0 / 16.0;
        for c in frac.chars() {
            m += c.to_digit(16).expect("hex digit") as f64 * scale;
            scale /= 16.0;
        }
        m * 2f64.powi(exp.parse::<i32>().expect("exponent value"))
    } else {
        s.parse::<f64>().expect("inf or nan")
    };
    if neg {
        -v
    } else {
        v
    }
}

/// The controller the C++ program drove, built the same way in Rust.
fn rust_controller(yaml: &str, urdf: &str) -> MpcController {
    let mut c = MpcController::new();
    c.on_init().unwrap();
    c.load_parameters_yaml(yaml, Some("mpc_controller"))
        .unwrap();
    let joints = match c.get_parameter("joints") {
        Some(ParamValue::StringArray(j)) => j,
        other => panic!("joints: {other:?}"),
    };
    let Some(ParamValue::Double(dt)) = c.get_parameter("dt") else {
        panic!("dt")
    };
    let source = UrdfModelSource {
        urdf: urdf.to_string(),
        linearize_at: Vec::new(),
    };
    let model = urdf_prediction_model(&source, &joints, dt).unwrap();
    c.set_model(Box::new(model)).unwrap();
    c.set_expected_period(PERIOD).unwrap();
    c.on_configure().unwrap();
    c
}

fn values(fields: &[&str]) -> Vec<f64> {
    fields.iter().map(|s| hex_float(s)).collect()
}

/// Replays the trace into the Rust controller; returns how many commands matched.
fn replay(trace: &str, c: &mut MpcController) -> usize {
    let params = c.parameter_handle();
    let reference = c.reference_writer();
    let mut x: Vec<f64> = Vec::new();
    let mut u = [0.0; 2];
    let mut matched = 0;
    for line in trace.lines() {
        let fields: Vec<&str> = line.split_whitespace().collect();
        match fields.as_slice() {
            ["R", _, v @ ..] => reference.write(&values(v)).unwrap(),
            ["P", _, name, v @ ..] => params
                .set(name, ParamValue::DoubleArray(values(v)))
                .unwrap(),
            ["S", k, v @ ..] => {
                x = values(v);
                if *k == "0" {
                    c.on_activate(&x, Some(&[0.0, 0.0])).unwrap();
                }
            }
            ["U", k, v @ ..] => {
                let io = LoanedInterfaces {
                    state: &x,
                    command: &mut u,
                };
                c.try_update(Duration::ZERO, PERIOD, io).unwrap();
                let cpp = values(v);
                for j in 0..2 {
                    assert_eq!(
                        u[j].to_bits(),
                        cpp[j].to_bits(),
                        "cycle {k}, command {j}: Rust {} vs C ABI {}",
                        u[j],
                        cpp[j]
                    );
                }
                matched += 1;
            }
            _ => panic!("unexpected trace line {line:?}"),
        }
    }
    matched
}

#[test]
fn cpp_program_drives_the_closed_loop_and_matches_the_rust_controller_bit_for_bit() {
    if !gxx_available() {
        return;
    }
    let dir = scratch_dir("cpp");
    let exe = build_program("closed_loop", &dir);
    let yaml_path = workspace().join("rrbot/config/tracking.yaml");
    let urdf_path = workspace().join("rrbot/description/rrbot.urdf");
    let trace_path = dir.join("trace.txt");
    let out = Command::new(&exe)
        .arg(&yaml_path)
        .arg(&urdf_path)
        .arg(&trace_path)
        .output()
        .expect("run the C++ program");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        out.status.success(),
        "C++ program failed:\n{stdout}\n{stderr}"
    );
    assert!(stdout.contains(" 0 failed"), "{stdout}");
    println!("{stdout}");

    let yaml = std::fs::read_to_string(&yaml_path).unwrap();
    let urdf = std::fs::read_to_string(&urdf_path).unwrap();
    let trace = std::fs::read_to_string(&trace_path).unwrap();
    let mut c = rust_controller(&yaml, &urdf);
    let matched = replay(&trace, &mut c);
    assert_eq!(matched, 3000, "every cycle of the C++ run was replayed");
    std::fs::remove_dir_all(&dir).ok();
}
