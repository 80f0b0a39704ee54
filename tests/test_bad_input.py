"""Bad input raises ValueError naming the parameter, its value and what is allowed."""

import math

import numpy as np
import pytest

import rotormodel as rm

STEEL = rm.Material(E=2.1e11, rho=7800.0)


@pytest.mark.parametrize("kwargs,match", [
    (dict(E=-1.0, rho=7800.0), r"Material\.E = -1\.0: must be > 0"),
    (dict(E=2e11, rho=0.0), r"Material\.rho = 0\.0: must be > 0"),
    (dict(E=math.nan, rho=7800.0), r"Material\.E = nan: must be finite"),
    (dict(E=2e11, rho=7800.0, nu=0.5), r"Material\.nu = 0\.5: must lie in"),
    (dict(E=2e11, rho=7800.0, G=-3.0), r"Material\.G = -3\.0: must be > 0"),
    (dict(E="steel", rho=7800.0), r"Material\.E = 'steel': expected a finite number"),
])
def test_material(kwargs, match):
    with pytest.raises(ValueError, match=match):
        rm.Material(**kwargs)


@pytest.mark.parametrize("args,kwargs,match", [
    ((0.0, 0.05, STEEL), {}, r"ShaftElement\.length = 0\.0: must be > 0 \[m\]"),
    ((-0.1, 0.05, STEEL), {}, r"ShaftElement\.length = -0\.1"),
    ((0.1, -0.05, STEEL), {}, r"ShaftElement\.outer_diameter = -0\.05"),
    ((0.1, 0.05, STEEL), dict(inner_diameter=0.05), r"inner_diameter = 0\.05: must be smaller than outer_diameter"),
    ((0.1, 0.05, STEEL), dict(inner_diameter=0.06), r"inner_diameter = 0\.06"),
    ((0.1, math.inf, STEEL), {}, r"outer_diameter = inf: must be finite"),
    ((0.1, 0.05, "steel"), {}, r"ShaftElement\.material = 'steel': expected a Material"),
])
def test_shaft_element(args, kwargs, match):
    with pytest.raises(ValueError, match=match):
        rm.ShaftElement(*args, **kwargs)


def test_discs_bearings_constraints():
    with pytest.raises(ValueError, match=r"RigidDisc\.mass = 0\.0: must be > 0"):
        rm.RigidDisc(0, 0.0, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"RigidDisc\.polar_inertia = nan"):
        rm.RigidDisc(0, 1.0, math.nan, 1.0)
    with pytest.raises(ValueError, match=r"RigidDisc\.node = -1: outside the shaft"):
        rm.RigidDisc(-1, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"RigidDisc\.node = 1\.5: expected an integer"):
        rm.RigidDisc(1.5, 1.0, 1.0, 1.0)
    with pytest.raises(ValueError, match=r"inner_diameter = 0\.3: must be smaller"):
        rm.RigidDisc.from_geometry(0, 0.3, 0.2, 0.01, STEEL)
    with pytest.raises(ValueError, match=r"Bearing\.kxx = -1\.0: must be >= 0 \[N/m\]"):
        rm.Bearing(0, -1.0, 1.0)
    with pytest.raises(ValueError, match=r"Bearing\.kxy = nan"):
        rm.Bearing(0, 1.0, 1.0, kxy=math.nan)
    with pytest.raises(ValueError, match=r"Bearing\.cyy = -5\.0"):
        rm.Bearing(0, 1.0, 1.0, cyy=-5.0)
    with pytest.raises(ValueError, match=r"Constraint\.dofs = \('x', 'q'\): each must be one of"):
        rm.Constraint(0, ("x", "q"))


def test_node_outside_the_shaft():
    shaft = [rm.ShaftElement(0.1, 0.05, STEEL)] * 3
    with pytest.raises(ValueError, match=r"Rotor\.discs\[0\] \(RigidDisc\)\.node = 4: outside the shaft, allowed 0\.\.3"):
        rm.Rotor(shaft=shaft, discs=[rm.RigidDisc(4, 1.0, 0.1, 0.05)])
    with pytest.raises(ValueError, match=r"Rotor\.bearings\[1\] \(Bearing\)\.node = 7"):
        rm.Rotor(shaft=shaft, bearings=[rm.Bearing(0, 1e6, 1e6), rm.Bearing(7, 1e6, 1e6)])
    with pytest.raises(ValueError, match=r"Rotor\.shaft = \(\): at least one"):
        rm.Rotor(shaft=[])


