"""The pythonfmu FMU export: validity, trajectories, FMU state, refused values.

Reference for every trajectory: python-control's exact discretization of the
same system (``control.c2d(sys, h, "zoh")``) simulated by
``control.forced_response`` with the same piecewise-constant inputs; the FMU
discretizes with its own numpy-only Pade-13 ``expm``, so the two agree to
rounding, amplified by the open-loop growth of the (unstable) AMB plant over
the short horizons used here: 1e-9 relative to ``max |y|`` is the bound.
"""

from __future__ import annotations

import math
import zipfile
from ctypes import byref

import numpy as np
import pytest

import control
import fmpy
import pythonfmu  # noqa: F401 - required: the pythonfmu export is under test

from rotormodel.signals import name_of  # noqa: E402
from fmu.pythonfmu_export import export_pythonfmu  # noqa: E402
from rotormodel.signals import Signal, attach

pytestmark = pytest.mark.fmu

#: Trajectory agreement, relative to max |y| (see the module docstring).
RTOL = 1e-9


#: Every logger callback handed to fmpy's logger proxy, kept for the life of the process.
#: The proxy (fmpy.logging.addLoggerProxy) keeps ONE process-wide pointer to the last
#: Python logger it was given, and fmpy's default callbacks call through it too: a
#: callback freed with its Slave would leave every later FMU of the process, in any
#: test, logging through a dangling pointer (a segmentation fault in fmi2SetReal of
#: tests/test_actuator_fmu.py once, in a worker that had run these tests first).
_KEPT_LOGGERS = []


def _default_logger_back():
    """Point fmpy's logger proxy back at fmpy's own (printing) logger."""
    from fmpy.fmi1 import printLogMessage
    from fmpy.fmi2 import fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    from fmpy.logging import addLoggerProxy

    if not _KEPT_LOGGERS or _KEPT_LOGGERS[0][0] != "default":
        _KEPT_LOGGERS.insert(0, ("default", fmi2CallbackLoggerTYPE(printLogMessage)))
    cb = fmi2CallbackFunctions()        # a fresh struct: the proxy takes its logger, then replaces it
    cb.logger = _KEPT_LOGGERS[0][1]
    addLoggerProxy(byref(cb))


@pytest.fixture(scope="module", autouse=True)
def _fmpy_logger_back_after_module():
    """Whatever Slave was left open, the next module's FMUs log through fmpy's own logger."""
    yield
    _default_logger_back()


class Slave:
    """One instance of an FMU in this process through fmpy, with its log captured."""

    def __init__(self, path, name="instance"):
        from fmpy.fmi2 import (FMU2Slave, calloc, fmi2CallbackAllocateMemoryTYPE,
                               fmi2CallbackFreeMemoryTYPE, fmi2CallbackFunctions,
                               fmi2CallbackLoggerTYPE, free)
        from fmpy.logging import addLoggerProxy

        self.md = fmpy.read_model_description(str(path))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.log = []

        def logger(env, instance, status, category, message):
            self.log.append((status, message.decode() if message else ""))

        cb = fmi2CallbackFunctions()
        thunk = fmi2CallbackLoggerTYPE(logger)
        cb.logger = thunk
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))       # formats the variadic message before the Python logger
        self._callbacks = cb            # keep the ctypes objects alive
        _KEPT_LOGGERS.append(("slave", thunk))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=fmpy.extract(str(path)),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate(callbacks=cb, loggingOn=True)
        self.t = 0.0

    def start(self, values=None):
        self.fmu.setupExperiment(startTime=0.0)
        self.t = 0.0
        if values:
            self.set(values)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, values: dict):
        self.fmu.setReal([self.vr[k] for k in values], [float(v) for v in values.values()])

    def get(self, names):
        return np.array(self.fmu.getReal([self.vr[k] for k in names]))

    def step(self, h):
        self.fmu.doStep(self.t, h)
        self.t += h

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        _default_logger_back()


def named(sys, inputs, outputs, name):
    return control.ss(sys.A, sys.B, sys.C, sys.D, sys.dt, inputs=inputs, outputs=outputs, name=name)


#: the pairs (component, signal) of the hand-built plant (a rotormodel plant carries its own)
PAIRS = [Signal("amb_a", "i_x"), Signal("amb_a", "i_y"), Signal("rotor", "f_x"), Signal("rotor", "f_y"), Signal("amb_a", "x"), Signal("amb_a", "y")]


