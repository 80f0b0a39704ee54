"""The projected (Ritz) eigen-solver against the dense solve of the full model."""

import numpy as np
import pytest

import rotormodel as rm

STEEL = rm.Material(E=2.1e11, rho=7800.0)


def _rotor(n_el=40, free=False, cross=False, material=STEEL):
    shaft = [rm.ShaftElement(1.2 / n_el, 0.06 if i % 7 else 0.08, material) for i in range(n_el)]
    discs = [rm.RigidDisc.from_geometry(n_el // 4, 0.06, 0.4, 0.05, STEEL),
             rm.RigidDisc.from_geometry(3 * n_el // 4, 0.06, 0.3, 0.08, STEEL)]
    if free:
        return rm.Rotor(shaft=shaft, discs=discs)
    kxy = 2e6 if cross else 0.0
    return rm.Rotor(shaft=shaft, discs=discs,
                    bearings=[rm.Bearing(1, 2e7, 4e7, kzz=5e7, kxy=kxy, kyx=-kxy, cxx=2e3, cyy=1e3, czz=100),
                              rm.Bearing(n_el - 1, 3e7, 3e7, cxx=2e3, cyy=2e3)],
                    constraints=[rm.Constraint(0, ("rz",))])


@pytest.mark.parametrize("speed", [0.0, 1000.0, 4000.0])
@pytest.mark.parametrize("case", ["anisotropic-damped", "cross-coupled", "free-free"])
def test_projected_equals_dense(case, speed):
    # Internal: the residual-checked Ritz projection must reproduce the dense
    # first-order eigenvalues of the full model to 1e-6 relative (issue target).
    rotor = _rotor(free=case == "free-free", cross=case == "cross-coupled")
    model = rotor.assemble()
    n = 14
    d = model.modes(speed, n_modes=n, method="dense")
    p = model.modes(speed, n_modes=n, method="projected")
    assert d.n_rigid_body == p.n_rigid_body
    flex = ~d.is_rigid_body
    rel = np.abs(p.eigenvalues[flex] - d.eigenvalues[flex]) / np.abs(d.eigenvalues[flex])
    assert rel.max() < 1e-6
    assert p.family == d.family
    assert p.whirl == d.whirl


def test_free_free_rigid_body_count_at_speed():
    # At rest: 6 rigid-body modes (x, y, rx, ry, z, rz). Spinning, the two tilts of a
    # free gyroscopic body become one zero-frequency precession and a nutation at
    # Jp/Jt * speed (Euler's equations), so 5 zero-frequency modes remain. A very
    # stiff shaft keeps the flexible modes far above the nutation (their gyroscopic
    # coupling shifts it by ~(nutation / first bending)^2 ~ 1e-5 here).
    model = _rotor(free=True, material=rm.Material(E=2.1e14, rho=7800.0)).assemble()
    assert model.modes(0.0, 10).n_rigid_body == 6
    res = model.modes(300.0, 10)
    assert res.n_rigid_body == 5
    M = model.M
    tz = np.array([1.0 if l.startswith("rz_") else 0.0 for l in model.dofs.labels])
    jp = tz @ (M @ tz)
    # transverse inertia about the centre of mass from the rigid tilt field
    z = np.array([model.node_positions[int(l.split("_")[1])] for l in model.dofs.labels])
    xm = np.array([1.0 if l.startswith("x_") else 0.0 for l in model.dofs.labels])
    mass = xm @ (M @ xm)
    zc = (xm @ (M @ (xm * z))) / mass
    tilt = np.where([l.startswith("x_") for l in model.dofs.labels], z - zc, 0.0) + \
        np.array([1.0 if l.startswith("ry_") else 0.0 for l in model.dofs.labels])
    jt = tilt @ (M @ tilt)
    nut = [f for f, fam, rb in zip(res.frequencies_hz, res.family, res.is_rigid_body)
           if fam == "lateral" and not rb][0]
    assert nut * 2 * np.pi == pytest.approx(jp / jt * 300.0, rel=1e-4)


def test_mode_shape_lookup_and_plots(tmp_path):
    model = _rotor().assemble()
    res = model.modes(2000.0, 6)
    assert res.shape(0, "rz_0") == 0.0  # constrained DOF reads as zero
    z, x, y = res.shaft_deflection(0)
    assert z.size == x.size == 41
    ax = res.plot(0)
    ax.figure.savefig(tmp_path / "mode.png")
    camp = model.campbell(np.linspace(0, 4000, 9), n_modes=6)
    ax = camp.plot()
    ax.figure.savefig(tmp_path / "campbell.png")
    assert (tmp_path / "mode.png").stat().st_size > 1000
    assert (tmp_path / "campbell.png").stat().st_size > 1000
    assert "forward" in res.table() or "backward" in res.table()
