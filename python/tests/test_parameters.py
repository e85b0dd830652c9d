"""Every parameter error surfaces as rust_mpc.ParameterError (a ValueError) naming its field, the
same from a dict as from the YAML file (one parameter table, one validation)."""

import numpy as np
import pytest
import rust_mpc

from conftest import params, yaml_text

TABLE = rust_mpc.parameter_table()

# A value of the wrong type for each declared type.
WRONG_TYPE = {
    "bool": "yes",
    "integer": "ten",
    "double": "fast",
    "string": 3,
    "integer[]": ["a", "b"],
    "double[]": ["a", "b"],
    "string[]": [1.5, 2.5],
}


def configure_dict(p):
    rust_mpc.Controller(p).configure()


def configure_yaml(p, tmp_path):
    path = tmp_path / "controller.yaml"
    path.write_text(yaml_text(p))
    rust_mpc.Controller.from_yaml(path).configure()


def test_the_table_is_the_controllers():
    names = [d["name"] for d in TABLE]
    assert len(names) == len(set(names)) > 50
    assert {"Q_diag", "R_diag", "solver", "joints", "A_data"} <= set(names)
    live = {d["name"] for d in TABLE if d["live"]}
    assert {"Q_diag", "R_diag", "S_diag"} <= live
    c = rust_mpc.Controller()
    for d in TABLE:
        if d["default"] is not None:
            assert d["name"] in c.parameters()


@pytest.mark.parametrize("entry", TABLE, ids=lambda d: d["name"])
def test_a_value_of_the_wrong_type_names_the_parameter(entry, tmp_path):
    name, bad = entry["name"], WRONG_TYPE[entry["type"]]
    with pytest.raises(rust_mpc.ParameterError) as from_dict:
        rust_mpc.Controller({name: bad})
    assert isinstance(from_dict.value, ValueError)
    assert from_dict.value.parameter == name
    path = tmp_path / "c.yaml"
    path.write_text(yaml_text({name: bad}))
    with pytest.raises(rust_mpc.ParameterError) as from_yaml:
        rust_mpc.Controller.from_yaml(path)
    assert from_yaml.value.parameter == name


def test_an_unknown_parameter_is_named(tmp_path):
    with pytest.raises(rust_mpc.ParameterError) as e:
        rust_mpc.Controller({"Q_diagonal": [1.0]})
    assert e.value.parameter == "Q_diagonal"
    path = tmp_path / "c.yaml"
    path.write_text("Q_diagonal: [1.0]\n")
    with pytest.raises(rust_mpc.ParameterError) as e:
        rust_mpc.Controller.from_yaml(path)
    assert e.value.parameter == "Q_diagonal"


# (overrides, the parameter the error must name): one case per validation rule, covering
# every parameter family (sizes, weights, bounds, rates, soft rows, outputs, general rows,
# terminal terms, solver settings, timing, estimator).
INVALID = [
    ({"Q_diag": None}, "Q_diag"),
    ({"R_diag": None}, "R_diag"),
    ({"input_lower": None}, "input_lower"),
    ({"input_upper": None}, "input_upper"),
    ({"Q_diag": [1.0, -1.0, 1.0, 1.0]}, "Q_diag[1]"),
    ({"R_diag": [0.01, -0.02]}, "R_diag[1]"),
    ({"S_diag": [0.1]}, "S_diag"),
    ({"prediction_horizon": 0}, "prediction_horizon"),
    ({"dt": 0.0}, "dt"),
    ({"dt": -0.01}, "dt"),
    ({"A_data": np.zeros(15)}, "A_data"),
    ({"B_data": np.zeros(7)}, "B_data"),
    ({"c_data": [0.0]}, "c_data"),
    ({"input_lower": [5.0, -3.0]}, "input_lower[0]"),
    ({"input_lower": [-4.0]}, "input_lower"),
    ({"state_lower": [-1.0, -2.0, -1.0]}, "state_lower"),
    ({"state_lower": [2.0, -2.0, -1.0, -2.0]}, "state_lower[0]"),
    ({"input_rate_lower": [1.0, -200.0]}, "input_rate_lower[0]"),
    ({"velocity_indices": [7]}, "velocity_indices[0]"),
    ({"slack_rho_2": -1.0}, "slack_rho_2"),
    ({"joints": ["j1"]}, "joints"),
    ({"joints": ["j1", "j1"]}, "joints[1]"),
    ({"solver": "not a name!"}, "solver"),
    ({"formulation": "dense"}, "formulation"),
    ({"terminal_cost": "infinite"}, "terminal_cost"),
    ({"prediction_model": "learned"}, "prediction_model"),
    ({"max_iterations": 0}, "max_iterations"),
    ({"abs_tol": -1.0}, "abs_tol"),
    ({"C_data": [1.0, 0.0, 0.0]}, "C_data"),
    ({"G_data": [1.0, 0.0, 0.0, 0.0], "constraint_lower": [1.0], "constraint_upper": [0.0]}, "constraint_lower"),
    ({"terminal_G_data": [1.0, 0.0, 0.0]}, "terminal_G_data"),
    # The initial state outside a hard bound: the bound it violates is named.
    ({"initial_state": [5.0, 0.0, 0.0, 0.0]}, "state_lower[0]"),
    ({"estimator": "particle"}, "estimator"),
    ({"estimator": "kalman", "estimator_measurement_noise": [1.0]}, "estimator_measurement_noise"),
    ({"max_solver_memory_mb": 0}, "max_solver_memory_mb"),
]


@pytest.mark.parametrize("overrides,field", INVALID, ids=[f for _, f in INVALID])
def test_an_invalid_configuration_names_the_parameter(overrides, field, tmp_path):
    p = params(**overrides)
    with pytest.raises(rust_mpc.ParameterError) as from_dict:
        configure_dict(p)
    assert from_dict.value.parameter == field, str(from_dict.value)
    with pytest.raises(rust_mpc.ParameterError) as from_yaml:
        configure_yaml(p, tmp_path)
    assert from_yaml.value.parameter == field
    assert str(from_yaml.value) == str(from_dict.value)


def test_a_failed_configure_leaves_the_controller_unconfigured_and_fixable():
    c = rust_mpc.Controller(params(Q_diag=[1.0, -1.0, 1.0, 1.0]))
    with pytest.raises(rust_mpc.ParameterError):
        c.configure()
    assert c.state == "unconfigured"
    c.set_parameter("Q_diag", [1.0, 1.0, 1.0, 1.0])
    c.configure()
    assert c.state == "inactive"


def test_a_live_retune_with_a_bad_value_is_refused_and_changes_nothing():
    c = rust_mpc.Controller(params())
    c.configure()
    c.activate(np.zeros(4))
    with pytest.raises(rust_mpc.ParameterError) as e:
        c.set_parameter("Q_diag", [1.0, 1.0])
    assert e.value.parameter.startswith("Q_diag")
    assert c.get_parameter("Q_diag") == [50.0, 1.0, 30.0, 1.0]


def test_ros2_control_yaml_form(tmp_path):
    body = "".join("    " + line + "\n" for line in yaml_text(params()).splitlines())
    path = tmp_path / "controllers.yaml"
    path.write_text("mpc_controller:\n  ros__parameters:\n" + body)
    c = rust_mpc.Controller.from_yaml(path, controller_name="mpc_controller")
    c.configure()
    assert c.dims == (4, 2, 15)
