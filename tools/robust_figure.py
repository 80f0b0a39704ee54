"""docs/images/robust_stagger.png: the robust study of the paper's stagger case.

    python tools/robust_figure.py [--samples 128]
"""

from __future__ import annotations

import argparse
from pathlib import Path


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=128)
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    from controllers.examples import staggered_rotor, warning_case
    from controllers.robust import Parameter, robust

    params = [Parameter("row1", "stagger", 0.0, 0.9),
              Parameter("rotor", "modal_damping", 1e-4, 1e-3, "log-uniform")]
    ctrl = warning_case(0.45, 1e-3).controller
    rep = robust(staggered_rotor(0.0), ctrl, [0.0, 1000.0, 2000.0, 3000.0], params,
                 reduction=dict(cutoff_hz=2500.0, modal_damping=1e-3), samples=args.samples,
                 worst_starts=2, progress=True)
    print(rep.summary())
    axes = rep.plot()
    out = Path(__file__).resolve().parents[1] / "docs" / "images" / "robust_stagger.png"
    axes[0].figure.savefig(out, dpi=90, bbox_inches="tight")
    print(f"written {out}")


if __name__ == "__main__":
    main()
