"""Command line ``rotormodel``: a thin argparse layer over the library.

Subcommands of the model itself live here (``modes``, ``campbell``,
``plant``). The others come from the packages that depend on ``rotormodel``,
which register them through the entry-point group ``rotormodel.commands``
(``controllers``: ``check``, ``simulate``; ``fmu``: ``export-fmu``, ``demo``),
so that ``rotormodel`` never imports them. Each entry point is a function
``register(subparsers, add_case_arguments)``.

Exit status: 0 success, 1 a check failed (``check``), 2 bad input.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

from .cases import EXAMPLE_FILES, load_case, reduce_case, speeds_of

DEFAULT_EXAMPLE = "turbomolecular-pump"


def add_case_arguments(sp, *, default_example: str = DEFAULT_EXAMPLE) -> None:
    """``--rotor FILE`` / ``--example NAME`` and ``--json`` on a subcommand."""
    g = sp.add_mutually_exclusive_group()
    g.add_argument("--rotor", metavar="FILE", help="rotor file (TOML, see docs/file_format.md)")
    g.add_argument("--example", choices=sorted(EXAMPLE_FILES), default=None,
                   help=f"built-in example rotor (default: {default_example})")
    sp.set_defaults(default_example=default_example)
    sp.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def case_from_args(args):
    """The RotorFile the arguments name."""
    if args.rotor:
        return load_case(rotor_file=args.rotor)
    return load_case(example=args.example or args.default_example)


def check_output_path(path: Path, force: bool, what: str = "file") -> Path:
    """Refuse to overwrite ``path`` unless ``force`` (nothing saved is lost unasked)."""
    path = Path(path)
    if path.exists() and not force:
        if path.is_dir() and not any(path.iterdir()):
            return path
        raise FileExistsError(f"{path} exists; use --force to overwrite it")
    return path


def _modes_dict(res) -> dict:
    return {
        "speed": res.speed,
        "n_rigid_body": res.n_rigid_body,
        "modes": [
            {"frequency_hz": float(f), "damping_ratio": float(z), "log_decrement": float(d),
             "family": fam, "whirl": w, "rigid_body": bool(rb), "dominant": dom}
            for f, z, d, fam, w, rb, dom in zip(res.frequencies_hz, res.damping_ratio,
                                                res.log_decrement, res.family, res.whirl,
                                                res.is_rigid_body, res.dominant)
        ],
    }


def _rotor_for_modes(case, args):
    """The case's rotor, its AMBs as springs when asked (or when it has AMBs: see --help)."""
    rotor = case.rotor
    k = args.amb_stiffness
    if k is None and rotor.magnetic_bearings and case.controller.get("stiffness") is not None \
            and not isinstance(case.controller["stiffness"], dict):
        k = float(case.controller["stiffness"])
    if k is not None and k > 0 and rotor.magnetic_bearings:
        if not args.json:
            print(f"(magnetic bearings as springs of {k:g} N/m per axis)", file=sys.stderr)
        return rotor.ambs_as_bearings(k)
    return rotor


def cmd_modes(args) -> int:
    case = case_from_args(args)
    res = _rotor_for_modes(case, args).assemble().modes(speed=args.speed, n_modes=args.n_modes)
    if args.json:
        print(json.dumps(_modes_dict(res), indent=2))
    else:
        print(f"{case.name or 'rotor'}: modes at {args.speed} rad/s ({res.n_rigid_body} rigid-body):")
        print(res.table())
    return 0


def cmd_campbell(args) -> int:
    case = case_from_args(args)
    if args.out:
        out = check_output_path(Path(args.out), args.force)
    model = _rotor_for_modes(case, args).assemble()
    top = args.speed_max if args.speed_max is not None else float(np.max(speeds_of(case)))
    speeds = np.linspace(0.0, top, args.n_speeds)
    camp = model.campbell(speeds, n_modes=args.n_modes, progress=not args.json)
    crit = camp.critical_speeds()
    if args.out:
        import matplotlib

        matplotlib.use("Agg")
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
        if not crit:
            print(f"no synchronous critical speed below {top:g} rad/s")
    return 0


