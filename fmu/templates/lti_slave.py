"""The one fixed pythonfmu slave of every rotormodel pythonfmu FMU.

This file is copied unchanged into each FMU built by
:func:`fmu.export_pythonfmu`; what differs between FMUs is data only, read
from the FMU's ``resources`` folder when the slave is instantiated:

``lti_data.npz``
    The system as :class:`ExportData` (matrices, sample time, signal names,
    units, unbalance sites, speed limit).
``lti_meta.json``
    The model name (the FMU's ``modelIdentifier``) and description.
``lti_system.py``
    The project's ``fmu/_system.py``, shipped as it is, so that the zero-order
    hold (numpy-only Pade ``expm``) is one implementation for the export and
    the slave. It imports only the standard library and numpy at module level.

At run time the slave imports numpy and pythonfmu only (no scipy, no
rotormodel). Variables are registered from the data, in this order: inputs,
``speed`` (LPV only), outputs, ``x0[1]`` ... ``x0[n]``, then per unbalance site
``<site>.unbalance`` and ``<site>.unbalance_phase``.

pythonfmu's wrapper tracks no FMI state and turns an exception into
fmi2Fatal (after which the host can crash), so the slave tracks the state
machine itself and never raises: refusals are logged at error level and
``do_step`` returns False (fmi2Discard); see ``fmu/pythonfmu_export.py``.
"""

import json
import math
from pathlib import Path

import numpy as np
from pythonfmu import Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Real
from pythonfmu.enums import Fmi2Status

from lti_system import MAX_SAMPLES, SPEED, STEP_RTOL, ExportData, zoh

DATA_FILE = "lti_data.npz"
META_FILE = "lti_meta.json"

#: Relative tolerance on "the step is a whole number of samples" (discrete systems).
SAMPLE_RTOL = 1e-9

#: Life cycle of an instance, as the FMI 2.0 co-simulation state machine names it.
INSTANTIATED, INITIALIZATION, STEP, TERMINATED, ERROR = (
    "instantiated", "initialization mode", "step mode", "terminated", "error")

#: Keys of the FMU state (see ``_get_fmu_state``).
STATE_KEYS = frozenset({"x", "x0", "u", "speed", "unbalance", "angle", "time", "started",
                        "refused", "mode"})


