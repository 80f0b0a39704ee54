"""Low modes whatever the mass and stiffness spread; rigid-body modes from the stiffness.

Sources: the closed-form gyroscopic rigid rotor on springs (Genta, Dynamics
of Rotating Systems, 2005, sec. 4.4); the rigid-body motions of a free body
(translations, rotations) and its torque-free precession (nutation at
``speed Jp / Jt``, Goldstein, Classical Mechanics, sec. 5.6), built here from
the node positions.
"""

import subprocess
import sys
import warnings

import numpy as np
import pytest
import scipy.linalg as la

import rotormodel as rm

DISC_M, DISC_JT, DISC_JP, A, K_BRG, KZ, D_SHAFT = 10.0, 1.0, 1.8, 0.2, 2e4, 1e4, 0.1


def _material(rho):
    return rm.Material(E=2.1e11, rho=rho, nu=0.3)


def _rigid_rotor(rho, n_half):
    """A disc at mid-span of a 0.4 m shaft of density ``rho`` on soft bearings."""
    shaft = [rm.ShaftElement(A / n_half, D_SHAFT, _material(rho)) for _ in range(2 * n_half)]
    return rm.Rotor(shaft=shaft, discs=[rm.RigidDisc(n_half, DISC_M, DISC_JP, DISC_JT)],
                    bearings=[rm.Bearing(0, K_BRG, K_BRG, kzz=KZ),
                              rm.Bearing(2 * n_half, K_BRG, K_BRG, kzz=KZ)],
                    constraints=[rm.Constraint(0, ("rz",))])


def _closed_form(rho, speed):
    """Translational sqrt(2k/m), conical roots of Jt w^2 -/+ Jp W w - 2 k a^2 = 0,
    axial sqrt(2 kz / m); the shaft counts as a rigid cylinder (translation and
    rotary inertia)."""
    s = rm.ShaftElement(2 * A, D_SHAFT, _material(rho))
    m = DISC_M + s.mass
    jt = DISC_JT + s.mass * (2 * A) ** 2 / 12 + rho * s.second_moment * 2 * A
    jp = DISC_JP + rho * s.polar_moment * 2 * A
    trans = np.sqrt(2 * K_BRG / m)
    root = np.sqrt((jp * speed) ** 2 + 8 * K_BRG * A**2 * jt)
    return sorted([trans, trans, (jp * speed + root) / (2 * jt), (-jp * speed + root) / (2 * jt)]), \
        np.sqrt(2 * KZ / m)


# n_half = 2: 30 DOFs, dense blocks; n_half = 20: a 164-DOF lateral block, projected
@pytest.mark.parametrize("n_half", [2, 20])
@pytest.mark.parametrize("rho", [1e-6, 1e-3, 1.0, 7800.0])
@pytest.mark.parametrize("speed", [0.0, 150.0])
def test_light_shaft_rigid_rotor_against_closed_form(rho, n_half, speed):
    # Tolerance 0.1 % (docs/validation.md, rigid rotor on springs); the shaft's flexibility (bearing / shaft
    # bending stiffness ~ 1e-4) is the model's own error. With density 1e-6
    # the shaft modes lie near 1e8 Hz, 1e7 above the 10-20 Hz rigid-rotor
    # modes: they must still come out, not as zeros and not as warnings.
    model = _rigid_rotor(rho, n_half).assemble()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        res = model.modes(speed, n_modes=6)
    assert res.n_rigid_body == 0
    lat, axial = _closed_form(rho, speed)
    f = res.frequencies_hz * 2 * np.pi
    fam = np.array(res.family)
    np.testing.assert_allclose(sorted(f[fam == "lateral"]), lat, rtol=1e-3)
    np.testing.assert_allclose(f[fam == "axial-torsional"][0], axial, rtol=1e-3)


def test_light_shaft_dense_path_of_a_large_block():
    # the dense solve of the whole 164-DOF lateral block (no Ritz basis) also
    # resolves the rigid-rotor modes under 1e8 Hz shaft modes
    model = _rigid_rotor(1e-6, 20).assemble()
    res = model.modes(150.0, n_modes=6, method="dense")
    lat, _ = _closed_form(1e-6, 150.0)
    f = res.frequencies_hz * 2 * np.pi
    np.testing.assert_allclose(sorted(f[np.array(res.family) == "lateral"]), lat, rtol=1e-3)


