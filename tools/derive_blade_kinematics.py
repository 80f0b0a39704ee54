"""Offline sympy derivation and check of the blade-row kinetic energy.

Derives, from the exact kinematics of a blade section (no linearization by
hand), the second-order kinetic energy of the row per unit mass and radial
length, averaged over the blade angle (the blade sum of ``N >= 3`` blades is
``N`` times that average), and checks the element matrices of
``rotormodel.elements.blade_row`` against it::

    P = C + Rx(rx) Ry(ry) Rz(th + rz) (r + u, v, w)
    u = ux cos th + uy sin th
    v = v0 + vy cos th - vx sin th
    w = w0 - wy cos th + wx sin th,      d th / dt = speed

    T2 = 1/2 qd^T Md qd + qd^T Nd q + 1/2 q^T Hd q    (point variables)

The point variables are the hub DOFs and the values of the coefficient
fields at the section. ``M = N int rho A Phi^T Md Phi dr`` and so on, with
``Phi`` the radial shape functions; the check rebuilds M, G = (N - N^T)/speed
and M_ni = H / speed^2 for a one-element row this way (its own Gauss rule)
and compares them with ``blade_row_matrices``.

Run: ``/work/venv/bin/python tools/derive_blade_kinematics.py``.
"""

import numpy as np
import sympy as sp

HUB = ["x", "y", "z", "rx", "ry", "rz"]
FIELDS = ["ux", "uy", "vx", "vy", "wx", "wy", "v0", "w0"]


def derive():
    """Angle-averaged Hessian blocks (Md, Nd, Hd) of T = 1/2 |dP/dt|^2 at rest.

    ``dP/dt`` is formed exactly with sympy; at ``q = q' = 0`` the Hessian of
    ``T`` is ``J^T J + sum_k V0_k d2(dP_k/dt)``, with ``J`` the Jacobian of
    the velocity and ``V0`` the rigid spin velocity, which keeps the
    expressions small. The average over the blade angle is exact integration.
    """
    t, W, r = sp.symbols("t speed r", real=True)
    names = HUB + FIELDS
    qf = {n: sp.Function(n)(t) for n in names}
    th = sp.Function("theta")(t)
    qs = sp.symbols(" ".join(names), real=True)
    qds = sp.symbols(" ".join(n + "_d" for n in names), real=True)
    ths = sp.Symbol("th", real=True)

    def rot(axis, a):
        c, s = sp.cos(a), sp.sin(a)
        return {0: sp.Matrix([[1, 0, 0], [0, c, -s], [0, s, c]]),
                1: sp.Matrix([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
                2: sp.Matrix([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]

    co, si = sp.cos(th), sp.sin(th)
    u = qf["ux"] * co + qf["uy"] * si
    v = qf["v0"] + qf["vy"] * co - qf["vx"] * si
    w = qf["w0"] - qf["wy"] * co + qf["wx"] * si
    P = (sp.Matrix([qf["x"], qf["y"], qf["z"]])
         + rot(0, qf["rx"]) * rot(1, qf["ry"]) * rot(2, th + qf["rz"]) * sp.Matrix([r + u, v, w]))
    Pd = P.diff(t)
    sub = {sp.Derivative(th, t): W}
    sub.update({sp.Derivative(qf[n], t): qd for n, qd in zip(names, qds)})
    Pd = Pd.subs(sub).subs({qf[n]: s for n, s in zip(names, qs)}).subs(th, ths)
    allv = list(qs) + list(qds)
    zero = {v_: 0 for v_ in allv}
    V0 = Pd.subs(zero)
    J = Pd.jacobian(allv).subs(zero)
    H = J.T * J
    for k in range(3):
        if sp.simplify(V0[k]) != 0:
            H += V0[k] * sp.hessian(Pd[k], allv).subs(zero)
    avg = H.applyfunc(lambda e_: sp.simplify(
        sp.integrate(sp.expand(e_), (ths, 0, 2 * sp.pi)) / (2 * sp.pi)))
    n = len(names)
    Md, Nd, Hd = avg[n:, n:], avg[n:, :n], avg[:n, :n]
    X, Xd = sp.Matrix(qs), sp.Matrix(qds)
    T2 = sp.expand((Xd.T * Md * Xd / 2 + Xd.T * Nd * X + X.T * Hd * X / 2)[0])
    return T2, Md, Nd, Hd, (W, r)


def check(Md, Nd, Hd, syms):
    import warnings
    import rotormodel as rm
    from rotormodel.elements.blade_row import BladeRow, blade_row_matrices
    W, rs = syms
    speed = 3.0
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        row = BladeRow(5, 0.4, 1.1, (2e-3, 1e-3), 1e-7, 3e-7, 0.3, rm.Material(1e9, 900.0), 1)
    f = {k: sp.lambdify(rs, M.subs(W, speed), "numpy") for k, M in
         (("M", Md), ("N", Nd), ("H", Hd))}
    r0, h = row.root_radius, row.tip_radius - row.root_radius
    xg, wg = np.polynomial.legendre.leggauss(8)
    xg, wg = (xg + 1) / 2, wg / 2
    n = 6 + 28
    out = {k: np.zeros((n, n)) for k in f}
    node = {"ux": [0], "uy": [1], "vx": [2, 3], "vy": [4, 5], "wx": [6, 7], "wy": [8, 9],
            "v0": [10, 11], "w0": [12, 13]}
    for x, wq in zip(xg, wg):
        r = r0 + h * x
        rho_a = 900.0 * (2e-3 - 1e-3 * x)
        her = [1 - 3 * x**2 + 2 * x**3, h * (x - 2 * x**2 + x**3), 3 * x**2 - 2 * x**3,
               h * (x**3 - x**2)]
        lin = [1 - x, x]
        Phi = np.zeros((14, n))
        Phi[:6, :6] = np.eye(6)
        for k, fl in enumerate(FIELDS):
            idx = node[fl]
            for nd in (0, 1):
                base = 6 + 14 * nd
                if len(idx) == 1:
                    Phi[6 + k, base + idx[0]] = lin[nd]
                else:
                    Phi[6 + k, base + idx[0]] = her[2 * nd]
                    Phi[6 + k, base + idx[1]] = her[2 * nd + 1]
        for k in out:
            out[k] += row.n_blades * wq * h * rho_a * Phi.T @ np.array(f[k](r), float) @ Phi
    m = blade_row_matrices(row)
    Nm = out["N"]
    errs = {"M": (out["M"], m["M"]), "G": ((Nm - Nm.T) / speed, m["G"]),
            "M_ni": (out["H"] / speed**2, m["M_ni"])}
    ok = True
    for k, (a, b) in errs.items():
        e = np.abs(a - b).max() / np.abs(b).max()
        print(f"  {k:5s} relative difference {e:.2e}")
        ok &= e < 1e-12
    return ok


if __name__ == "__main__":
    T2, Md, Nd, Hd, syms = derive()
    print("Blade-angle average of the second-order kinetic energy per unit mass:")
    print("  T2 =", sp.collect(sp.expand(T2), syms[0]))
    print("check against rotormodel.elements.blade_row.blade_row_matrices:")
    ok = check(Md, Nd, Hd, syms)
    print("OK" if ok else "MISMATCH")
    raise SystemExit(0 if ok else 1)
