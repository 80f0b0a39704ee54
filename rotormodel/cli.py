"""Command-line interface: thin argparse layer over the library."""

from __future__ import annotations

import argparse
import json
import sys
from datetime import datetime
from pathlib import Path

import numpy as np


def _rotor(args):
    from .examples import example

    return example(args.example)


def _modes_dict(res) -> dict:
    return {
        "speed": res.speed,
        "n_rigid_body": res.n_rigid_body,
        "modes": [
            {"frequency_hz": float(f), "damping_ratio": float(z), "log_decrement": float(d),
             "family": fam, "whirl": w, "rigid_body": bool(rb)}
            for f, z, d, fam, w, rb in zip(res.frequencies_hz, res.damping_ratio, res.log_decrement,
                                           res.family, res.whirl, res.is_rigid_body)
        ],
    }


def cmd_modes(args) -> int:
    res = _rotor(args).assemble().modes(speed=args.speed, n_modes=args.n_modes)
    if args.json:
        print(json.dumps(_modes_dict(res), indent=2))
    else:
        print(f"modes at {args.speed} rad/s ({res.n_rigid_body} rigid-body):")
        print(res.table())
    return 0


def cmd_campbell(args) -> int:
    model = _rotor(args).assemble()
    speeds = np.linspace(0.0, args.speed_max, args.n_speeds)
    camp = model.campbell(speeds, n_modes=args.n_modes, progress=not args.json)
    crit = camp.critical_speeds()
    if args.out:
        out = Path(args.out)
        if out.exists() and not args.force:
            print(f"rotormodel campbell: {out} exists; use --force to overwrite", file=sys.stderr)
            return 2
        ax = camp.plot()
        ax.figure.savefig(out, dpi=120, bbox_inches="tight")
    if args.json:
        print(json.dumps({
            "speeds": camp.speeds.tolist(),
            "frequencies_hz": np.where(np.isnan(camp.frequencies_hz), None, camp.frequencies_hz).tolist(),
            "whirl": list(camp.whirl), "family": list(camp.family),
            "critical_speeds": [{"branch": c.branch, "speed": c.speed, "speed_rpm": c.speed_rpm,
                                 "frequency_hz": c.frequency_hz, "whirl": c.whirl} for c in crit],
        }))
    else:
        for c in crit:
            print(f"critical speed {c.speed:9.1f} rad/s ({c.speed_rpm:8.0f} rpm): branch {c.branch}, "
                  f"{c.frequency_hz:.2f} Hz, {c.whirl or c.family}")
    return 0


def cmd_demo(args) -> int:
    from .demo import run_demo

    out = Path(args.out) if args.out else Path(f"rotormodel-demo-{datetime.now():%Y%m%d-%H%M%S}")
    try:
        summary = run_demo(out, force=args.force, progress=not args.json)
    except FileExistsError as exc:
        print(f"rotormodel demo: {exc}", file=sys.stderr)
        return 2
    if args.json:
        print(json.dumps(summary, indent=2))
    else:
        print(f"demo written to {out}/ in {summary['elapsed_s']:.1f} s: "
              + ", ".join(summary["files"]))
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .examples import EXAMPLES

    p = argparse.ArgumentParser(prog="rotormodel", description="Finite-element rotor models: modes, "
                                "Campbell diagrams and the end-to-end demo.")
    sub = p.add_subparsers(dest="command", required=True)

    def common(sp):
        sp.add_argument("--example", default="two-disc", choices=sorted(EXAMPLES),
                        help="built-in example rotor (default: two-disc)")
        sp.add_argument("--json", action="store_true", help="machine-readable output on stdout")

    sp = sub.add_parser("modes", help="damped modes at one speed")
    common(sp)
    sp.add_argument("--speed", type=float, default=0.0, help="spin speed [rad/s]")
    sp.add_argument("--n-modes", type=int, default=10)
    sp.set_defaults(func=cmd_modes)

    sp = sub.add_parser("campbell", help="Campbell diagram and critical speeds")
    common(sp)
    sp.add_argument("--speed-max", type=float, default=3000.0, help="highest speed [rad/s]")
    sp.add_argument("--n-speeds", type=int, default=51)
    sp.add_argument("--n-modes", type=int, default=8)
    sp.add_argument("--out", help="PNG file for the diagram")
    sp.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    sp.set_defaults(func=cmd_campbell)

    sp = sub.add_parser("demo", help="the end-to-end demo on a built-in example rotor")
    sp.add_argument("--out", help="output folder (default: a new rotormodel-demo-<time> folder)")
    sp.add_argument("--force", action="store_true", help="write into an existing, non-empty folder")
    sp.add_argument("--json", action="store_true", help="print the summary as JSON")
    sp.set_defaults(func=cmd_demo)
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except ValueError as exc:
        print(f"rotormodel {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
