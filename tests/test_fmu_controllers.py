"""Controller FMUs: the discrete LQG of controllers.lq exported both ways (the discrete
PID is covered in test_fmu_native.py / test_fmu_pythonfmu.py). Reference:
python-control's forced response of the same discrete controller."""

import control
import numpy as np
import pytest
from fmpy.validation import validate_fmu

import controllers as ct
import fmu
import rotormodel as rm
from test_fmu_native import Runner, _assert_close, _currents, needs_cc

pytestmark = pytest.mark.fmu


@pytest.fixture(scope="module")
def lqg():
    # a small AMB rotor (shaft, rigid disc, two radial AMBs and a thrust AMB)
    rotor = rm.Rotor(shaft=[rm.ShaftElement(0.05, 0.04, rm.STEEL) for _ in range(8)],
                     discs=[rm.RigidDisc.from_geometry(5, 0.04, 0.15, 0.02, rm.STEEL)],
                     magnetic_bearings=[rm.MagneticBearing("amb_a", 1, k_i=100.0, k_s=2e5),
                                        rm.MagneticBearing("amb_b", 7, k_i=100.0, k_s=2e5),
                                        rm.MagneticBearing("amb_z", 0, axes=("z",), k_i=100.0,
                                                           k_s=1e5)])
    # structural damping: undamped torsional modes the AMBs cannot move admit no LQR
    reduced = rm.reduce(rotor.assemble(), cutoff_hz=2000.0, modal_damping=1e-3)
    return ct.lq(reduced.state_space(0.0), dt=1e-4, name="lqg")


@needs_cc
@pytest.mark.parametrize("kind", ["native-2.0", "native-3.0", "pythonfmu"])
def test_discrete_lqg_fmu(lqg, tmp_path, kind):
    path = tmp_path / "lqg.fmu"
    if kind == "pythonfmu":
        fmu.export_pythonfmu(lqg, path)
    else:
        fmu.export_native(lqg, path, fmi_version=kind.split("-")[1])
    assert validate_fmu(str(path)) == []
    n = 80
    E = _currents(n, lqg.ninputs, seed=4, amplitude=1e-5)     # sensor readings [m]
    r = Runner(str(path)).init()
    Y = r.run(E, lqg.dt)
    r.free()
    ref = control.forced_response(lqg, np.arange(n) * lqg.dt, E.T).outputs.T
    _assert_close(Y, ref)


def test_lq_on_undamped_uncontrollable_modes_says_what_to_do():
    # without structural damping the shaft's torsional modes sit on the imaginary axis and
    # the AMBs cannot move them: no stabilizing Riccati solution exists; the error says why
    rotor = rm.Rotor(shaft=[rm.ShaftElement(0.05, 0.04, rm.STEEL) for _ in range(8)],
                     magnetic_bearings=[rm.MagneticBearing("amb_a", 1, k_i=100.0, k_s=2e5),
                                        rm.MagneticBearing("amb_b", 7, k_i=100.0, k_s=2e5),
                                        rm.MagneticBearing("amb_z", 0, axes=("z",), k_i=100.0,
                                                           k_s=1e5)])
    reduced = rm.reduce(rotor.assemble(), cutoff_hz=20000.0)
    with pytest.raises(ValueError, match="modal_damping"):
        ct.lq(reduced.state_space(0.0))