# ---------------------------------------------------------------- free rotor

L_FREE, N_FREE = 0.3, 6


def _free_rotor():
    shaft = [rm.ShaftElement(L_FREE / N_FREE, 0.08, _material(7800.0)) for _ in range(N_FREE)]
    return rm.Rotor(shaft=shaft, discs=[rm.RigidDisc(N_FREE // 2, DISC_M, DISC_JP, DISC_JT)])


def _rigid_motions(model):
    """The six rigid-body motions on the shaft DOFs, from the node positions:
    x, y, z translations, rotation about Z, tilts about X and Y through the
    origin (small rotation a about X: dy = -z a; about Y: dx = z a)."""
    z = model.node_positions
    R = np.zeros((model.n_dofs, 6))
    for n, zn in enumerate(z):
        idx = {d: model.dofs.index(f"{d}_{n}") for d in ("x", "y", "z", "rx", "ry", "rz")}
        R[idx["x"], 0] = R[idx["y"], 1] = R[idx["z"], 2] = R[idx["rz"], 3] = 1.0
        R[idx["rx"], 4], R[idx["y"], 4] = 1.0, -zn
        R[idx["ry"], 5], R[idx["x"], 5] = 1.0, zn
    return R


def _inertia():
    """Jp and Jt (about the mid-span centre of mass) of disc and shaft as rigid bodies."""
    s = rm.ShaftElement(L_FREE, 0.08, _material(7800.0))
    jp = DISC_JP + 7800.0 * s.polar_moment * L_FREE
    jt = DISC_JT + s.mass * L_FREE**2 / 12 + 7800.0 * s.second_moment * L_FREE
    return jp, jt


def _in_span(V, R):
    """Largest relative part of the columns of V outside span(R)."""
    Q, _ = np.linalg.qr(R)
    out = V - Q @ (Q.conj().T @ V)
    return float(np.max(np.linalg.norm(out, axis=0) / np.linalg.norm(V, axis=0)))


@pytest.mark.parametrize("method", ["dense", "projected"])
def test_free_rotor_has_six_exact_rigid_body_modes_at_rest(method):
    model = _free_rotor().assemble()
    R = _rigid_motions(model)
    # the motions built above are rigid: K R = 0 to round-off
    assert np.abs(model.K @ R).max() < 1e-9 * abs(model.K).max()
    res = model.modes(0.0, n_modes=8, method=method)
    assert res.n_rigid_body == 6
    fam = np.array(res.family)[res.is_rigid_body]
    assert sorted(fam) == ["axial-torsional"] * 2 + ["lateral"] * 4
    assert _in_span(res.mode_shapes[:, res.is_rigid_body], R) < 1e-8
    assert np.all(res.frequencies_hz[res.is_rigid_body] == 0.0)
    assert res.frequencies_hz[~res.is_rigid_body].min() > 100.0     # the flexible modes


@pytest.mark.parametrize("method", ["dense", "projected"])
@pytest.mark.parametrize("speed", [100.0, 400.0])
def test_spinning_free_rotor_precession_and_nutation(speed, method):
    # Spinning, the two tilts are one zero-frequency precession and the
    # nutation at speed Jp / Jt (torque-free symmetric top); translations,
    # axial motion and torsion stay zero: five rigid-body modes. Tolerance
    # 1e-3: the shaft is stiff (first bending near 1 kHz), its flexibility
    # lowers the nutation by ~(nutation / bending)^2.
    model = _free_rotor().assemble()
    res = model.modes(speed, n_modes=8, method=method)
    assert res.n_rigid_body == 5
    fam = np.array(res.family)
    assert sorted(fam[res.is_rigid_body]) == ["axial-torsional"] * 2 + ["lateral"] * 3
    assert _in_span(res.mode_shapes[:, res.is_rigid_body], _rigid_motions(model)) < 1e-8
    jp, jt = _inertia()
    nutation = speed * jp / jt
    f = res.frequencies_hz * 2 * np.pi
    k = int(np.argmin(np.abs(f - nutation)))
    assert fam[k] == "lateral" and not res.is_rigid_body[k]
    assert f[k] == pytest.approx(nutation, rel=1e-3)
    assert res.whirl[k] == "forward"


def test_null_space_sparse_and_dense_agree(monkeypatch):
    # the sparse (shift-invert) null-space search finds the dense one's space
    from rotormodel import modal

    K = _free_rotor().assemble().K
    dense = modal.stiffness_null_space(K.toarray())
    from rotormodel import null_space

    monkeypatch.setattr(null_space, "DENSE_NULL_LIMIT", 10)    # read where it is defined
    sparse = modal.stiffness_null_space(K)
    assert dense.shape[1] == sparse.shape[1] == 6
    assert _in_span(sparse, dense) < 1e-8


# ---------------------------------------------------------------- absurd data

@pytest.mark.parametrize("rho, length, name", [
    (1e300, 0.05, r"shaft\[0\]\.material\.rho = 1e\+300"),
    (7800.0, 1e300, r"shaft\[0\]\.length = 1e\+300"),
    (7800.0, 1e-300, r"shaft\[0\]\.length = 1e-300"),
])
def test_absurd_data_is_refused_naming_the_parameter(rho, length, name):
    shaft = [rm.ShaftElement(length, 0.05, _material(rho)) for _ in range(4)]
    rotor = rm.Rotor(shaft=shaft, discs=[rm.RigidDisc(2, 10.0, 1.8, 1.0)],
                     bearings=[rm.Bearing(0, 1e6, 1e6, kzz=1e6), rm.Bearing(4, 1e6, 1e6)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)     # numpy's overflow notes
        with pytest.raises(ValueError, match=name):
            rotor.assemble().modes(0.0, n_modes=4)


def test_absurd_density_from_the_cli_exits_2(tmp_path):
    from rotormodel.cli import main

    text = """schema_version = 1
name = "absurd"
[materials.lead]
E = 2.0e11
rho = 1.0e300
[[shaft]]
length = 0.5
outer_diameter = 0.05
material = "lead"
n_elements = 4
[[bearings]]
node = 0
kxx = 1.0e6
kyy = 1.0e6
kzz = 1.0e6
[[bearings]]
node = 4
kxx = 1.0e6
kyy = 1.0e6
"""
    path = tmp_path / "absurd.toml"
    path.write_text(text)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        assert main(["modes", "--rotor", str(path)]) == 2


def test_low_modes_vectors_by_inverse_iteration_are_eigenvectors():
    # A free-free spinning shaft (rigid-body modes deflated) solved with the
    # eigenvalues alone and one step of inverse iteration per mode: every
    # flexible pair must satisfy (s^2 M + s D + K) phi = 0 (independent
    # criterion: the normwise backward error, computed here) to 1e-11 for the
    # elastic modes and 1e-7 for the slow gyroscopic precession at 4.5 rad/s,
    # whose eigenvalue round-off bounds it (the eigenvector path reaches 1e-7
    # there too), and every eigenvalue must equal the shifted dense companion
    # solve built here to 1e-8.
    from rotormodel.low_modes import low_modes
    from rotormodel.null_space import stiffness_null_space

    shaft = [rm.ShaftElement(0.05, 0.04, _material(7800.0)) for _ in range(8)]
    model = rm.Rotor(shaft=shaft).assemble()
    w = 300.0
    M, C, K = (X.toarray() for X in model.dynamic_matrices(w))
    N = stiffness_null_space(K)
    s, Phi, rigid = low_modes(M, C, K, N, 10, vectors="inverse")
    n = M.shape[0]
    # reference: with s = p + sigma (sigma = -1 rad/s, real, below every mode)
    # K + sigma C + sigma^2 M is regular, and the largest 1/p of its companion
    # matrix are the low modes to full relative accuracy
    sigma = -1.0
    X = la.solve(K + sigma * C + sigma**2 * M, np.hstack([M, C + 2 * sigma * M]))
    mu = la.eigvals(np.block([[np.zeros((n, n)), np.eye(n)], [-X[:, :n], -X[:, n:]]]))
    ref = 1.0 / mu[np.abs(mu) > 0.0] + sigma
    flex = ~rigid
    assert np.count_nonzero(flex) >= 4
    for x, phi in zip(s[flex], Phi[:, flex].T):
        r = (x**2 * M + x * C + K) @ phi
        scale = abs(x) ** 2 * np.linalg.norm(M @ phi) + abs(x) * np.linalg.norm(C @ phi) + np.linalg.norm(K @ phi)
        assert np.linalg.norm(r) / scale < (1e-11 if abs(x) > 100.0 else 1e-7)
        assert np.min(np.abs(ref - x)) / abs(x) < 1e-8
    with pytest.raises(ValueError, match="vectors = 'all'"):
        low_modes(M, C, K, N, 10, vectors="all")


def _chain(n, mass, k, fixed):
    """``n`` equal masses joined by ``n - 1`` equal springs; ``fixed``: a spring to ground at one end."""
    M = mass * np.eye(n)
    K = np.zeros((n, n))
    for i in range(n - 1):
        K[np.ix_([i, i + 1], [i, i + 1])] += k * np.array([[1.0, -1.0], [-1.0, 1.0]])
    if fixed:
        K[0, 0] += k
    return M, K


@pytest.mark.parametrize("fixed", [False, True])
def test_undamped_low_modes_of_a_spring_chain_against_closed_form(fixed):
    # Independent reference: the lumped chain's closed form (e.g. Meirovitch,
    # Fundamentals of Vibrations, 2001, sec. 8.10). Free-free:
    # omega_j = 2 sqrt(k/m) sin(j pi / (2 n)), j = 0 (rigid) .. n-1; one end
    # on a spring of the same k to ground: omega_j = 2 sqrt(k/m)
    # sin((2j - 1) pi / (2 (2n + 1))), j = 1..n (masses 1e-6 kg, springs 1e9
    # N/m: frequencies up to 6e7 rad/s). Tolerance 1e-10 relative.
    from rotormodel.low_modes import undamped_low_modes
    from rotormodel.null_space import stiffness_null_space

    n, mass, k = 12, 1e-6, 1e9
    M, K = _chain(n, mass, k, fixed)
    s, Phi, rigid = undamped_low_modes(M, K, stiffness_null_space(K), 6)
    j = np.arange(1, 7) if fixed else np.arange(0, 6)
    arg = (2 * j - 1) * np.pi / (2 * (2 * n + 1)) if fixed else j * np.pi / (2 * n)
    ref = 2.0 * np.sqrt(k / mass) * np.sin(arg)
    assert np.count_nonzero(rigid) == (0 if fixed else 1) and np.all(s[rigid] == 0.0)
    assert np.all(s.real == 0.0)
    np.testing.assert_allclose(s.imag[~rigid], ref[ref > 0.0], rtol=1e-10)
    # the vectors are modes: (K - omega^2 M) phi = 0 (relative to |K phi|; for
    # the rigid one, to |K| |phi|), unit 2-norm
    res = np.linalg.norm(K @ Phi + (M @ Phi) * (s**2)[None, :], axis=0)
    assert np.all(res[~rigid] <= 1e-10 * np.linalg.norm(K @ Phi[:, ~rigid], axis=0))
    assert np.all(res[rigid] <= 1e-13 * np.linalg.norm(K, 2))
    np.testing.assert_allclose(np.linalg.norm(Phi, axis=0), 1.0, rtol=1e-12)


def test_undamped_low_modes_leave_what_they_cannot_trust():
    # A stiffness that is not positive definite off its null space (a negative
    # spring: no real frequency) is handed back (None) for the general path,
    # and the sweep's dense part then gives the unstable real pair of the
    # general solve: s = +/- sqrt(k/m) with k/m = 4 for the mode found here.
    from rotormodel.low_modes import undamped_low_modes
    from rotormodel.null_space import stiffness_null_space
    from rotormodel.sweep_blocks import _dense_part

    M, K = np.eye(2), np.array([[-4.0, 0.0], [0.0, 9.0]])
    assert undamped_low_modes(M, K, stiffness_null_space(K), 2) is None
    s, _, _ = _dense_part(M, np.zeros((2, 2)), K, 2)
    assert np.min(np.abs(s - 2.0)) < 1e-12 or np.min(np.abs(s + 2.0)) < 1e-12
