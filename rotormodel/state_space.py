"""State-space form of second-order models, as python-control systems.

States are ``x = [q; q']`` of the (reduced or full) coordinates ``q``; with
``D(speed) = C + speed G`` and
``K(speed) = K + K_amb + speed K_c + speed^2 (K_w - M_ni)``::

    A(speed) = [[0, I], [-M^-1 K(speed), -M^-1 D(speed)]]
             = A0 + speed A1 + speed^2 A2
    B = [[0], [M^-1 B_u]],   C = [C_q, 0],   D = 0

python-control (0.10) reserves ``.`` in input and output names for
``"system.signal"`` references, so in python-control systems a signal
``"amb_a.i_x"`` is named ``"amb_a_i_x"`` (:func:`control_name`); the project's
own API, tables and FMU variables use the dotted form and accept both.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la


def control_name(signal: str) -> str:
    """The python-control spelling of a signal name (``"."`` -> ``"_"``)."""
    return signal.replace(".", "_")


@dataclass(frozen=True)
class LPVStateSpace:
    """``A(speed) = A0 + speed A1 + speed^2 A2``, constant ``B``, ``C``.

    Attributes
    ----------
    A0, A1, A2 : ndarray
        State matrices [1/s, 1, s] for speed in rad/s.
    B, C : ndarray
    input_names, output_names, state_names : tuple of str
    """

    A0: np.ndarray
    A1: np.ndarray
    A2: np.ndarray
    B: np.ndarray
    C: np.ndarray
    input_names: tuple
    output_names: tuple
    state_names: tuple

    def A(self, speed: float) -> np.ndarray:
        """State matrix at ``speed`` [rad/s]."""
        return self.A0 + speed * self.A1 + speed**2 * self.A2

    def save(self, path) -> None:
        """Write the family as an ``.npz`` file (``A0, A1, A2, B, C`` and the signal names).

        Read it back with ``numpy.load``; ``A(speed) = A0 + speed A1 + speed^2 A2``.
        """
        np.savez(path, A0=self.A0, A1=self.A1, A2=self.A2, B=self.B, C=self.C,
                 input_names=np.array(self.input_names, dtype=str),
                 output_names=np.array(self.output_names, dtype=str),
                 state_names=np.array(self.state_names, dtype=str))

    def select(self, names, kind: str) -> list[int]:
        """Indices of signals given by name (dotted or python-control spelling)."""
        pool = self.input_names if kind == "input" else self.output_names
        lookup = {n: i for i, n in enumerate(pool)}
        lookup.update({control_name(n): i for i, n in enumerate(pool)})
        if isinstance(names, str):
            names = [names]
        out = []
        for n in names:
            if n not in lookup:
                raise ValueError(f"{kind} {n!r} is not a signal of the plant; its {kind}s are "
                                 f"{list(pool)}")
            out.append(lookup[n])
        return out

    def state_space(self, speed: float, name: str | None = None, *, inputs=None, outputs=None):
        """``control.StateSpace`` at ``speed`` [rad/s] with named signals.

        ``inputs`` / ``outputs`` select a subset of the signals by name.
        """
        import control

        iu = list(range(len(self.input_names))) if inputs is None else self.select(inputs, "input")
        iy = list(range(len(self.output_names))) if outputs is None else self.select(outputs, "output")
        B, C = self.B[:, iu], self.C[iy, :]
        D = np.zeros((C.shape[0], B.shape[1]))
        return control.ss(self.A(speed), B, C, D,
                          inputs=[control_name(self.input_names[i]) for i in iu],
                          outputs=[control_name(self.output_names[i]) for i in iy],
                          states=list(self.state_names), name=name)


def lpv_from_matrices(M, C, G, K, K_w, M_ni, K_amb, B_u, C_q, *, input_names, output_names,
                      coordinate_names, K_c=None) -> LPVStateSpace:
    """Build the LPV state-space family from dense second-order matrices."""
    n = M.shape[0]
    Minv = la.inv(0.5 * (M + M.T))
    Z = np.zeros((n, n))
    I = np.eye(n)
    A0 = np.block([[Z, I], [-Minv @ (K + K_amb), -Minv @ C]])
    Kc = np.zeros_like(K) if K_c is None else K_c
    A1 = np.block([[Z, Z], [-Minv @ Kc, -Minv @ G]])
    A2 = np.block([[Z, Z], [-Minv @ (K_w - M_ni), Z]])
    Bs = np.vstack([np.zeros((n, B_u.shape[1])), Minv @ B_u])
    Cs = np.hstack([C_q, np.zeros((C_q.shape[0], n))])
    states = tuple(coordinate_names) + tuple(f"d({c})/dt" for c in coordinate_names)
    return LPVStateSpace(A0, A1, A2, Bs, Cs, tuple(input_names), tuple(output_names), states)
