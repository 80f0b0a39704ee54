"""Stabilizability and detectability by the modal (Popov-Belevitch-Hautus) test.

A mode ``lambda`` of ``A`` with left eigenvector ``w`` (``w^H A = lambda w^H``)
is uncontrollable from ``B`` when ``w^H B = 0`` (Hautus test; Skogestad and
Postlethwaite, *Multivariable Feedback Control*, 2nd ed., sec. 4.2). The
states are balanced by a diagonal similarity first, so that coordinates and
velocities of very different size (``q`` and ``omega q``) do not hide a mode.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la

CONTROLLABILITY_TOL = 1e-8
"""``|w^H B| / | |w|^T |B| |`` below this counts as uncontrollable [-]."""

MARGINAL_TOL = 1e-6
"""Modes with ``Re(lambda) >= -MARGINAL_TOL max(|lambda|, 1 1/s)`` are marginal or unstable."""


@dataclass(frozen=True)
class BadMode:
    """A mode that fails the test.

    Attributes
    ----------
    eigenvalue : complex
        [1/s].
    measure : float
        ``|w^H B| / | |w|^T |B| |`` (or the dual for observability) [-].
    state : str
        Name of the state with the largest share of the mode's eigenvector.
    """

    eigenvalue: complex
    measure: float
    state: str

    def describe(self) -> str:
        lam = self.eigenvalue
        f = abs(lam.imag) / (2 * np.pi)
        kind = "unstable" if lam.real > MARGINAL_TOL * max(abs(lam), 1.0) else "marginal"
        return (f"{kind} mode s = {lam.real:.4g}{lam.imag:+.4g}j 1/s ({f:.4g} Hz, mostly state "
                f"{self.state!r}, coupling {self.measure:.1e})")


def uncontrollable_modes(A, B, state_names, *, region: str = "closed-rhp") -> list[BadMode]:
    """Modes of ``A`` in ``region`` that ``B`` cannot reach.

    ``region`` is ``"closed-rhp"`` (stabilizability: unstable and marginal
    modes) or ``"imaginary-axis"`` (marginal modes only). Poles at zero
    (rigid-body modes, often a defective pair) are tested on the left null
    space of ``A``, which an SVD gives to full accuracy; the other modes on
    their left eigenvectors ``w``, with ``|w^H B|`` measured against
    ``| |w|^T |B| |`` (the same sum without cancellation): zero for an
    uncontrollable mode, invariant to the scaling of the states, and so not
    falling like ``1 / omega`` for high modes of a second-order plant.
    """
    A = np.asarray(A, float)
    B = np.asarray(B, float)
    n = A.shape[0]
    if n == 0:
        return []
    _, (scale, _) = la.matrix_balance(A, permute=False, separate=True)
    Ab = A * (1 / scale)[:, None] * scale[None, :]
    Bb = B / scale[:, None]
    norm_a = max(np.linalg.norm(Ab, 2), np.finfo(float).tiny)
    norm_b = max(np.linalg.norm(Bb, 2), np.finfo(float).tiny)
    bad = []
    # zero poles: left null space of A
    U, sv, _ = la.svd(Ab)
    null = U[:, sv < 1e-10 * norm_a]
    if null.shape[1]:
        coupling = la.svdvals(null.T @ Bb) / norm_b if Bb.shape[1] else np.zeros(0)
        coupling = np.concatenate([coupling, np.zeros(max(0, null.shape[1] - coupling.size))])
        for c in np.sort(coupling)[:null.shape[1]]:
            if c < CONTROLLABILITY_TOL:
                j = int(np.argmax(np.abs(null).sum(axis=1) * scale))
                bad.append(BadMode(0j, float(c), str(state_names[j])))
    # perturbation of a defective zero pole: about sqrt(eps |A|)
    zero_radius = 10 * np.sqrt(np.finfo(float).eps * norm_a) if null.shape[1] else 0.0
    lam, W, V = la.eig(Ab, left=True, right=True)
    for j, l in enumerate(lam):
        if abs(l) <= zero_radius:
            continue
        marg = MARGINAL_TOL * max(abs(l), 1.0)
        in_region = l.real >= -marg if region == "closed-rhp" else abs(l.real) <= marg
        if not in_region:
            continue
        w = W[:, j]
        total = np.linalg.norm(np.abs(w) @ np.abs(Bb))
        measure = 0.0 if total == 0 else np.linalg.norm(w.conj() @ Bb) / total
        if measure < CONTROLLABILITY_TOL:
            v = np.abs(V[:, j] * scale)
            bad.append(BadMode(complex(l), float(measure), str(state_names[int(np.argmax(v))])))
    return bad


def unobservable_modes(A, C, state_names, *, region: str = "closed-rhp") -> list[BadMode]:
    """Modes of ``A`` in ``region`` that ``C`` cannot see (dual test)."""
    return uncontrollable_modes(np.asarray(A, float).T, np.asarray(C, float).T, state_names,
                                region=region)