def cmd_plant(args) -> int:
    case = case_from_args(args)
    out = check_output_path(Path(args.out), args.force) if args.out else None
    model = case.rotor.assemble()
    reduced = reduce_case(case, model)
    lpv = reduced.lpv()
    info = {
        "rotor": case.name, "n_dofs": model.n_dofs, "method": reduced.method,
        "cutoff_hz": reduced.cutoff_hz, "n_states": reduced.n_states,
        "inputs": list(lpv.input_names), "outputs": list(lpv.output_names),
        "reference_error": reduced.kept.get("reference_error"),
        "max_speed": reduced.kept.get("max_speed"),
    }
    if out is not None:
        lpv.save(out)
        info["file"] = str(out)
    if args.json:
        print(json.dumps(info, indent=2, default=float))
    else:
        print(f"{case.name or 'rotor'}: {model.n_dofs} DOFs reduced ({reduced.method}, modes to "
              f"{reduced.cutoff_hz} Hz) to {reduced.n_states} states, {len(lpv.input_names)} "
              f"inputs, {len(lpv.output_names)} outputs")
        print("inputs: " + ", ".join(lpv.input_names))
        print("outputs: " + ", ".join(lpv.output_names))
        if out is not None:
            print(f"written to {out} (A(speed) = A0 + speed A1 + speed^2 A2, B, C; numpy.load)")
    return 0


def _plugins():
    from importlib.metadata import entry_points

    return sorted(entry_points(group="rotormodel.commands"), key=lambda e: e.name)


def _amb_stiffness_argument(sp) -> None:
    sp.add_argument("--amb-stiffness", type=float, default=None, metavar="K",
                    help="model each AMB axis as a spring of K [N/m] (default: the rotor file's "
                         "controller stiffness if it has one; 0: keep the uncontrolled AMBs, "
                         "negative springs)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="rotormodel",
        description="Finite-element models of bladed rotors on magnetic bearings: modes, Campbell "
                    "diagrams, reduced plants, closed-loop checks, FMUs and the end-to-end demo.")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    sp = sub.add_parser("modes", help="damped modes at one speed",
                        description="Damped modes of the full FE model at one speed.")
    add_case_arguments(sp)
    sp.add_argument("--speed", type=float, default=0.0, help="spin speed [rad/s] (default 0)")
    _amb_stiffness_argument(sp)
    sp.add_argument("--n-modes", type=int, default=10, help="number of modes (default 10)")
    sp.set_defaults(func=cmd_modes)

    sp = sub.add_parser("campbell", help="Campbell diagram and critical speeds",
                        description="Campbell diagram (tracked modes) and synchronous critical speeds.")
    add_case_arguments(sp)
    sp.add_argument("--speed-max", type=float, default=None,
                    help="highest speed [rad/s] (default: the rotor file's)")
    sp.add_argument("--n-speeds", type=int, default=41, help="number of speeds (default 41)")
    sp.add_argument("--n-modes", type=int, default=8, help="modes tracked (default 8)")
    _amb_stiffness_argument(sp)
    sp.add_argument("--out", help="PNG file for the diagram")
    sp.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    sp.set_defaults(func=cmd_campbell)

    sp = sub.add_parser("plant", help="reduce the model and write the plant",
                        description="Reduce the model with the rotor file's [reduction] settings, "
                                    "print the plant's size and signals, and write the LPV family "
                                    "A(speed) = A0 + speed A1 + speed^2 A2, B, C as .npz.")
    add_case_arguments(sp)
    sp.add_argument("--out", help=".npz file for the plant")
    sp.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    sp.set_defaults(func=cmd_plant)

    for ep in _plugins():
        try:
            register = ep.load()
        except ImportError as exc:  # a broken optional package must not break the core commands
            print(f"rotormodel: commands from {ep.value} unavailable: {exc}", file=sys.stderr)
            continue
        register(sub, add_case_arguments)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from ._threads import single_threaded_blas

    try:
        # many small dense solves: one BLAS thread is several times faster here
        with single_threaded_blas():
            return args.func(args)
    except (ValueError, FileExistsError, FileNotFoundError) as exc:
        print(f"rotormodel {args.command}: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
