"""``rotormodel export-fmu`` and ``rotormodel demo`` (registered as entry points)."""

from __future__ import annotations

import json
from datetime import datetime
from pathlib import Path


def cmd_export(args) -> int:
    from controllers.commands import controller_settings
    from controllers.settings import design
    from rotormodel.cases import reduce_case
    from rotormodel.cli import case_from_args

    from .native import export_native
    from .pythonfmu_export import export_pythonfmu

    case = case_from_args(args)
    out = Path(args.out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out = {str(out)!r}: expected a folder")
    what = ("plant", "controller") if args.what == "both" else (args.what,)
    settings = None
    if "controller" in what:
        # checked before any work: a missing or mismatched [controller] is a clear error
        settings = dict(controller_settings(case, args.controller), dt=args.dt)
    out.mkdir(parents=True, exist_ok=True)
    stem = (case.name or "rotor").replace(" ", "_")
    written = []
    reduced = reduce_case(case)
    systems = {}
    if "plant" in what:
        systems["plant"] = reduced if args.speed is None else reduced.state_space(args.speed)
    if settings is not None:
        systems["controller"] = design(reduced, settings, rotor=case.rotor, name="controller")
    for role, system in systems.items():
        for kind in (("native", "pythonfmu") if args.kind == "both" else (args.kind,)):
            path = out / f"{stem}_{role}{'' if kind == 'native' else '_pythonfmu'}.fmu"
            if kind == "native":
                p = export_native(system, path, fmi_version=args.fmi_version, overwrite=args.force,
                                  speed=args.speed)
            else:
                p = export_pythonfmu(system, path, overwrite=args.force, speed=args.speed)
            written.append(str(p))
    if args.json:
        print(json.dumps({"files": written, "n_states_plant": reduced.n_states}, indent=2))
    else:
        for p in written:
            print(f"written {p}")
    return 0


def cmd_demo(args) -> int:
    from .demo import run_demo

    out = Path(args.out) if args.out else Path(f"rotormodel-demo-{datetime.now():%Y%m%d-%H%M%S}")
    summary = run_demo(out, force=args.force, progress=not args.json, quick=args.quick)
    if args.json:
        print(json.dumps(summary, indent=2, default=float))
    else:
        print(f"demo written to {out}/ in {summary['elapsed_s']:.1f} s: "
              + ", ".join(summary["files"]))
        print(f"read {out / 'report.md'}")
    return 0


def register(sub, add_case_arguments) -> None:
    """Add ``export-fmu`` and ``demo`` to the ``rotormodel`` command line."""
    sp = sub.add_parser(
        "export-fmu", help="export the plant and/or the controller as FMUs",
        description="Export the reduced plant (LPV: spin speed as the input 'speed', unless "
                    "--speed fixes it) and/or the rotor file's controller (discrete, --dt) as FMI "
                    "co-simulation FMUs: native C (no Python at run time) or pythonfmu.")
    add_case_arguments(sp)
    sp.add_argument("--what", choices=("plant", "controller", "both"), default="both")
    sp.add_argument("--kind", choices=("native", "pythonfmu", "both"), default="native")
    sp.add_argument("--fmi-version", choices=("2.0", "3.0"), default="2.0",
                    help="FMI version of the native FMUs (pythonfmu: 2.0 only)")
    sp.add_argument("--controller", choices=("file", "pid", "lq"), default=None)
    sp.add_argument("--dt", type=float, default=5e-5,
                    help="sample time of the exported controller [s] (default 5e-5)")
    sp.add_argument("--speed", type=float, default=None,
                    help="export the plant at this speed [rad/s] instead of the LPV plant")
    sp.add_argument("--out", default="fmus", help="output folder (default: fmus)")
    sp.add_argument("--force", action="store_true", help="overwrite FMUs that exist")
    sp.set_defaults(func=cmd_export)

    sp = sub.add_parser(
        "demo", help="the end-to-end demo on the turbomolecular-pump example",
        description="Model, reduce, design PID and LQ controllers, check them over the speed "
                    "range on the bladed and the rigid-disc model, export FMUs, co-simulate, and "
                    "write plots and a Markdown report to --out.")
    sp.add_argument("--out", help="output folder (default: a new rotormodel-demo-<time> folder)")
    sp.add_argument("--force", action="store_true", help="write into an existing, non-empty folder")
    sp.add_argument("--quick", action="store_true", help="fewer speeds and shorter runs (tests)")
    sp.add_argument("--json", action="store_true", help="print the summary as JSON")
    sp.set_defaults(func=cmd_demo)
