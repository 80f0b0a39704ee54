"""The end-to-end demo: what ``rotormodel demo`` writes.

At this stage of the project it builds the built-in two-disc rotor, computes
its modes at rest and at the top speed, its Campbell diagram with critical
speeds, and writes plots, a JSON summary and a Markdown report.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

SPEED_MAX = 3000.0
"""Top speed of the demo sweep [rad/s]."""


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

    from .examples import two_disc_rotor

    out = Path(out)
    if out.exists() and any(out.iterdir()) and not force:
        raise FileExistsError(f"{out} exists and is not empty; use --force to write into it")
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    rotor = two_disc_rotor()
    model = rotor.assemble()
    rest = model.modes(0.0, n_modes=10)
    top = model.modes(SPEED_MAX, n_modes=10)
    speeds = np.linspace(0.0, SPEED_MAX, 61)
    camp = model.campbell(speeds, n_modes=10, progress=progress)
    crit = camp.critical_speeds()
    files = []
    ax = camp.plot()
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
    summary = {
        "rotor": "two-disc (built-in example)",
        "n_dofs": model.n_dofs,
        "speed_max": SPEED_MAX,
        "modes_at_rest_hz": rest.frequencies_hz.round(3).tolist(),
        "modes_at_top_speed_hz": top.frequencies_hz.round(3).tolist(),
        "critical_speeds": [{"speed": round(c.speed, 2), "speed_rpm": round(c.speed_rpm, 1),
                             "frequency_hz": round(c.frequency_hz, 3), "whirl": c.whirl}
                            for c in crit],
    }
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    files.append("summary.json")
    lines = [
        "# rotormodel demo report", "",
        f"Rotor: built-in two-disc example, {model.n_dofs} DOFs, speed range 0-{SPEED_MAX:.0f} rad/s.", "",
        "## Modes at rest", "", "```", rest.table(), "```", "",
        f"## Modes at {SPEED_MAX:.0f} rad/s", "", "```", top.table(), "```", "",
        "## Synchronous critical speeds", "",
        "| speed [rad/s] | speed [rpm] | frequency [Hz] | whirl |", "|---|---|---|---|",
    ]
    lines += [f"| {c.speed:.1f} | {c.speed_rpm:.0f} | {c.frequency_hz:.2f} | {c.whirl or c.family} |"
              for c in crit]
    lines += ["", "![Campbell diagram](campbell.png)", "", "![Mode shapes](mode_shapes.png)", ""]
    (out / "report.md").write_text("\n".join(lines))
    files.append("report.md")
    summary["files"] = files
    summary["elapsed_s"] = time.perf_counter() - t0
    return summary
