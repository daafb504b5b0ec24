"""Native user controllers (`fahv.controllers.CFunction`): a C-ABI function called from the
Rust loop without the GIL, through ctypes callbacks (no compiler needed), a C file compiled
here when a compiler is available, and a Numba cfunc when Numba is installed."""

import ctypes
import gc
import shutil
import subprocess
import threading

import fahv
import numpy as np
import pytest
from _support import same_run as same
from fahv.controllers import CONTROLLER_CFUNCTYPE, NUMBA_SIGNATURE, REF_NAMES, CFunction

V, H = fahv.STATE_NAMES.index("V"), fahv.STATE_NAMES.index("h")


def short(duration=0.3):
    return fahv.scenarios.case1().copy(duration=duration)


def as_native(law):
    """A Python law f(t, x, ref) as a ctypes callback of the C signature."""

    @CONTROLLER_CFUNCTYPE
    def native(t, x, ref, u, user_data):
        u[0], u[1] = law(t, np.ctypeslib.as_array(x, (13,)).copy(), dict(zip(REF_NAMES, ref[:12])))
        return 0

    return native


def test_ref_names_are_the_python_controllers_ref_keys():
    seen = []
    fahv.simulate(short(0.002), controller=lambda t, x, ref: seen.append(list(ref)) or (0.2, 0.0))
    assert tuple(seen[0]) == REF_NAMES and len(REF_NAMES) == 12


def test_a_ctypes_callback_is_the_python_controller_bitwise():
    sc = short()
    py = fahv.simulate(sc, controller=fahv.controllers.HosmSmdo(sc))
    native = fahv.simulate(sc, controller=CFunction(as_native(fahv.controllers.HosmSmdo(sc).update)))
    assert native.success, native.message
    same(py, native)
    builtin = fahv.simulate(sc)
    assert np.array_equal(builtin.states, native.states) and np.array_equal(builtin.inputs, native.inputs)
    assert np.isnan(native.disturbance_estimate).all()


def test_the_callback_sees_what_a_python_controller_sees():
    sc = short(0.02)
    law = fahv.controllers.HosmSmdo(sc)
    py_calls, native_calls = [], []

    def spy(calls, hosm):
        def f(t, x, ref):
            calls.append((t, x.copy(), dict(ref)))
            return hosm.update(t, x, ref)
        return f

    fahv.simulate(sc, controller=spy(py_calls, law))
    fahv.simulate(sc, controller=CFunction(as_native(spy(native_calls, fahv.controllers.HosmSmdo(sc)))))
    assert len(py_calls) == len(native_calls) == 21
    for (t, x, r), (t2, x2, r2) in zip(py_calls, native_calls):
        assert t == t2 and np.array_equal(x, x2) and r == r2


def test_simulator_with_a_cfunction_is_simulate_bitwise():
    sc = short()
    want = fahv.simulate(sc, controller=CFunction(as_native(fahv.controllers.Hosm(sc).update)))
    sim = fahv.Simulator(sc, controller=CFunction(as_native(fahv.controllers.Hosm(sc).update)))
    n = 0
    while sim.step():
        n += 1
    assert n == 300
    same(want, sim.result())
    sim = fahv.Simulator(sc, controller=CFunction(as_native(fahv.controllers.Hosm(sc).update)))
    assert sim.run(0.1) and sim.run()
    same(want, sim.result())


def test_a_nonzero_code_fails_the_run_naming_the_code_and_the_time():
    @CONTROLLER_CFUNCTYPE
    def law(t, x, ref, u, user_data):
        u[0], u[1] = 0.2, 0.0
        return 42 if t > 0.0095 else 0

    res = fahv.simulate(short(0.05), controller=CFunction(law))
    assert not res.success
    assert "error code 42" in res.message and "t = 0.01 s" in res.message, res.message
    assert res.t_end == pytest.approx(0.01)
    sim = fahv.Simulator(short(0.05), controller=CFunction(law))
    assert not sim.run()
    assert "error code 42" in sim.message and sim.t == pytest.approx(0.01)


def test_limits_and_unwritten_or_non_finite_outputs():
    sc = short(0.05)
    sc.controller_options.limits = {"phi_c": [0.0, 0.2], "delta_e": [-0.1, 0.1]}
    res = fahv.simulate(sc, controller=CFunction(as_native(lambda t, x, ref: (1.0, -1.0))))
    assert (res.inputs[0] == 0.2).all() and (res.inputs[1] == -0.1).all()
    assert res.metrics["saturation_events"] == 51

    @CONTROLLER_CFUNCTYPE
    def silent(t, x, ref, u, user_data):
        return 0

    for law in (silent, as_native(lambda t, x, ref: (0.2, np.inf))):
        res = fahv.simulate(short(0.05), controller=CFunction(law))
        assert not res.success and "non-finite" in res.message and "t = 0 s" in res.message


def test_user_data_reaches_the_function():
    gains = np.array([0.25, -0.01])
    seen = []

    @CONTROLLER_CFUNCTYPE
    def law(t, x, ref, u, user_data):
        seen.append(user_data)
        g = np.ctypeslib.as_array(ctypes.cast(user_data, ctypes.POINTER(ctypes.c_double)), (2,))
        u[0], u[1] = g[0], g[1]
        return 0

    res = fahv.simulate(short(0.01), controller=CFunction(law, user_data=gains))
    assert set(seen) == {gains.ctypes.data}
    assert (res.inputs[0] == 0.25).all() and (res.inputs[1] == -0.01).all()
    buf = (ctypes.c_double * 2)(0.3, 0.0)
    res = fahv.simulate(short(0.01), controller=CFunction(law, user_data=buf))
    assert (res.inputs[0] == 0.3).all()
    assert seen[-1] == ctypes.addressof(buf)


