"""The RRBot closed loop from Python: the upright two-link arm (rrbot/description/rrbot.urdf),
simulated here with rust_mpc.UrdfModel's forward dynamics (RK4 at 1 kHz, efforts saturated at the
URDF's 3 N m), controlled at 100 Hz by rust_mpc.Controller with the `tracking` scenario's
parameters (rrbot/config/tracking.yaml) and the prediction model from the same URDF, tracking a
0.05 rad, 0.5 Hz sine with a full reference preview. Plots the joints, the reference and the
efforts (matplotlib, `pip install matplotlib`) to rrbot.png, or prints the tracking error without
it.

    pip install ./python && python3 examples/python/rrbot.py [--duration 5] [--out rrbot.png]
"""

import argparse
import pathlib

import numpy as np
import rust_mpc

REPO = pathlib.Path(__file__).resolve().parents[2]
URDF = REPO / "rrbot" / "description" / "rrbot.urdf"
CONFIG = REPO / "rrbot" / "config" / "tracking.yaml"
DT, PHYSICS_STEPS, AMPLITUDE, FREQUENCY, EFFORT_LIMIT = 0.01, 10, 0.05, 0.5, 3.0


def sine(t):
    """The reference state [q1, qd1, q2, qd2] at time t (both joints the same sine)."""
    w = 2 * np.pi * FREQUENCY
    q, qd = AMPLITUDE * np.sin(w * t), AMPLITUDE * w * np.cos(w * t)
    return np.array([q, qd, q, qd])


def rk4(model, x, tau, h):
    """One RK4 step of the arm's state [q1, qd1, q2, qd2] under the efforts tau."""

    def f(x):
        q, qd = x[0::2], x[1::2]
        out = np.empty(4)
        out[0::2], out[1::2] = qd, model.forward_dynamics(q, qd, tau)
        return out

    k1 = f(x)
    k2 = f(x + h / 2 * k1)
    k3 = f(x + h / 2 * k2)
    k4 = f(x + h * k3)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def run(duration):
    plant = rust_mpc.UrdfModel(URDF)
    c = rust_mpc.Controller.from_yaml(CONFIG, controller_name="mpc_controller")
    c.set_urdf(URDF)
    c.configure()
    nx, nu, horizon = c.dims
    x = np.zeros(nx)
    c.activate(x)
    u = np.zeros(nu)
    log = {"t": [], "x": [], "r": [], "u": []}
    for k in range(int(round(duration / DT))):
        t = k * DT
        # The preview r_1 ... r_N at t + DT, t + 2 DT, ... (the prediction grid at 1/dt).
        c.set_reference(np.array([sine(t + (i + 1) * DT) for i in range(horizon)]))
        c.update(x, t=t, out=u)
        for _ in range(PHYSICS_STEPS):
            x = rk4(plant, x, np.clip(u, -EFFORT_LIMIT, EFFORT_LIMIT), DT / PHYSICS_STEPS)
        log["t"].append(t)
        log["x"].append(x.copy())
        log["r"].append(sine(t + DT))
        log["u"].append(u.copy())
    return {k: np.array(v) for k, v in log.items()}, c.stats()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="seconds of simulated time")
    parser.add_argument("--out", default="rrbot.png", help="the plot (needs matplotlib)")
    args = parser.parse_args()
    log, stats = run(args.duration)
    error = log["x"][:, 0::2] - log["r"][:, 0::2]
    rms = np.sqrt(np.mean(error**2, axis=0))
    print(f"{stats['cycles']} cycles, {stats['optimal']} optimal; position RMS error {rms} rad")
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib is not installed (pip install matplotlib): no plot")
        return
    fig, (top, bottom) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
    for j in range(2):
        top.plot(log["t"], log["x"][:, 2 * j], label=f"q{j + 1}")
        top.plot(log["t"], log["r"][:, 2 * j], "--", label=f"reference {j + 1}")
        bottom.plot(log["t"], log["u"][:, j], label=f"effort {j + 1}")
    top.set_ylabel("rad")
    bottom.set_ylabel("N m")
    bottom.set_xlabel("s")
    top.legend()
    bottom.legend()
    fig.suptitle("RRBot, rust_mpc from Python")
    fig.savefig(args.out, dpi=100)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
