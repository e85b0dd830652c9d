"""A MuJoCo simulation of an arm from example-robot-data (the UR5 by default) controlled by
rust_mpc at 1 kHz: MuJoCo (PyPI `mujoco`) integrates the arm from its URDF (meshes dropped: the
dynamics need only the inertias), rust_mpc.Controller computes the joint efforts every
millisecond from the measured state, with the prediction model from the same URDF (linearised
at the start pose, N = 20 steps of dt = 10 ms, `set_expected_period(0.001)`) and the weights and
limits of mpc-sim's arm defaults (docs/simulator.md), tracking a 0.25 Hz sine of 0.3 rad on
every joint with the full reference preview. Before the loop it checks MuJoCo's mass matrix and
bias forces against rust_mpc.UrdfModel's at a random state (two independent implementations).

    pip install ./python mujoco && pip install --no-deps example-robot-data
    python3 examples/python/mujoco_arm.py [--robot ur_description/urdf/ur5_robot.urdf] [--duration 4]
        [--out mujoco_arm.png]

The robots folder is found in the Python environment (example-robot-data's files) or taken from
EXAMPLE_ROBOT_DATA_ROBOTS. Prints the tracking error, the cycles solved and the time per
update(); plots with matplotlib when it is installed.
"""

import argparse
import os
import pathlib
import re
import sysconfig
import time
import xml.etree.ElementTree as ET

import numpy as np
import rust_mpc

RATE, DT, HORIZON, AMPLITUDE, FREQUENCY = 1000.0, 0.01, 20, 0.3, 0.25


def robots_dir() -> pathlib.Path:
    env = os.environ.get("EXAMPLE_ROBOT_DATA_ROBOTS")
    if env:
        return pathlib.Path(env)
    return pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"


def mujoco_model(urdf_text: str):
    """The arm in MuJoCo from its URDF, without meshes (visuals and collisions dropped)."""
    import mujoco

    text = re.sub(r"<(visual|collision)\b.*?</\1>", "", urdf_text, flags=re.S)
    model = mujoco.MjModel.from_xml_string(text)
    model.opt.timestep = 1.0 / RATE
    return model


def limits(urdf_text: str, joints):
    """Per joint: (effort, velocity, lower, upper) from the URDF's <limit>."""
    root = ET.fromstring(urdf_text)
    out = {}
    for j in root.iter("joint"):
        lim = j.find("limit")
        if j.get("name") in joints and lim is not None:
            out[j.get("name")] = tuple(float(lim.get(k, "nan")) for k in ("effort", "velocity", "lower", "upper"))
    return [out[name] for name in joints]


def controller_parameters(joints, lim):
    """mpc-sim's arm defaults: Q = (1e5, 10) per joint, R = 1/tau_max^2, S = 10/tau_max^2,
    P_N = 10 Q, efforts +-tau_max, rate +-100 tau_max /s, positions hard at the URDF limits,
    velocities soft at the URDF velocity limits."""
    tau = np.array([l[0] for l in lim])
    vel = np.array([l[1] for l in lim])
    lo, hi = np.array([l[2] for l in lim]), np.array([l[3] for l in lim])
    inter = lambda a, b: np.column_stack([a, b]).ravel().tolist()  # noqa: E731
    return {
        "joints": list(joints), "dt": DT, "prediction_horizon": HORIZON, "solver": "riccati",
        "Q_diag": [1e5, 10.0] * len(joints), "R_diag": (1 / tau**2).tolist(), "S_diag": (10 / tau**2).tolist(),
        "terminal_cost": "scaled_q", "terminal_cost_scale": 10.0,
        "input_lower": (-tau).tolist(), "input_upper": tau.tolist(),
        "input_rate_lower": (-100 * tau).tolist(), "input_rate_upper": (100 * tau).tolist(),
        "state_lower": inter(lo, -vel), "state_upper": inter(hi, vel),
        "velocity_indices": list(range(1, 2 * len(joints), 2)),
    }


def check_dynamics(mj, ours):
    """The largest difference of MuJoCo's mass matrix and bias forces from UrdfModel's."""
    import mujoco

    rng = np.random.default_rng(3)
    data = mujoco.MjData(mj)
    q, qd = rng.uniform(-1.5, 1.5, mj.nv), rng.uniform(-1, 1, mj.nv)
    data.qpos[:], data.qvel[:] = q, qd
    mujoco.mj_forward(mj, data)
    m = np.zeros((mj.nv, mj.nv))
    mujoco.mj_fullM(mj, data, m)
    return np.max(np.abs(m - ours.mass_matrix(q))), np.max(np.abs(data.qfrc_bias - ours.bias_torques(q, qd)))


