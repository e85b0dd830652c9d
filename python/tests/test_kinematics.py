"""rust_mpc.UrdfModel's kinematics against Pinocchio (PyPI `pin`), an independent rigid-body
library: every link frame's placement, Jacobian (world-aligned and local axes), velocity and
classical acceleration, on the RRBot and on the UR5 of example-robot-data (its files only);
an unknown frame or reference is refused naming it."""

import sysconfig
import pathlib

import numpy as np
import pytest
import rust_mpc

from conftest import RRBOT_URDF, in_ci, require_module

ROBOTS_DIR = pathlib.Path(sysconfig.get_paths()["purelib"]) / "cmeel.prefix/share/example-robot-data/robots"
UR5 = ROBOTS_DIR / "ur_description/urdf/ur5_robot.urdf"


def urdf_path(path: pathlib.Path) -> pathlib.Path:
    if not path.exists():
        install = "python3 -m pip install --no-deps example-robot-data"
        if in_ci():
            pytest.fail(f"{path} is missing; a reference is required in CI, install with: {install}")
        pytest.skip(f"SKIPPED: {path} is missing; install with: {install}")
    return path


class Pin:
    """Pinocchio on the same URDF, with our joint coordinates mapped onto its configuration
    (a continuous joint is (cos, sin) there)."""

    def __init__(self, pin, path, ours):
        self.pin = pin
        self.model = pin.buildModelFromUrdf(str(path))
        self.data = self.model.createData()
        ids = [self.model.getJointId(name) for name in ours.joint_names]
        assert all(i < self.model.njoints for i in ids)
        self.joints = [self.model.joints[i] for i in ids]
        assert self.model.nv == ours.dof

    def q(self, q):
        out = self.pin.neutral(self.model)
        for j, qi in zip(self.joints, q):
            if j.nq == 2:
                out[j.idx_q : j.idx_q + 2] = [np.cos(qi), np.sin(qi)]
            else:
                out[j.idx_q] = qi
        return out

    def v(self, v):
        out = np.zeros(self.model.nv)
        for j, vi in zip(self.joints, v):
            out[j.idx_v] = vi
        return out

    def run(self, q, qd, qdd):
        pin = self.pin
        pin.forwardKinematics(self.model, self.data, self.q(q), self.v(qd), self.v(qdd))
        pin.updateFramePlacements(self.model, self.data)
        pin.computeJointJacobians(self.model, self.data, self.q(q))

    def frame(self, name):
        fid = self.model.getFrameId(name, self.pin.FrameType.BODY)
        assert fid < self.model.nframes, name
        return fid

    def columns(self, m):
        """Pinocchio's velocity columns in our joint order."""
        return np.column_stack([m[:, j.idx_v] for j in self.joints])


@pytest.fixture(scope="module")
def pin():
    return require_module("pinocchio", "python3 -m pip install pin")


@pytest.mark.parametrize("path", [RRBOT_URDF, UR5], ids=["rrbot", "ur5"])
def test_every_frame_agrees_with_pinocchio(pin, path):
    ours = rust_mpc.UrdfModel(urdf_path(path))
    ref = Pin(pin, path, ours)
    lwa, local = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED, pin.ReferenceFrame.LOCAL
    rng = np.random.default_rng(7)
    n = ours.dof
    assert len(ours.frame_names) > n
    for _ in range(3):
        q, qd, qdd = rng.uniform(-2, 2, n), rng.uniform(-1.5, 1.5, n), rng.uniform(-3, 3, n)
        ref.run(q, qd, qdd)
        for name in ours.frame_names:
            fid = ref.frame(name)
            rotation, position = ours.frame_placement(name, q)
            placement = ref.data.oMf[fid]
            np.testing.assert_allclose(rotation, placement.rotation, atol=1e-12, err_msg=name)
            np.testing.assert_allclose(position, placement.translation, atol=1e-12, err_msg=name)
            for axes, rf in (("local_world_aligned", lwa), ("local", local)):
                jac = ours.frame_jacobian(name, q, reference=axes)
                jac_pin = ref.columns(pin.getFrameJacobian(ref.model, ref.data, fid, rf))
                np.testing.assert_allclose(jac, jac_pin, atol=1e-12, err_msg=f"{name} {axes}")
                v = ours.frame_velocity(name, q, qd, reference=axes)
                np.testing.assert_allclose(v, pin.getFrameVelocity(ref.model, ref.data, fid, rf).vector, atol=1e-11)
                np.testing.assert_allclose(v, jac @ qd, atol=1e-11)
                a = ours.frame_acceleration(name, q, qd, qdd, reference=axes)
                a_pin = pin.getFrameClassicalAcceleration(ref.model, ref.data, fid, rf).vector
                np.testing.assert_allclose(a, a_pin, atol=1e-10, err_msg=f"{name} {axes}")


def test_acceleration_without_qdd_is_the_jacobians_rate_times_qd(pin):
    ours = rust_mpc.UrdfModel(RRBOT_URDF)
    ref = Pin(pin, RRBOT_URDF, ours)
    q, qd = np.array([0.4, -0.9]), np.array([1.1, -0.6])
    ref.run(q, qd, np.zeros(2))
    fid = ref.frame("tool_link")
    expected = pin.getFrameClassicalAcceleration(ref.model, ref.data, fid, pin.ReferenceFrame.LOCAL_WORLD_ALIGNED).vector
    np.testing.assert_allclose(ours.frame_acceleration("tool_link", q, qd), expected, atol=1e-12)


def test_an_unknown_frame_is_refused_naming_it_and_the_nearest_links():
    ours = rust_mpc.UrdfModel(RRBOT_URDF)
    for call in (
        lambda: ours.frame_placement("tool", [0.0, 0.0]),
        lambda: ours.frame_jacobian("tool", [0.0, 0.0]),
        lambda: ours.frame_velocity("tool", [0.0, 0.0], [0.0, 0.0]),
        lambda: ours.frame_acceleration("tool", [0.0, 0.0], [0.0, 0.0]),
    ):
        with pytest.raises(ValueError) as e:
            call()
        assert "`tool`" in str(e.value) and "tool_link" in str(e.value)


def test_bad_arguments_are_refused():
    ours = rust_mpc.UrdfModel(RRBOT_URDF)
    with pytest.raises(ValueError, match="reference"):
        ours.frame_jacobian("tool_link", [0.0, 0.0], reference="world")
    with pytest.raises(ValueError, match="q"):
        ours.frame_placement("tool_link", [0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match="qd"):
        ours.frame_velocity("tool_link", [0.0, 0.0], [0.0])
    with pytest.raises(ValueError, match="finite"):
        ours.frame_placement("tool_link", [np.nan, 0.0])
    with pytest.raises(TypeError, match="float64"):
        ours.frame_jacobian("tool_link", np.zeros(2, dtype=np.float32))