def small_plant():
    """A stable random plant with an unbalance site (rotor.f_x, rotor.f_y) and feedthrough."""
    sys = control.rss(6, 2, 4, strictly_proper=True)
    rng = np.random.default_rng(7)
    D = np.zeros((2, 4))
    D[0, 1] = 0.3                      # one direct feedthrough: amb_a.x <- amb_a.i_y
    return attach(control.ss(sys.A, rng.normal(size=(6, 4)), sys.C, D,
                             inputs=["amb_a_i_x", "amb_a_i_y", "rotor_f_x", "rotor_f_y"],
                             outputs=["amb_a_x", "amb_a_y"], name="plant"), PAIRS)


@pytest.fixture(scope="module")
def rotor():
    import rotormodel as rm
    from controllers.examples import staggered_rotor

    r = staggered_rotor(0.5)
    return r, rm.reduce(r.assemble(), cutoff_hz=2000.0, max_speed=3000.0)


@pytest.fixture(scope="module")
def fmus(tmp_path_factory, rotor):
    """Build once per module: a small plant, the LPV reduced rotor, a discrete PID."""
    import controllers as ct

    np.random.seed(3)          # control.rss draws from numpy's global generator
    out = tmp_path_factory.mktemp("pythonfmu")
    r, reduced = rotor
    plant = small_plant()
    m = r.mass
    g = ct.tune_pid(reduced, mass={"amb_a": m / 2, "amb_b": m / 2, "amb_z": m}, stiffness=1e6,
                    damping_ratio=0.4)
    pid = ct.pid(reduced.state_space(0.0), kp=g.kp, kd=g.kd, derivative_cutoff_hz=2000.0,
                 dt=1e-4, name="pid")
    return {
        "plant": (plant, export_pythonfmu(plant, out / "plant.fmu", speed=500.0)),
        "lpv": (reduced, export_pythonfmu(reduced, out / "rotor.fmu", speed=100.0)),
        "pid": (pid, export_pythonfmu(pid, out / "pid.fmu")),
    }


@pytest.mark.parametrize("kind", ["plant", "lpv", "pid"])
def test_validate_fmu(fmus, kind):
    from fmpy.validation import validate_fmu

    path = fmus[kind][1]
    assert validate_fmu(str(path)) == []
    md = fmpy.read_model_description(str(path))
    assert md.coSimulation.needsExecutionTool is False
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    names = [v.name for v in md.modelVariables]
    with zipfile.ZipFile(path) as z:
        files = z.namelist()
    assert "resources/lti_data.npz" in files and "resources/lti_slave.py" in files
    sys = fmus[kind][0]
    if kind == "lpv":
        assert "speed" in names
        unit = {v.name: v.unit for v in md.modelVariables}
        assert unit["speed"] == "rad/s" and unit["amb_a.i_x"] == "A" and unit["amb_a.x"] == "m"
    else:
        assert names[:sys.ninputs] == [name_of(sys, s) for s in sys.input_labels]
        assert [f"x0[{k + 1}]" for k in range(sys.nstates)] == [n for n in names if n.startswith("x0[")]
    if kind == "plant":
        assert "rotor.unbalance" in names and "rotor.unbalance_phase" in names
        deps = {u.variable.name: [d.name for d in u.dependencies] for u in md.outputs}
        assert deps == {"amb_a.x": ["amb_a.i_y"], "amb_a.y": []}


def test_template_is_fixed(fmus):
    """Every FMU carries the same slave source and the project's _system.py unchanged."""
    from pathlib import Path

    import fmu

    here = Path(fmu.__file__).parent
    for _, path in fmus.values():
        with zipfile.ZipFile(path) as z:
            assert z.read("resources/lti_slave.py") == (here / "templates/lti_slave.py").read_bytes()
            assert z.read("resources/lti_system.py") == (here / "_system.py").read_bytes()


def reference(sys, h, U, x0):
    """Discrete python-control simulation: outputs at the samples, inputs held over each step."""
    disc = sys if sys.dt else control.c2d(sys, h, "zoh")
    res = control.forced_response(disc, T=np.arange(U.shape[1]) * disc.dt, U=U, X0=x0)
    return np.atleast_2d(res.outputs)


def run(path, inputs, outputs, U, h, params=None, extra=None):
    """Set the inputs of step k, read the outputs (y_k = C x_k + D u_k), step; per column of U."""
    s = Slave(path)
    s.start({**(params or {}), **(extra or {})})
    Y = []
    for k in range(U.shape[1]):
        s.set(dict(zip(inputs, U[:, k])))
        Y.append(s.get(outputs))
        s.step(h)
    s.close()
    return np.array(Y).T


