"""Arrays are checked for dtype and shape with errors that say what was expected; layouts other
than C-contiguous are copied, not refused."""

import numpy as np
import pytest
import rust_mpc

from conftest import RRBOT_URDF, params


@pytest.fixture
def c():
    c = rust_mpc.Controller(params())
    c.configure()
    c.activate(np.zeros(4))
    return c


@pytest.mark.parametrize("dtype", [np.int64, np.float32, np.bool_, np.complex128])
def test_a_state_of_another_dtype_is_refused_naming_it(c, dtype):
    with pytest.raises(TypeError, match=r"x: expected a float64 array, got dtype"):
        c.update(np.zeros(4, dtype=dtype))
    assert c.stats()["cycles"] == 0


@pytest.mark.parametrize("shape", [(3,), (5,), (2, 2), (4, 1), ()])
def test_a_state_of_another_shape_is_refused_with_both_shapes(c, shape):
    with pytest.raises(ValueError, match=r"x: expected .*\(4,\)") as e:
        c.update(np.zeros(shape))
    assert str(shape).replace(" ", "").rstrip(")").lstrip("(") in str(e.value).replace(" ", "")
    assert c.stats()["cycles"] == 0


def test_other_argument_types_are_refused(c):
    with pytest.raises(TypeError, match="x: expected a float64 numpy array or a list of numbers, got str"):
        c.update("0 0 0 0")
    with pytest.raises(TypeError, match=r"x\[1\]: expected a number, got str"):
        c.update([0.0, "a", 0.0, 0.0])
    with pytest.raises(TypeError, match=r"x\[0\]: expected a number, got a bool"):
        c.update([True, 0.0, 0.0, 0.0])


def test_non_contiguous_and_list_states_give_the_same_command():
    xs = np.zeros((4, 3))
    xs[:, 1] = [0.1, 0.0, -0.05, 0.0]
    strided = xs[:, 1]
    assert not strided.flags.c_contiguous
    commands = []
    for x in (strided, np.ascontiguousarray(strided), strided.tolist()):
        c = rust_mpc.Controller(params())
        c.configure()
        c.activate(np.zeros(4))
        commands.append(c.update(x))
    np.testing.assert_array_equal(commands[0], commands[1])
    np.testing.assert_array_equal(commands[0], commands[2])


def test_out_must_be_float64_of_the_command_shape(c):
    with pytest.raises(ValueError, match=r"out: expected shape \(2,\), got \(3,\)"):
        c.update(np.zeros(4), out=np.zeros(3))
    with pytest.raises(TypeError):
        c.update(np.zeros(4), out=np.zeros(2, dtype=np.float32))
    read_only = np.zeros(2)
    read_only.flags.writeable = False
    with pytest.raises(ValueError, match="out: "):
        c.update(np.zeros(4), out=read_only)
    # Refused before the cycle: none ran, no command was lost.
    assert c.stats()["cycles"] == 0


def test_negative_or_non_finite_time_is_refused(c):
    with pytest.raises(ValueError, match="t: "):
        c.update(np.zeros(4), t=-1.0)
    with pytest.raises(ValueError, match="period: "):
        c.update(np.zeros(4), period=float("nan"))


def test_activation_values_are_checked(tmp_path):
    c = rust_mpc.Controller(params())
    c.configure()
    with pytest.raises(ValueError, match=r"x0: expected shape \(4,\), got \(3,\)"):
        c.activate(np.zeros(3))
    with pytest.raises(ValueError, match="outside the input limits"):
        c.activate(np.zeros(4), u=[10.0, 0.0])
    with pytest.raises(ValueError, match="not finite"):
        c.activate([np.inf, 0.0, 0.0, 0.0])
    assert c.state == "inactive"


def test_model_matrices_are_checked():
    p = params(A_data=None, B_data=None)
    c = rust_mpc.Controller(p)
    with pytest.raises(ValueError, match=r"A: expected a square matrix, got shape \(4, 3\)"):
        c.set_model(np.zeros((4, 3)), np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"B: expected shape \(4, n\), got \(3, 2\)"):
        c.set_model(np.eye(4), np.zeros((3, 2)))
    with pytest.raises(TypeError, match="A: expected a float64 array, got dtype"):
        c.set_model(np.eye(4, dtype=np.int32), np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"A\[1, 2\] is not finite"):
        a = np.eye(4)
        a[1, 2] = np.nan
        c.set_model(a, np.zeros((4, 2)))
    with pytest.raises(ValueError, match=r"c: expected shape \(4,\)"):
        c.set_model(np.eye(4), np.zeros((4, 2)), np.zeros(2))


def test_urdf_model_arguments_are_checked():
    m = rust_mpc.UrdfModel(RRBOT_URDF)
    with pytest.raises(ValueError, match=r"q: expected shape \(2,\), got \(3,\)"):
        m.mass_matrix(np.zeros(3))
    with pytest.raises(TypeError, match="qd: expected a float64 array"):
        m.bias_torques(np.zeros(2), np.zeros(2, dtype=np.int8))
    with pytest.raises(OSError):
        rust_mpc.UrdfModel("/no/such/robot.urdf")
    with pytest.raises(ValueError):
        rust_mpc.UrdfModel.from_string("<robot name='x'><link name='a'/><joint/></robot>")
