"""python-control bridge: Plant.to_nlsys, SimulationResult.to_control; the envelope check of
Plant.derivatives (issue 20, item 6)."""

import fahv
import numpy as np
import pytest

control = pytest.importorskip("control")

VEH = "parker2007"


@pytest.fixture(scope="module")
def trim():
    return fahv.trim(VEH)


def test_nlsys_names_params_and_dynamics(trim):
    plant = fahv.Plant(VEH)
    sys = plant.to_nlsys()
    assert isinstance(sys, control.NonlinearIOSystem)
    assert sys.state_labels == list(fahv.STATE_NAMES)
    assert sys.output_labels == list(fahv.STATE_NAMES)
    assert sys.input_labels == list(fahv.INPUT_NAMES)
    assert sys.params == {"C_L": 1.0, "C_D": 1.0, "C_M": 1.0, "C_T": 1.0}
    x, u = trim.state.copy(), trim.inputs
    x[3] = 1e-3
    np.testing.assert_array_equal(sys._rhs(0.0, x, u), plant.derivatives(x, u))
    np.testing.assert_array_equal(sys._out(0.0, x, u), x)
    # The multipliers are parameters: a simulation-time override changes the lift.
    up = fahv.Plant(VEH, uncertainty={"C_L": 1.1}).derivatives(x, u)
    T = np.linspace(0.0, 0.5, 6)
    U = np.tile(u[:, None], (1, T.size))
    nominal = control.input_output_response(sys, T, U, x)
    lifted = control.input_output_response(sys, T, U, x, params={"C_L": 1.1})
    assert lifted.outputs[1, -1] > nominal.outputs[1, -1]  # more lift: gamma rises faster
    sys11 = plant.to_nlsys(params={"C_L": 1.1})
    assert sys11.params["C_L"] == 1.1
    np.testing.assert_array_equal(sys11._rhs(0.0, x, u), up)


def test_nlsys_trims_like_fahv(trim):
    sys = fahv.Plant(VEH).to_nlsys()
    dx = sys._rhs(0.0, trim.state, trim.inputs)
    np.testing.assert_allclose(dx, 0.0, atol=1e-9)
    lin = sys.linearize(trim.state, trim.inputs)
    assert lin.A.shape == (13, 13) and lin.B.shape == (13, 2)


def test_nlsys_plant_uncertainty_is_the_default_param():
    sys = fahv.Plant(VEH, uncertainty=[1.05, 1.0, 0.95, 1.0]).to_nlsys()
    assert sys.params == {"C_L": 1.05, "C_D": 1.0, "C_M": 0.95, "C_T": 1.0}


@pytest.mark.parametrize("params", [{"C_X": 1.0}, {"C_L": -1.0}, {"C_L": float("nan")}, [1.0, 1.0]])
def test_nlsys_rejects_bad_params(params):
    with pytest.raises(fahv.InvalidInputError) as e:
        fahv.Plant(VEH).to_nlsys(params=params)
    assert e.value.field in ("params", "uncertainty")


@pytest.mark.parametrize("i, value, word", [(2, 3.0, "alpha"), (4, -1e6, "h"), (0, 12000.0, "V"),
                                            (0, 6000.0, "V"), (2, -0.1745, "alpha")])
def test_derivatives_outside_the_envelope_raise(trim, i, value, word):
    plant = fahv.Plant(VEH)
    x = trim.state.copy()
    x[i] = value
    with pytest.raises(fahv.DomainError, match=f"{word} = .*left the model's range") as e:
        plant.derivatives(x, trim.inputs)
    assert isinstance(e.value, fahv.FahvError) and e.value.field == "state"
    with pytest.raises(fahv.DomainError):
        plant.to_nlsys()._rhs(0.0, x, trim.inputs)
    with pytest.raises(fahv.DomainError):
        control.input_output_response(plant.to_nlsys(), [0.0, 0.1], np.tile(trim.inputs[:, None], (1, 2)), x)
    # Asked for explicitly, the curve fits are still evaluated (the issue's -6.8e25).
    assert np.all(np.isfinite(plant.derivatives(x, trim.inputs, check_domain=False)))


def test_envelope_is_the_vehicles(trim):
    plant = fahv.Plant(VEH)
    p = plant.vehicle._native.parameters()
    assert plant.envelope == {k: p[k] for k in ("V_min", "V_max", "h_min", "h_max", "alpha_min", "alpha_max")}
    plant.check_domain(trim.state)  # inside: no error


def test_the_loop_and_derivatives_agree_on_the_boundary():
    # A run forced out of the envelope stops with the same wording derivatives raises with.
    sc = fahv.scenarios.case1(VEH).copy(duration=5.0, dh=-1e5)
    res = fahv.simulate(sc)
    assert not res.success
    last = res.states[:, -1]
    plant = fahv.Plant(VEH)
    assert "left the model's range" in res.message
    plant.check_domain(last)  # the last recorded state is still inside


def test_to_control_time_response():
    res = fahv.simulate(fahv.scenarios.case1().copy(duration=5.0))
    tr = res.to_control()
    assert isinstance(tr, control.TimeResponseData)
    np.testing.assert_array_equal(tr.time, res.time)
    np.testing.assert_array_equal(tr.outputs, res.states)
    np.testing.assert_array_equal(tr.states, res.states)
    np.testing.assert_array_equal(tr.inputs, res.inputs)
    assert tr.output_labels == list(fahv.STATE_NAMES)
    assert tr.input_labels == list(fahv.INPUT_NAMES)
    assert tr.success == res.success
    df = tr.to_pandas()
    assert "V" in df.columns and "delta_e" in df.columns