def test_plant_trajectory_with_unbalance(fmus):
    plant, path = fmus["plant"]
    rng = np.random.default_rng(1)
    h, N, w = 1e-3, 120, 500.0
    U = rng.normal(size=(4, N))
    x0 = rng.normal(size=6)
    ub, phase = 2e-6, 0.3
    t = np.arange(N) * h
    # the unbalance force held at its value at the start of each step, angle = speed t
    Uref = U.copy()
    Uref[2] += ub * w**2 * np.cos(w * t + phase)
    Uref[3] += ub * w**2 * np.sin(w * t + phase)
    ins = [name_of(plant, s) for s in plant.input_labels]
    outs = [name_of(plant, s) for s in plant.output_labels]
    params = {f"x0[{k + 1}]": v for k, v in enumerate(x0)}
    params.update({"rotor.unbalance": ub, "rotor.unbalance_phase": phase})
    Y = run(path, ins, outs, U, h, params)
    Yref = reference(plant, h, Uref, x0)
    assert np.max(np.abs(Y - Yref)) <= RTOL * np.max(np.abs(Yref))


def test_lpv_trajectory_at_fixed_speed(fmus):
    reduced, path = fmus["lpv"]
    w, h, N = 1000.0, 1e-4, 150
    sys = reduced.state_space(w)
    rng = np.random.default_rng(2)
    U = rng.normal(size=(sys.ninputs, N))
    x0 = 1e-5 * rng.normal(size=sys.nstates)
    ins = [name_of(sys, s) for s in sys.input_labels]
    outs = [name_of(sys, s) for s in sys.output_labels]
    params = {f"x0[{k + 1}]": v for k, v in enumerate(x0)}
    Y = run(path, ins, outs, U, h, params, extra={"speed": w})
    Yref = reference(sys, h, U, x0)
    assert np.max(np.abs(Y - Yref)) <= RTOL * np.max(np.abs(Yref))


def test_discrete_controller_trajectory(fmus):
    pid, path = fmus["pid"]
    rng = np.random.default_rng(3)
    N = 200
    U = 1e-5 * rng.normal(size=(pid.ninputs, N))
    x0 = rng.normal(size=pid.nstates)
    ins = [name_of(pid, s) for s in pid.input_labels]
    outs = [name_of(pid, s) for s in pid.output_labels]
    Y = run(path, ins, outs, U, pid.dt, {f"x0[{k + 1}]": v for k, v in enumerate(x0)})
    Yref = reference(pid, pid.dt, U, x0)
    assert np.max(np.abs(Y - Yref)) <= RTOL * np.max(np.abs(Yref))
    # a communication step of several samples is the same as that many steps of one sample
    s = Slave(path)
    s.start({f"x0[{k + 1}]": v for k, v in enumerate(x0)})
    s.set(dict(zip(ins, U[:, 0])))
    s.step(4 * pid.dt)
    held = np.repeat(U[:, :1], 5, axis=1)
    assert np.allclose(s.get(outs), reference(pid, pid.dt, held, x0)[:, 4], rtol=1e-12, atol=0)
    s.close()


@pytest.mark.parametrize("serialize", [False, True])
def test_fmu_state_restores_everything(fmus, serialize):
    plant, path = fmus["plant"]
    ins = [name_of(plant, s) for s in plant.input_labels]
    outs = [name_of(plant, s) for s in plant.output_labels]
    rng = np.random.default_rng(4)
    s = Slave(path)
    s.start({"x0[1]": 1.0, "rotor.unbalance": 1e-5})
    h = 7e-4
    for _ in range(5):                                  # N steps
        s.set(dict(zip(ins, rng.normal(size=4))))
        s.step(h)
    state = s.fmu.getFMUstate()
    if serialize:
        blob = s.fmu.serializeFMUstate(state)
        s.fmu.freeFMUstate(state)
        state = s.fmu.deSerializeFMUstate(blob)
    t_saved = s.t
    later = [rng.normal(size=4) for _ in range(6)]

    def record():
        ys = []
        for k, u in enumerate(later):
            ys.append(s.get(outs))                      # first read: inputs as saved
            s.set(dict(zip(ins, u)))
            s.step(h if k % 2 else 2 * h)               # a second step size in the cache
        return np.array(ys + [s.get(outs)])

    first = record()
    s.fmu.setFMUstate(state)
    s.t = t_saved
    again = record()
    np.testing.assert_array_equal(first, again)
    s.fmu.freeFMUstate(state)
    s.close()


def _errors(s):
    return [m for status, m in s.log if status == 3]     # fmi2Error