def test_the_function_is_kept_alive_by_the_run():
    sc = short(0.05)
    sim = fahv.Simulator(sc, controller=CFunction(as_native(lambda t, x, ref: (0.2, 0.0))))
    gc.collect()
    assert sim.run()
    assert (sim.result().inputs[0] == 0.2).all()


@pytest.mark.parametrize("bad", [0, 12345, -1, 2**80, 1.5, "f", True, None, object()])
def test_invalid_functions_are_refused_with_a_fahv_error(bad):
    with pytest.raises(fahv.InvalidInputError) as e:
        CFunction(bad)
    assert e.value.field == "controller"


def test_a_data_address_is_not_a_function():
    data = np.zeros(4)
    with pytest.raises(fahv.InvalidInputError, match="executable"):
        CFunction(data.ctypes.data)


def test_wrong_signatures_and_user_data_are_refused():
    wrong = ctypes.CFUNCTYPE(ctypes.c_double, ctypes.c_double)(lambda t: 0.0)
    with pytest.raises(fahv.InvalidInputError, match="int32_t controller"):
        CFunction(wrong)
    ok = CONTROLLER_CFUNCTYPE(lambda *a: 0)
    for bad in ("gains", [1.0], 2.5, -1, True):
        with pytest.raises(fahv.InvalidInputError) as e:
            CFunction(ok, user_data=bad)
        assert e.value.field == "user_data"
    # A compiled function passed without CFunction would be called as a Python law.
    with pytest.raises(fahv.InvalidInputError, match="CFunction"):
        fahv.simulate(short(0.01), controller=ok)
    with pytest.raises(fahv.InvalidInputError):
        fahv._core.NativeController(0, 0, None)


C_SOURCE = r"""
#include <stdint.h>
/* Fixed-gain law on the errors around the trim in k: phi_c, delta_e, kV, kh. */
int32_t law(double t, const double *x, const double *ref, double *u, void *user_data) {
    const double *k = (const double *)user_data;
    if (t > 1e9) return 5;
    u[0] = k[0] - k[2] * (x[0] - ref[0]);
    u[1] = k[1] + k[3] * (x[4] - ref[5]);
    return 0;
}

/* Holds (k[0], k[1]) and spends time: a call that lasts. */
int32_t slow_hold(double t, const double *x, const double *ref, double *u, void *user_data) {
    const double *k = (const double *)user_data;
    for (volatile int i = 0; i < 100000; i++) {
    }
    u[0] = k[0];
    u[1] = k[1];
    return 0;
}
"""


@pytest.fixture(scope="module")
def c_law(tmp_path_factory):
    cc = shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")
    if cc is None:
        pytest.skip("no C compiler")
    d = tmp_path_factory.mktemp("cfunc")
    (d / "law.c").write_text(C_SOURCE)
    # No contraction into fused multiply-adds, so that Python's arithmetic gives the same bits.
    cmd = [cc, "-O2", "-ffp-contract=off", "-shared", "-fPIC", "-o", str(d / "law.so"), str(d / "law.c")]
    if subprocess.run(cmd, capture_output=True).returncode != 0:
        pytest.skip("the C compiler failed")
    return ctypes.CDLL(str(d / "law.so"))


def test_a_compiled_c_controller_is_the_same_law_in_python_bitwise(c_law):
    sc = short(2.0)
    _, u0 = fahv._core.resolve_scenario(*sc.native_args())
    k = np.array([u0[0], u0[1], 1e-4, 1e-6])

    def py_law(t, x, ref):
        return k[0] - k[2] * (x[V] - ref["V_d"]), k[1] + k[3] * (x[H] - ref["h_d"])

    native = fahv.simulate(sc, controller=CFunction(c_law.law, user_data=k))
    assert native.success, native.message
    same(fahv.simulate(sc, controller=py_law), native)


def test_a_compiled_controller_runs_without_the_gil(c_law):
    sc = short(0.5)
    k = np.array([0.2, 0.0])
    native = CFunction(c_law.slow_hold, user_data=k)._native
    args = sc.native_args()
    counter, done = [0], threading.Event()

    def count():
        while not done.is_set():
            counter[0] += 1

    th = threading.Thread(target=count)
    th.start()
    try:
        before = counter[0]
        out = fahv._core.simulate(*args, native)  # no Python code of fahv's around the loop
        during = counter[0] - before
    finally:
        done.set()
        th.join()
    assert out["steps"] > 100
    # With the GIL held for the run, the counting thread could not advance at all.
    assert during > 1000, during


def test_a_numba_cfunc():
    numba = pytest.importorskip("numba")

    @numba.cfunc(NUMBA_SIGNATURE)
    def law(t, x, ref, u, user_data):
        k = numba.carray(user_data, (4,), numba.float64)
        u[0] = k[0] - k[2] * (x[0] - ref[0])
        u[1] = k[1] + k[3] * (x[4] - ref[5])
        return 0

    sc = short(1.0)
    _, u0 = fahv._core.resolve_scenario(*sc.native_args())
    k = np.array([u0[0], u0[1], 1e-4, 1e-6])
    res = fahv.simulate(sc, controller=CFunction(law, user_data=k))
    py = fahv.simulate(sc, controller=lambda t, x, ref: (k[0] - k[2] * (x[V] - ref["V_d"]),
                                                         k[1] + k[3] * (x[H] - ref["h_d"])))
    assert res.success, res.message
    np.testing.assert_allclose(res.states, py.states, rtol=1e-12, atol=0)

    @numba.cfunc("float64(float64)")
    def wrong(t):
        return t

    with pytest.raises(fahv.InvalidInputError, match="int32_t controller"):
        CFunction(wrong)