class LtiSlave(Fmi2Slave):
    """Linear (optionally speed-dependent) state-space system stepped per communication step.

    Continuous systems are advanced by the exact zero-order hold of the inputs
    over each step, ``x <- Phi x + Gamma u``; ``(Phi, Gamma)`` is cached for the
    last (step size, speed) pair and reused while the step size stays within
    ``STEP_RTOL`` (relative) and the speed is unchanged. Discrete systems take
    ``k = h / dt`` updates ``x <- A x + B u`` per step of length ``h``.
    Outputs are ``y = C x + D u`` with the current inputs (direct feedthrough).
    """

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        resources = Path(self.resources)
        meta = json.loads((resources / META_FILE).read_text(encoding="utf-8"))
        self.modelName = meta["model_name"]
        self.description = meta["description"]
        d = ExportData.load(resources / DATA_FILE)
        self._data = d
        n, m = d.B.shape
        self._n, self._m = n, m
        self._sites = [(name, int(ix), int(iy)) for name, ix, iy in d.unbalance]
        self._reset_values()

        for j, name in enumerate(d.input_names):
            self.register_variable(Real(
                name, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                description=f"input {j + 1} [{d.input_units[j] or '-'}]",
                getter=self._input_getter(j), setter=self._input_setter(j, name)))
        if d.lpv:
            self.register_variable(Real(
                SPEED, causality=Fmi2Causality.input, variability=Fmi2Variability.continuous,
                description="spin speed [rad/s]",
                getter=lambda: self._speed, setter=self._set_speed))
        for i, name in enumerate(d.output_names):
            self.register_variable(Real(
                name, causality=Fmi2Causality.output, variability=Fmi2Variability.continuous,
                initial=Fmi2Initial.calculated,
                description=f"output {i + 1} [{d.output_units[i] or '-'}]",
                getter=self._output_getter(i)))
        for k in range(n):
            self.register_variable(Real(
                f"x0[{k + 1}]", causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact,
                description=f"initial value of state {k + 1} ({d.state_names[k]})",
                getter=self._x0_getter(k), setter=self._x0_setter(k)), nested=False)
        for s, (site, _, _) in enumerate(self._sites):
            self.register_variable(Real(
                f"{site}.unbalance", causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact,
                description="unbalance (mass times eccentricity) [kg.m]",
                getter=self._unbalance_getter(s, 0),
                setter=self._unbalance_setter(s, 0, f"{site}.unbalance")))
            self.register_variable(Real(
                f"{site}.unbalance_phase", causality=Fmi2Causality.parameter,
                variability=Fmi2Variability.fixed, initial=Fmi2Initial.exact,
                description="unbalance phase angle at time zero [rad]",
                getter=self._unbalance_getter(s, 1),
                setter=self._unbalance_setter(s, 1, f"{site}.unbalance_phase")))

    # -- values -------------------------------------------------------------

    def _reset_values(self):
        """Every run-time value at its start (fmi2Reset makes a new slave object)."""
        d = self._data
        self._u = np.zeros(self._m)
        self._speed = float(d.speed)
        self._x0 = np.zeros(self._n)
        self._x = np.zeros(self._n)
        self._unbalance = np.zeros((len(self._sites), 2))   # (U [kg.m], phase [rad]) per site
        self._angle = 0.0
        self._time = 0.0
        self._started = False          # True once initialization mode is left
        self._mode = INSTANTIATED      # pythonfmu's wrapper does not track it: the slave does
        self._y = None                 # cached outputs, None when stale
        self._cache = None             # (h, speed, Phi, Gamma) of the last step size
        self._refused = {}             # variable name -> message, for values refused since

    def _error(self, message: str) -> None:
        """Log ``message`` with status fmi2Error (category logStatusError).

        Never raise out of a slave method: pythonfmu 0.7.0 turns any Python
        exception into fmi2Fatal and releases its references to the slave
        object and class (``cleanPyObject``), so the next call or fmi2Reset
        touches freed memory. Refusals are therefore reported by this log
        message, by keeping the previous value, and by ``do_step`` returning
        False (fmi2Discard) until every refused value has been set validly.
        """
        self.log(message, Fmi2Status.error)

    def _accept(self, name: str, value, unit: str, limit=None, why=""):
        """``float(value)`` if finite (and ``|value| <= limit``), else None after logging why not."""
        try:
            v = float(value)
        except (TypeError, ValueError):
            v = float("nan")
        if not math.isfinite(v):
            allowed = "expected a finite number" + (f" [{unit}]" if unit else "")
        elif limit is not None and abs(v) > limit:
            allowed = f"|{name}| must not exceed {limit!r} {unit}{why}"
        else:
            self._refused.pop(name, None)
            return v
        message = f"{self.instance_name}: {name} = {value!r}: {allowed}; value refused"
        self._refused[name] = message
        self._error(message)
        return None

    def _input_getter(self, j):
        return lambda: self._u[j]

    def _input_setter(self, j, name):
        unit = self._data.input_units[j] or "-"

        def setter(value):
            v = self._accept(name, value, unit)
            if v is not None:
                self._u[j] = v
                self._y = None
        return setter

    def _set_speed(self, value):
        v = self._accept(SPEED, value, "rad/s", limit=self._data.max_speed,
                         why=" (max_speed, the range the reduced model was built for)")
        if v is not None:
            self._speed = v
            self._y = None

    def _x0_getter(self, k):
        return lambda: self._x0[k]

    def _x0_setter(self, k):
        def setter(value):
            v = self._accept(f"x0[{k + 1}]", value, "")
            if v is not None:
                self._x0[k] = v
                if not self._started:
                    # before the first step the state is the initial state (outputs in initialization)
                    self._x[k] = v
                    self._y = None
        return setter

    def _unbalance_getter(self, s, c):
        return lambda: self._unbalance[s, c]

    def _unbalance_setter(self, s, c, name):
        unit = ("kg.m", "rad")[c]

        def setter(value):
            v = self._accept(name, value, unit)
            if v is not None:
                self._unbalance[s, c] = v
                self._y = None
        return setter

    def _effective_input(self) -> np.ndarray:
        """Inputs plus the unbalance forces at the current angle [input units]."""
        if not self._sites:
            return self._u
        u = self._u.copy()
        w = self._speed
        for s, (_, ix, iy) in enumerate(self._sites):
            U, phase = self._unbalance[s]
            if U != 0.0:
                a = self._angle + phase
                u[ix] += U * w * w * math.cos(a)
                u[iy] += U * w * w * math.sin(a)
        return u

    def _output_getter(self, i):
        def getter():
            if self._y is None:
                d = self._data
                self._y = d.C @ self._x + d.D @ self._effective_input()
            return self._y[i]
        return getter

    # -- FMI calls ----------------------------------------------------------

    def _wrong_mode(self, call: str, allowed: str) -> bool:
        """Log that ``call`` is not allowed now; True if so (the call then does nothing)."""
        if self._mode == allowed:
            return False
        self._error(f"{self.instance_name}: {call} is not allowed in the state '{self._mode}' "
                    f"(allowed: {allowed}); call ignored")
        return True

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        if self._wrong_mode("fmi2SetupExperiment", INSTANTIATED):
            return
        t = self._accept("startTime", start_time, "s")
        if t is not None:
            self._time = t

    def enter_initialization_mode(self):
        if not self._wrong_mode("fmi2EnterInitializationMode", INSTANTIATED):
            self._mode = INITIALIZATION

    def exit_initialization_mode(self):
        if self._wrong_mode("fmi2ExitInitializationMode", INITIALIZATION):
            return
        self._x = self._x0.copy()
        self._started = True
        self._mode = STEP
        self._y = None

    def terminate(self):
        if not self._wrong_mode("fmi2Terminate", STEP):
            self._mode = TERMINATED

    def _unknown(self, vr, call: str) -> bool:
        if vr in self.vars:
            return False
        self._error(f"{self.instance_name}: {call}: value reference {vr!r} is unknown; this FMU "
                    f"has the Real value references 0 to {len(self.vars) - 1} and no other types")
        return True

    def get_real(self, vrs):
        # unknown references read as NaN after a logged error (raising would be fmi2Fatal)
        return [float("nan") if self._unknown(vr, "fmi2GetReal") else float(self.vars[vr].getter())
                for vr in vrs]

    def set_real(self, vrs, values):
        for vr, value in zip(vrs, values):
            if self._unknown(vr, "fmi2SetReal"):
                self._refused[f"value reference {vr}"] = f"fmi2SetReal of unknown value reference {vr}"
                continue
            var = self.vars[vr]
            if self._started and var.variability == Fmi2Variability.fixed:
                # FMI 2.0: fixed parameters are set before initialization ends; the run goes on
                self._error(f"{self.instance_name}: {var.name} = {value!r}: a fixed parameter "
                            "cannot change after initialization (fmi2Reset first); value ignored")
            elif var.setter is None:
                message = (f"{self.instance_name}: {var.name} = {value!r}: an output cannot be set; "
                           "set inputs and parameters only; value refused")
                self._refused[var.name] = message
                self._error(message)
            else:
                var.setter(value)

    def _no_such(self, vrs, call):
        for vr in vrs:
            self._error(f"{self.instance_name}: {call}: value reference {vr!r}: this FMU has Real "
                        "variables only")

    def get_integer(self, vrs):
        self._no_such(vrs, "fmi2GetInteger")
        return [0 for _ in vrs]

    def get_boolean(self, vrs):
        self._no_such(vrs, "fmi2GetBoolean")
        return [False for _ in vrs]

    def get_string(self, vrs):
        self._no_such(vrs, "fmi2GetString")
        return ["" for _ in vrs]

    def set_integer(self, vrs, values):
        self._no_such(vrs, "fmi2SetInteger")

    def set_boolean(self, vrs, values):
        self._no_such(vrs, "fmi2SetBoolean")

    def set_string(self, vrs, values):
        self._no_such(vrs, "fmi2SetString")

    def _discretization(self, h: float, w: float):
        c = self._cache
        if c is not None and abs(h - c[0]) <= STEP_RTOL * c[0] and w == c[1]:
            return c[2], c[3]
        A = self._data.A(w) if self._data.lpv else self._data.A0
        Phi, Gamma = zoh(A, self._data.B, h)
        self._cache = (h, w, Phi, Gamma)
        return Phi, Gamma

    def do_step(self, current_time, step_size, no_set_fmu_state_prior=False):
        """One communication step; False (fmi2Discard, with a logged error) when refused."""
        h = float(step_size)
        t = float(current_time)
        if self._wrong_mode("fmi2DoStep", STEP):
            return False
        if self._refused:
            self._error(f"{self.instance_name}: fmi2DoStep at t = {current_time!r} s refused: "
                        f"values were refused and not set validly since: "
                        + "; ".join(self._refused.values()))
            return False
        if not math.isfinite(t):
            self._error(f"{self.instance_name}: current communication point = {current_time!r} s: "
                        "expected a finite number [s]; step refused")
            return False
        if not (math.isfinite(h) and h > 0.0 and math.isfinite(t + h)):
            self._error(f"{self.instance_name}: communication step size = {step_size!r} s: "
                        "expected a positive finite number [s]; step refused")
            return False
        d = self._data
        u = self._effective_input()
        x_start, angle_start = self._x, self._angle
        if d.dt > 0.0:
            k = round(h / d.dt)
            if k < 1 or abs(h - k * d.dt) > SAMPLE_RTOL * h:
                self._error(f"{self.instance_name}: communication step size = {step_size!r} s: "
                            f"expected a whole number of samples of dt = {d.dt!r} s; step refused")
                return False
            if k > MAX_SAMPLES:
                self._error(f"{self.instance_name}: communication step size = {step_size!r} s: "
                            f"{k} samples of dt = {d.dt!r} s, more than the {MAX_SAMPLES} one "
                            f"step may run; use steps of at most {MAX_SAMPLES * d.dt!r} s; "
                            "step refused")
                return False
            A = d.A0
            Bu = d.B @ u
            x = self._x
            with np.errstate(all="ignore"):          # overflow is caught below
                for _ in range(k):
                    x = A @ x + Bu
            self._x = x
        else:
            try:
                with np.errstate(all="ignore"):
                    Phi, Gamma = self._discretization(h, self._speed)
                    self._x = Phi @ self._x + Gamma @ u
            except (np.linalg.LinAlgError, ValueError, OverflowError):
                # an exponential that overflowed into a singular Pade denominator:
                # a non-finite step like any other (raising would be fmi2Fatal)
                self._cache = None
                self._x = np.full(self._n, np.nan)
            # the unbalance force was held at its start-of-step value; the angle moves on
            self._angle += self._speed * h
        self._y = None
        with np.errstate(all="ignore"):
            y = d.C @ self._x + d.D @ self._effective_input()
        if not (np.all(np.isfinite(self._x)) and np.all(np.isfinite(y))
                and math.isfinite(self._angle)):
            # an unstable system over a long step: undo the step, keep the last finite
            # state readable, and stay in the error state until fmi2Reset or a restored state
            self._x, self._angle, self._y = x_start, angle_start, None
            self._mode = ERROR
            self._error(f"{self.instance_name}: the step of {h!r} s from t = {t!r} s gave "
                        "non-finite states or outputs (the system grows beyond floating point "
                        f"over this step); the instance is in the error state with the state of "
                        f"t = {self._time!r} s: reset it or restore an FMU state")
            return False
        self._time = t + h
        return True

    # -- FMU state: everything, not only the registered variables ------------

    def _get_fmu_state(self):
        return {"x": self._x.tolist(), "x0": self._x0.tolist(), "u": self._u.tolist(),
                "speed": self._speed, "unbalance": self._unbalance.tolist(),
                "angle": self._angle, "time": self._time, "started": self._started,
                "refused": dict(self._refused), "mode": self._mode}

    @staticmethod
    def _fmu_state_to_bytes(state) -> bytes:
        return json.dumps(state, allow_nan=False).encode("utf-8")

    @staticmethod
    def _fmu_state_from_bytes(state: bytes):
        """The state of serialized bytes, or a marker of why they are not one.

        Never raises: pythonfmu 0.7 turns an exception here into fmi2Fatal and
        the next call into a crash of the host. Bytes that are no state are
        reported when the state is set (``_set_fmu_state``).
        """
        try:
            value = json.loads(bytes(state).decode("utf-8"))
        except Exception as exc:                      # noqa: BLE001 - any failure is a bad state
            return {"__invalid__": f"the serialized FMU state cannot be read ({type(exc).__name__})"}
        return value if isinstance(value, dict) else {
            "__invalid__": "the serialized FMU state is not a state of this FMU"}

    def _state_problem(self, state):
        """None if ``state`` is a valid state of this FMU, else why not."""
        if not isinstance(state, dict):
            return "not a state of this FMU"
        if "__invalid__" in state:
            return str(state["__invalid__"])
        if set(state) != STATE_KEYS:
            return "not a state of this FMU (wrong fields)"
        shapes = {"x": (self._n,), "x0": (self._n,), "u": (self._m,),
                  "unbalance": (len(self._sites), 2)}
        for key, shape in shapes.items():
            try:
                a = np.array(state[key], dtype=float)
            except (TypeError, ValueError):
                return f"its {key} is not an array of numbers"
            if a.size != int(np.prod(shape)) or not np.all(np.isfinite(a)):
                return f"its {key} has the wrong size or non-finite values"
        for key in ("speed", "angle", "time"):
            v = state[key]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                return f"its {key} = {v!r} is not a finite number"
        if abs(state["speed"]) > self._data.max_speed:
            return (f"its speed = {state['speed']!r} rad/s is beyond max_speed = "
                    f"{self._data.max_speed!r} rad/s")
        if not isinstance(state["started"], bool):
            return "its started flag is not a boolean"
        if state["mode"] not in (INSTANTIATED, INITIALIZATION, STEP, TERMINATED, ERROR):
            return f"its mode = {state['mode']!r} is not an instance state"
        refused = state["refused"]
        if not (isinstance(refused, dict)
                and all(isinstance(k, str) and isinstance(v, str) for k, v in refused.items())):
            return "its refused values are not text"
        return None

    def _set_fmu_state(self, state):
        """Restore ``state``, or refuse it (logged; the instance keeps its values).

        A refused state cannot give fmi2Error (pythonfmu 0.7): the refusal is
        logged at error level and, like a refused value, stops every
        ``fmi2DoStep`` (fmi2Discard) until a valid state is set or fmi2Reset.
        """
        try:
            problem = self._state_problem(state)
        except Exception as exc:                      # noqa: BLE001 - never raise into pythonfmu
            problem = f"it cannot be checked ({type(exc).__name__})"
        if problem is not None:
            message = f"{self.instance_name}: fmi2SetFMUstate: state refused: {problem}"
            self._refused["FMU state"] = message
            self._error(message)
            return
        self._x = np.array(state["x"], dtype=float).reshape(self._n)
        self._x0 = np.array(state["x0"], dtype=float).reshape(self._n)
        self._u = np.array(state["u"], dtype=float).reshape(self._m)
        self._speed = float(state["speed"])
        self._unbalance = np.array(state["unbalance"], dtype=float).reshape(len(self._sites), 2)
        self._angle = float(state["angle"])
        self._time = float(state["time"])
        self._started = bool(state["started"])
        self._mode = state["mode"]
        self._refused = dict(state["refused"])
        self._y = None