def test_refused_values_are_logged_and_reset_recovers(fmus):
    from fmpy.fmi1 import FMICallException

    reduced, path = fmus["lpv"]
    s = Slave(path, "rotor1")
    cases = [({"amb_a.i_x": math.nan}, "amb_a.i_x = nan"),
             ({"speed": 4000.0}, "speed = 4000.0"),
             ({"x0[2]": math.inf}, "x0[2] = inf")]
    for values, text in cases:
        s.fmu.reset()
        s.log.clear()
        if "x0[2]" in values:
            s.start(values)                             # parameters: before initialization
        else:
            s.start()
            s.set(values)                               # pythonfmu cannot fail fmi2SetReal
        assert any(text in m and "refused" in m for m in _errors(s)), s.log
        with pytest.raises(FMICallException) as e:      # ... so the next step is refused
            s.step(1e-4)
        assert e.value.status == 2                      # fmi2Discard, see lti_slave._error
        assert any("refused" in m for m in _errors(s))
    for h in (0.0, -1e-4):
        s.fmu.reset()
        s.start()
        s.log.clear()
        with pytest.raises(FMICallException) as e:
            s.step(h)
        assert e.value.status == 2
        assert any(f"step size = {h!r}" in m for m in _errors(s))
    # unknown value reference: logged, read as NaN
    s.log.clear()
    assert math.isnan(s.fmu.getReal([10_000])[0])
    assert any("value reference 10000" in m for m in _errors(s))
    # after reset the instance works again and is as new
    s.fmu.reset()
    s.start({"speed": 1000.0, "x0[1]": 1e-6})
    s.step(1e-4)
    y = s.get(["amb_a.x"])
    fresh = Slave(path, "rotor2")
    fresh.start({"speed": 1000.0, "x0[1]": 1e-6})
    fresh.step(1e-4)
    assert y[0] == fresh.get(["amb_a.x"])[0] and np.isfinite(y[0])
    fresh.close()
    s.close()


def test_speed_limit_message(fmus):
    _, path = fmus["lpv"]
    s = Slave(path)
    s.start()
    s.set({"speed": -3500.0})
    assert any("speed = -3500.0" in m and "3000" in m and "max_speed" in m for m in _errors(s))
    assert s.get(["speed"])[0] == 100.0                 # the refused value was not taken
    s.set({"speed": -2500.0})                           # a valid value clears the refusal
    s.step(1e-4)
    s.close()


def test_fixed_parameters_after_initialization(fmus):
    _, path = fmus["plant"]
    s = Slave(path)
    s.start({"rotor.unbalance": 1e-5})
    s.set({"rotor.unbalance": 2e-5, "x0[1]": 3.0})
    assert any("rotor.unbalance = 2e-05" in m and "fixed parameter" in m for m in _errors(s))
    assert list(s.get(["rotor.unbalance", "x0[1]"])) == [1e-5, 0.0]
    s.step(1e-3)                                        # ignored, not refused: the run goes on
    s.close()


def test_discrete_step_must_be_whole_samples(fmus):
    from fmpy.fmi1 import FMICallException

    pid, path = fmus["pid"]
    s = Slave(path)
    s.start()
    with pytest.raises(FMICallException):
        s.step(1.5 * pid.dt)
    assert any("whole number of samples" in m for m in _errors(s))
    s.close()


def test_export_arguments(tmp_path):
    np.random.seed(0)
    sys = named(control.rss(2, 1, 1), ["u"], ["y"], "g")
    with pytest.raises(ValueError, match="model_name"):
        export_pythonfmu(sys, tmp_path / "a.fmu", model_name="1 bad")
    with pytest.raises(ValueError, match=r"\.fmu"):
        export_pythonfmu(sys, tmp_path / "a.zip")
    (tmp_path / "b.fmu").write_bytes(b"")
    with pytest.raises(FileExistsError):
        export_pythonfmu(sys, tmp_path / "b.fmu")


def test_a_closed_slave_gives_fmpys_logger_back(fmus, capsys):
    # fmpy's logger proxy is process-wide (one pointer to the last Python logger):
    # after a Slave with its own logger is closed and collected, an FMU on fmpy's
    # default callbacks must log through fmpy's own printing logger again, not
    # into the dead Slave's list (or through a freed callback: a crash).
    import gc

    from fmpy.fmi1 import FMICallException

    reduced, path = fmus["lpv"]
    s = Slave(path, "captured")
    s.start()
    s.set({"amb_a.i_x": math.nan})
    assert any("refused" in m for m in _errors(s))       # its own log while it lives
    log = s.log
    s.close()
    del s
    gc.collect()
    n_before = len(log)
    capsys.readouterr()
    md = fmpy.read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    other = fmpy.instantiate_fmu(fmpy.extract(str(path)), md, fmi_type="CoSimulation", debug_logging=True)
    other.setupExperiment(startTime=0.0)
    other.enterInitializationMode()
    other.exitInitializationMode()
    other.setReal([vr["amb_a.i_x"]], [math.nan])
    with pytest.raises(FMICallException):
        other.doStep(0.0, 1e-4)
    other.terminate()
    other.freeInstance()
    printed = capsys.readouterr().out
    assert "refused" in printed and "[ERROR]" in printed    # fmpy's printLogMessage format
    assert len(log) == n_before                             # nothing reached the closed Slave