def test_analysis_arguments():
    model = rm.Rotor(shaft=[rm.ShaftElement(0.1, 0.05, STEEL)] * 4,
                     bearings=[rm.Bearing(0, 1e6, 1e6), rm.Bearing(4, 1e6, 1e6)]).assemble()
    with pytest.raises(ValueError, match=r"Model\.modes\.speed = nan: must be finite"):
        model.modes(speed=math.nan)
    with pytest.raises(ValueError, match=r"n_modes = 0: expected a positive integer"):
        model.modes(n_modes=0)
    with pytest.raises(ValueError, match=r"n_modes = 1000: the model has only 30 free DOFs"):
        model.modes(n_modes=1000)
    with pytest.raises(ValueError, match=r"method = 'fast'"):
        model.modes(method="fast")
    with pytest.raises(ValueError, match=r"speeds: must be strictly ascending"):
        model.campbell([0.0, 100.0, 50.0])
    with pytest.raises(ValueError, match=r"speeds: must be finite"):
        model.campbell([0.0, np.inf])
    with pytest.raises(ValueError, match=r"DOF label 'x_9' is not in the model"):
        model.dofs.index("x_9")


def test_unsupported_rotor_static_deflection_needs_supports():
    # A free rotor has a singular stiffness: a static solve must say so, not return NaN.
    free = rm.Rotor(shaft=[rm.ShaftElement(0.1, 0.05, STEEL)] * 4).assemble()
    with pytest.raises(ValueError, match=r"singular \(6 rigid-body modes are not held\)"):
        free.static_deflection({"y_2": -100.0})
    held = rm.Rotor(shaft=[rm.ShaftElement(0.1, 0.05, STEEL)] * 4,
                    constraints=[rm.Constraint(0, ("x", "y", "z", "rz")), rm.Constraint(4, ("x", "y"))]).assemble()
    q = held.static_deflection({"y_2": -100.0})
    # closed form: pinned-pinned beam, central load, Euler-Bernoulli + shear deflection
    e = held.rotor.shaft[0]
    L = 0.4
    eb = 100.0 * L**3 / (48 * STEEL.E * e.second_moment)
    shear = 100.0 * L / (4 * e.shear_coefficient * STEEL.shear_modulus * e.area)
    assert q["y_2"] == pytest.approx(-(eb + shear), rel=1e-9)


@pytest.mark.parametrize("name,kind", [("q", "npz"), ("q.dat", "npz"), ("q.npz", "npz"),
                                       ("p", "plot"), ("p.pdf", "plot"), ("p.PNG", "plot")])
def test_output_names_are_what_numpy_and_matplotlib_write(name, kind, tmp_path):
    # reference: the file numpy.savez / Figure.savefig really create from the same name
    from rotormodel.cli import output_file

    resolved = output_file(tmp_path / name, force=False, kind=kind)
    if kind == "npz":
        np.savez(str(tmp_path / name), a=np.zeros(1))
    else:
        from matplotlib.figure import Figure

        Figure().savefig(str(tmp_path / name))
    assert [p.name for p in tmp_path.iterdir()] == [resolved.name]
    with pytest.raises(FileExistsError, match=rf"{resolved.name} exists; use --force"):
        output_file(tmp_path / name, force=False, kind=kind)
    assert output_file(tmp_path / name, force=True, kind=kind) == resolved


def test_output_names_refused(tmp_path):
    from rotormodel.cli import output_file

    with pytest.raises(ValueError, match=r"--plot .*: is a folder; give a file name"):
        output_file(tmp_path, force=True, flag="--plot")
    with pytest.raises(ValueError, match=r"folder .*nowhere does not exist"):
        output_file(tmp_path / "nowhere" / "c.png", force=False)
    with pytest.raises(ValueError, match=r"matplotlib cannot write '\.txt' files"):
        output_file(tmp_path / "c.txt", force=False)
