"""The end-to-end demo: what ``rotormodel demo`` writes.

At this stage of the project it builds the built-in bladed-shaft rotor (one
row of the paper's example-2 blades, with stagger), and beside it the same
rotor with the row replaced by a rigid disc of equal mass and inertia, the
usual rigid-disc model. It computes modes at rest and at the top speed and the
Campbell diagram with critical speeds, and writes plots, a JSON summary and a
Markdown report that says what the rigid-disc model misses.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

SPEED_MAX = 3000.0
"""Top speed of the demo sweep [rad/s]."""


def rigid_disc_equivalent(rotor):
    """The rotor with each blade row replaced by a rigid disc of equal mass and inertia."""
    return rotor.rigid_disc_equivalent()


def run_demo(out: Path, *, force: bool = False, progress: bool = True) -> dict:
    """Run the demo into folder ``out``.

    Raises
    ------
    FileExistsError
        If ``out`` exists and is not empty and ``force`` is false (nothing a
        user saved is overwritten without being asked).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .examples import bladed_shaft_rotor

    out = Path(out)
    if out.exists() and any(out.iterdir()) and not force:
        raise FileExistsError(f"{out} exists and is not empty; use --force to write into it")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rotor = bladed_shaft_rotor()
    model = rotor.assemble()
    rigid = rigid_disc_equivalent(rotor).assemble()
    n_modes = 12
    rest = model.modes(0.0, n_modes=n_modes)
    top = model.modes(SPEED_MAX, n_modes=n_modes)
    top_rigid = rigid.modes(SPEED_MAX, n_modes=n_modes)
    speeds = np.linspace(0.0, SPEED_MAX, 61)
    camp = model.campbell(speeds, n_modes=n_modes, progress=progress)
    crit = camp.critical_speeds()
    files = []
    ax = camp.plot()
    ax.set_title("Campbell diagram, bladed-shaft example (FE blade row)")
    ax.figure.savefig(out / "campbell.png", dpi=120, bbox_inches="tight")
    plt.close(ax.figure)
    files.append("campbell.png")
    lateral = [i for i in range(top.n_modes) if top.family[i] == "lateral" and not top.is_rigid_body[i]]
    fig, axes = plt.subplots(2, 2, figsize=(11, 6), constrained_layout=True)
    for a, i in zip(axes.ravel(), lateral[:4]):
        top.plot(i, ax=a)
        a.title.set_fontsize(8)
    fig.savefig(out / "mode_shapes.png", dpi=110)
    plt.close(fig)
    files.append("mode_shapes.png")

    blade_modes = [(float(f), d) for f, d in zip(top.frequencies_hz, top.dominant) if d.startswith("row")]
    summary = {
        "rotor": "bladed-shaft (built-in example)",
        "n_dofs": model.n_dofs,
        "n_dofs_rigid_disc_model": rigid.n_dofs,
        "speed_max": SPEED_MAX,
        "modes_at_rest_hz": rest.frequencies_hz.round(3).tolist(),
        "modes_at_top_speed_hz": top.frequencies_hz.round(3).tolist(),
        "modes_at_top_speed_rigid_disc_model_hz": top_rigid.frequencies_hz.round(3).tolist(),
        "blade_dominated_modes_at_top_speed": [{"frequency_hz": round(f, 3), "dominant": d}
                                               for f, d in blade_modes],
        "critical_speeds": [{"speed": round(c.speed, 2), "speed_rpm": round(c.speed_rpm, 1),
                             "frequency_hz": round(c.frequency_hz, 3), "whirl": c.whirl}
                            for c in crit],
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    files.append("summary.json")
    fmax = top_rigid.frequencies_hz.max()
    lines = [
        "# rotormodel demo report", "",
        f"Rotor: built-in bladed-shaft example ({model.n_dofs} DOFs with the FE blade row; "
        f"{rigid.n_dofs} DOFs for the rigid-disc model), speed range 0-{SPEED_MAX:.0f} rad/s.", "",
        "## Modes at rest", "", "```", rest.table(), "```", "",
        f"## Modes at {SPEED_MAX:.0f} rad/s", "", "```", top.table(), "```", "",
        "## What the rigid-disc model misses", "",
        f"The same rotor with the blade row replaced by a rigid disc of equal mass and inertia, "
        f"at {SPEED_MAX:.0f} rad/s:", "", "```", top_rigid.table(), "```", "",
        f"Modes of the bladed model dominated by the blades below {fmax:.0f} Hz, absent from the "
        "rigid-disc model:", "",
    ]
    lines += [f"- {f:.1f} Hz, {d}" for f, d in blade_modes if f <= fmax] or ["- none"]
    lines += ["", "## Synchronous critical speeds (lateral branches)", "",
              "| speed [rad/s] | speed [rpm] | frequency [Hz] | whirl |", "|---|---|---|---|"]
    lines += [f"| {c.speed:.1f} | {c.speed_rpm:.0f} | {c.frequency_hz:.2f} | {c.whirl or c.family} |"
              for c in crit]
    lines += ["", "![Campbell diagram](campbell.png)", "", "![Mode shapes](mode_shapes.png)", ""]
    (out / "report.md").write_text("\n".join(lines))
    files.append("report.md")
    summary["files"] = files
    summary["elapsed_s"] = time.perf_counter() - t0
    return summary