def reference(q0, t):
    """[q, qd] per joint, interleaved, at time t."""
    w = 2 * np.pi * FREQUENCY
    q, qd = q0 + AMPLITUDE * np.sin(w * t), np.full_like(q0, AMPLITUDE * w * np.cos(w * t))
    return np.column_stack([q, qd]).ravel()


def run(urdf: pathlib.Path, duration: float):
    import mujoco

    text = urdf.read_text()
    ours = rust_mpc.UrdfModel(urdf)
    joints = ours.joint_names
    mj = mujoco_model(text)
    assert [mj.joint(i).name for i in range(mj.njnt)] == joints, "MuJoCo's joints are the URDF chain's"
    dm, db = check_dynamics(mj, ours)
    print(f"MuJoCo vs rust_mpc.UrdfModel: mass matrix {dm:.1e}, bias forces {db:.1e} (largest difference)")
    lim = limits(text, joints)
    lo, hi = np.array([l[2] for l in lim]), np.array([l[3] for l in lim])
    q0 = np.where(np.isfinite(lo + hi), (lo + hi) / 2, 0.0)
    c = rust_mpc.Controller(controller_parameters(joints, lim))
    c.set_urdf(urdf, linearize_at=q0)
    c.set_expected_period(1.0 / RATE)
    c.configure()
    data = mujoco.MjData(mj)
    data.qpos[:] = q0
    n = len(joints)
    x, u = np.zeros(2 * n), ours.gravity_torques(q0)
    x[0::2] = q0
    c.activate(x, u)
    log = {"t": [], "q": [], "r": [], "u": [], "us": []}
    for k in range(int(round(duration * RATE))):
        t = k / RATE
        x[0::2], x[1::2] = data.qpos, data.qvel
        # The preview r_1 ... r_N at t + T, t + T + dt, ... (the prediction grid).
        c.set_reference(np.array([reference(q0, t + 1.0 / RATE + i * DT) for i in range(HORIZON)]))
        t0 = time.perf_counter_ns()
        c.update(x, t=t, out=u)
        log["us"].append((time.perf_counter_ns() - t0) * 1e-3)
        data.qfrc_applied[:] = u
        mujoco.mj_step(mj, data)
        log["t"].append(t)
        log["q"].append(x[0::2].copy())
        log["r"].append(reference(q0, t)[0::2])
        log["u"].append(u.copy())
    return joints, {k: np.array(v) for k, v in log.items()}, c.stats()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--robot", default="ur_description/urdf/ur5_robot.urdf", help="URDF, relative to the robots folder")
    parser.add_argument("--duration", type=float, default=4.0, help="seconds of simulated time")
    parser.add_argument("--out", default="mujoco_arm.png", help="the plot (needs matplotlib)")
    args = parser.parse_args()
    urdf = robots_dir() / args.robot
    if not urdf.exists():
        raise SystemExit(f"{urdf} not found: pip install --no-deps example-robot-data (or set EXAMPLE_ROBOT_DATA_ROBOTS)")
    joints, log, stats = run(urdf, args.duration)
    rms = np.sqrt(np.mean((log["q"] - log["r"]) ** 2))
    print(f"{stats['cycles']} cycles at {RATE:.0f} Hz, {stats['optimal']} optimal, {stats['deadline_misses']} deadline misses")
    print(f"position RMS error (all joints, same instant): {rms:.5f} rad")
    print(f"update() from Python: median {np.median(log['us']):.0f} us")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed (pip install matplotlib): no plot")
        return
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
    for j, name in enumerate(joints):
        top.plot(log["t"], log["q"][:, j] - log["r"][:, j], label=name)
        bottom.plot(log["t"], log["u"][:, j], label=name)
    top.set_ylabel("position error, rad")
    bottom.set_ylabel("effort, N m")
    bottom.set_xlabel("s")
    top.legend(fontsize="small")
    fig.suptitle(f"{urdf.stem} in MuJoCo, rust_mpc at {RATE:.0f} Hz")
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
