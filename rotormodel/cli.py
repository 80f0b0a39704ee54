"""Command line ``rotormodel``: a thin argparse layer over the library.

Subcommands of the model itself live here (``modes``, ``campbell``,
``plant``). The others come from the packages that depend on ``rotormodel``,
which register them through the entry-point group ``rotormodel.commands``
(``controllers``: ``check``, ``simulate``; ``fmu``: ``export-fmu``, ``demo``),
so that ``rotormodel`` never imports them at module level. Each entry point is
a function ``register(subparsers, add_case_arguments)``. From a checkout run
without install (no entry points) the same modules are imported by name when
the parser is built (:func:`_plugins`); a package that cannot be imported
makes its subcommands fail with one line saying so.

Exit status (:data:`EXIT_CODES`): 0 success, 1 a check failed (``check``),
2 bad input (a bad flag or rotor file, a file that exists, a folder that
cannot be written: one line on stderr naming the flag, or the file, table,
entry and key; with ``--json`` also ``{"error": ..., "exit_status": 2}`` on
stdout), 3 an internal error (a bug: the traceback is printed), 130
interrupted (Ctrl-C), 141 the reader of stdout closed it (``| head``: quiet,
like a shell's SIGPIPE status).

Nothing a user owns is overwritten without ``--force``: an output file name
is resolved first (the extension matplotlib or numpy would add), then
checked, before any analysis runs.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import argparse
import json
import math
import os
import sys
from pathlib import Path

import numpy as np

from .cases import EXAMPLE_FILES, load_case, reduce_case, speeds_of
from .rotorfile import MAX_DOFS, MAX_SPEED, MAX_SPEEDS

if TYPE_CHECKING:  # annotations only
    import os
    from typing import Callable, Iterable

    from .rotorfile import RotorFile

#: The module's API: the console script, its parser and exit statuses. The
#: subcommand handlers (``cmd_*``) and the argument helpers that
#: ``controllers.commands`` and ``fmu.commands`` share are the command line's
#: internals.
__all__ = ["COMMAND_PACKAGES", "EXIT_CODES", "EXIT_HELP", "build_parser", "main"]

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_INTERNAL, EXIT_INTERRUPTED = 0, 1, 2, 3, 130
EXIT_BROKEN_PIPE = 141
EXIT_CODES = {EXIT_OK: "success (check: the loop passed)",
              EXIT_FAILED: "check: the loop failed the criteria",
              EXIT_BAD_INPUT: "bad input: a flag, a rotor file, an output path (one line on stderr)",
              EXIT_INTERNAL: "internal error (a bug: the traceback is printed)",
              EXIT_INTERRUPTED: "interrupted (Ctrl-C)",
              EXIT_BROKEN_PIPE: "stdout closed by its reader (e.g. `| head`)"}
"""Exit status of ``rotormodel`` and what it means."""

EXIT_HELP = ("exit status: 0 success; 1 the check failed (check only); 2 bad input (a flag, the "
             "rotor file, an output path: one line on stderr, JSON on stdout with --json); "
             "3 internal error")
"""The exit statuses in one line, for the ``--help`` of every subcommand."""

DEFAULT_EXAMPLE = "turbomolecular-pump"


def add_case_arguments(sp: argparse.ArgumentParser, *, default_example: str = DEFAULT_EXAMPLE) -> None:
    """``--rotor FILE`` / ``--example NAME`` and ``--json`` on a subcommand."""
    g = sp.add_mutually_exclusive_group()
    g.add_argument("--rotor", metavar="FILE", help="rotor file (TOML, see docs/file_format.md)")
    g.add_argument("--example", choices=sorted(EXAMPLE_FILES), default=None,
                   help=f"built-in example rotor (default: {default_example})")
    sp.set_defaults(default_example=default_example)
    sp.add_argument("--json", action="store_true", help="machine-readable output on stdout")


def case_from_args(args: argparse.Namespace) -> RotorFile:
    """The RotorFile the arguments name."""
    if args.rotor:
        return load_case(rotor_file=args.rotor)
    return load_case(example=args.example or args.default_example)


def _range_text(gt=None, ge=None, lt=None, le=None) -> str:
    parts = []
    if gt is not None:
        parts.append(f"> {gt:g}")
    if ge is not None:
        parts.append(f">= {ge:g}")
    if lt is not None:
        parts.append(f"< {lt:g}")
    if le is not None:
        parts.append(f"<= {le:g}")
    return " and ".join(parts)


def float_arg(*, gt: float | None = None, ge: float | None = None, lt: float | None = None,
              le: float | None = None, unit: str = "") -> Callable[[str], float]:
    """An argparse ``type``: a finite float in the given range (NaN is never a threshold)."""
    rng = _range_text(gt, ge, lt, le)
    u = f" [{unit}]" if unit else ""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected a number{u}") from None
        if not math.isfinite(v):
            raise argparse.ArgumentTypeError(f"{text}: expected a finite number{u} (not nan or inf)")
        if (gt is not None and not v > gt) or (ge is not None and not v >= ge) or \
                (lt is not None and not v < lt) or (le is not None and not v <= le):
            raise argparse.ArgumentTypeError(f"{text}: expected a number {rng}{u}")
        return v

    parse.__name__ = "number"
    return parse


def int_arg(*, ge: int | None = None, le: int | None = None) -> Callable[[str], int]:
    """An argparse ``type``: an integer in the given range."""
    rng = _range_text(ge=ge, le=le)

    def parse(text: str) -> int:
        try:
            v = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{text!r}: expected an integer") from None
        if (ge is not None and v < ge) or (le is not None and v > le):
            raise argparse.ArgumentTypeError(f"{text}: expected an integer {rng}")
        return v

    parse.__name__ = "integer"
    return parse


SPEED_ARG = float_arg(ge=-MAX_SPEED, le=MAX_SPEED, unit="rad/s")
"""``--speed``: a finite spin speed within the rotor files' range [rad/s]."""


def _plot_formats() -> set[str]:
    from matplotlib.backend_bases import FigureCanvasBase

    return set(FigureCanvasBase.get_supported_filetypes())


def output_file(path: str | os.PathLike, force: bool, *, flag: str = "--out", kind: str = "plot") -> Path:
    """The file an output option will really write, checked before any work.

    The name is resolved first: matplotlib adds ``.png`` to a plot name
    without an extension and numpy adds ``.npz`` to a plant name that lacks
    it. Then it is refused, with the flag named, if it is a folder, exists
    (unless ``force``), or lies in a folder that is missing or cannot be
    written.

    Parameters
    ----------
    path : str or Path
        As given on the command line.
    force : bool
        Overwrite an existing file.
    flag : str
        The option, for the messages.
    kind : {"plot", "npz"}

    Returns
    -------
    Path
        The resolved file name.

    Raises
    ------
    FileExistsError, ValueError
    """
    import tempfile

    given = Path(path)
    if given.is_dir():
        raise ValueError(f"{flag} {given}: is a folder; give a file name")
    if kind == "plot":
        fmt = given.suffix.lower().lstrip(".")
        if not fmt:
            final = given.with_name(given.name + ".png")
        elif fmt in _plot_formats():
            final = given
        else:
            raise ValueError(f"{flag} {given}: matplotlib cannot write '.{fmt}' files (use one of "
                             f"{', '.join(sorted(_plot_formats()))})")
    elif kind == "npz":
        final = given if given.name.endswith(".npz") else given.with_name(given.name + ".npz")
    else:
        raise ValueError(f"output_file: kind = {kind!r}: expected 'plot' or 'npz'")
    if final.is_dir():
        raise ValueError(f"{flag} {given}: {final} is a folder")
    if final.exists() and not force:
        raise FileExistsError(f"{flag} {given}: {final} exists; use --force to overwrite it")
    folder = final.parent
    if not folder.is_dir():
        raise ValueError(f"{flag} {given}: folder {folder} does not exist")
    try:   # can a file be created there? (os.access says yes to root on a read-only mount)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as e:
        raise ValueError(f"{flag} {given}: cannot write in {folder} ({e.strerror})") from None
    if final.exists() and not os.access(final, os.W_OK):
        raise ValueError(f"{flag} {given}: {final} is not writable")
    return final


def save_plot(result: object, path: str | os.PathLike, *, dpi: int = 110) -> None:
    """Draw ``result.plot()`` on matplotlib's file backend and write the figure to ``path``.

    The one way every subcommand writes its ``--plot`` / ``--out`` image
    (``path`` checked by :func:`output_file` before the analysis ran).

    Parameters
    ----------
    result : object
        A result with a ``.plot()`` returning an Axes or a sequence (or array)
        of Axes of one figure.
    path : str or Path
        The image file; matplotlib takes the format from its extension.
    dpi : int
        Resolution [dots per inch].
    """
    import matplotlib

    matplotlib.use("Agg")   # no display needed, and none opened
    axes = result.plot()
    ax = axes if hasattr(axes, "figure") else np.ravel(axes)[0]
    ax.figure.savefig(path, dpi=dpi, bbox_inches="tight")


def check_output_path(path: str | os.PathLike, force: bool, what: str = "plot", *, flag: str = "--out") -> Path:
    """:func:`output_file` under its former name (``what``: the kind of file)."""
    return output_file(path, force, flag=flag, kind="npz" if what == "npz" else "plot")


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


def cmd_modes(args: argparse.Namespace) -> int:
    case = case_from_args(args)
    res = _rotor_for_modes(case, args).assemble().modes(speed=args.speed, n_modes=args.n_modes)
    if args.json:
        print(json.dumps(_modes_dict(res), indent=2))
    else:
        print(f"{case.name or 'rotor'}: modes at {args.speed} rad/s ({res.n_rigid_body} rigid-body):")
        print(res.table())
    return 0


def cmd_campbell(args: argparse.Namespace) -> int:
    case = case_from_args(args)
    out = output_file(args.out, args.force) if args.out else None
    model = _rotor_for_modes(case, args).assemble()
    top = args.speed_max if args.speed_max is not None else float(np.max(speeds_of(case)))
    speeds = np.linspace(0.0, top, args.n_speeds)
    camp = model.campbell(speeds, n_modes=args.n_modes, progress=not args.json)
    crit = camp.critical_speeds()
    if out is not None:
        save_plot(camp, out, dpi=120)
    if args.json:
        print(json.dumps({
            "speeds": camp.speeds.tolist(),
            "frequencies_hz": np.where(np.isnan(camp.frequencies_hz), None, camp.frequencies_hz).tolist(),
            "whirl": list(camp.whirl), "family": list(camp.family),
            "critical_speeds": [{"branch": c.branch, "speed": c.speed, "speed_rpm": c.speed_rpm,
                                 "frequency_hz": c.frequency_hz, "whirl": c.whirl} for c in crit],
            "file": str(out) if out is not None else None,
        }))
    else:
        for c in crit:
            print(f"critical speed {c.speed:9.1f} rad/s ({c.speed_rpm:8.0f} rpm): branch {c.branch}, "
                  f"{c.frequency_hz:.2f} Hz, {c.whirl or c.family}")
        if not crit:
            print(f"no synchronous critical speed below {top:g} rad/s")
        if out is not None:
            print(f"diagram written to {out}")
    return 0


def cmd_plant(args: argparse.Namespace) -> int:
    case = case_from_args(args)
    out = output_file(args.out, args.force, kind="npz") if args.out else None
    model = case.rotor.assemble()
    reduced = reduce_case(case, model)
    lpv = reduced.lpv()
    info = {
        "rotor": case.name, "n_dofs": model.n_dofs, "method": reduced.method,
        "cutoff_hz": reduced.cutoff_hz, "n_states": reduced.n_states,
        "inputs": list(lpv.input_names), "outputs": list(lpv.output_names),
        "reference_error": reduced.kept.reference_error,
        "max_speed": reduced.kept.max_speed,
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


COMMAND_PACKAGES = {"controllers": ("controllers.commands", ("check", "simulate", "unbalance", "robust")),
                    "fmu": ("fmu.commands", ("export-fmu", "demo"))}
"""Packages that add subcommands: entry-point name -> (module, its subcommands).

The same modules as the entry points ``rotormodel.commands`` of ``pyproject.toml``
and the subcommands each registers (tests keep them equal); used when no entry
point is installed, to name a broken package's subcommands, and to load only
the package a command line needs."""


def _plugins(names: Iterable[str] | None = None) -> tuple[list, dict]:
    """The subcommand packages: ``([(name, register), ...], {name: error})``.

    ``names``: only these packages (``None``: all). A command line that asks
    for one of the model's own subcommands, or for ``--version``, loads none:
    ``controllers`` imports python-control, about two seconds here.

    Where the application layer lives: ``rotormodel.cli`` holds the command
    line and the model's own subcommands; ``controllers.commands`` and
    ``fmu.commands`` add theirs (the demo, :mod:`fmu.demo`, needs all three
    packages, so it is ``fmu``'s). An installed distribution lists them as
    entry points of the group ``rotormodel.commands``. A checkout run without
    install (``PYTHONPATH=. python -m rotormodel.cli``) has no entry points:
    then the modules of :data:`COMMAND_PACKAGES` are imported by name, here
    and only here, so ``rotormodel`` never imports them at module level. A
    package that cannot be imported is returned with its error, so that its
    subcommands say so in one line instead of being missing.
    """
    import importlib
    from importlib.metadata import entry_points

    found, missing = [], {}
    eps = sorted(entry_points(group="rotormodel.commands"), key=lambda e: e.name)
    loaders = [(e.name, e.load) for e in eps] or [
        (name, lambda mod=mod: importlib.import_module(mod).register)
        for name, (mod, _) in sorted(COMMAND_PACKAGES.items())]
    if names is not None:
        loaders = [(name, load) for name, load in loaders if name in names]
    for name, load in loaders:
        try:
            found.append((name, load()))
        except ImportError as exc:  # a broken optional package must not break the core commands
            missing[name] = exc
    return found, missing


def _missing_command(argv: list[str], missing: dict) -> tuple[str, str, BaseException] | None:
    """``(command, package, error)`` if the command asked for comes from a package that failed."""
    command = next((a for a in argv if not a.startswith("-")), None)
    for name, exc in missing.items():
        if command in COMMAND_PACKAGES.get(name, ("", ()))[1]:
            return command, name, exc
    return None


def _amb_stiffness_argument(sp) -> None:
    sp.add_argument("--amb-stiffness", type=float_arg(ge=0.0, unit="N/m"), default=None, metavar="K",
                    help="model each AMB axis as a spring of K [N/m] (default: the rotor file's "
                         "controller stiffness if it has one; 0: keep the uncontrolled AMBs, "
                         "negative springs)")


class _Parser(argparse.ArgumentParser):
    """argparse with bad-input errors as one line (and JSON with ``--json``), exit status 2."""

    json_errors = False    # set by main() when --json is on the command line

    def error(self, message: str):
        report_error(self.prog, f"{message} (see {self.prog} --help)", as_json=self.json_errors)
        sys.exit(EXIT_BAD_INPUT)


def report_error(prog: str, message: str, *, as_json: bool, status: int = EXIT_BAD_INPUT) -> None:
    """One line on stderr; with ``as_json`` also ``{"error", "exit_status"}`` on stdout."""
    line = " ".join(str(message).split())     # one line, whatever the message held
    print(f"{prog}: {line}", file=sys.stderr)
    if as_json:
        print(json.dumps({"error": line, "exit_status": status, "command": prog}))


def _describe(exc: BaseException) -> str:
    """The message of an error a user can fix, without Python's decoration."""
    if isinstance(exc, MemoryError):
        return (f"out of memory{f' ({exc})' if str(exc) else ''}: the model or the speed grid is "
                "too large; use fewer elements or speeds")
    if isinstance(exc, OSError) and exc.strerror and not isinstance(exc, FileExistsError) \
            and exc.filename is not None:
        return f"{exc.filename}: {exc.strerror}"
    return str(exc) or type(exc).__name__


CORE_COMMANDS = ("modes", "campbell", "plant")
"""The model's own subcommands (no package of :data:`COMMAND_PACKAGES` needed)."""


def _packages_for(argv: list[str]) -> tuple[str, ...] | None:
    """The packages a command line needs: ``()`` for a core command or a bare
    ``--version``, that command's package, or ``None`` (all: help, an unknown
    or no command)."""
    command = next((a for a in argv if not a.startswith("-")), None)
    if command in CORE_COMMANDS or (command is None and "--version" in argv):
        return ()
    for name, (_, commands) in COMMAND_PACKAGES.items():
        if command in commands:
            return (name,)
    return None


def build_parser(packages: Iterable[str] | None = None) -> argparse.ArgumentParser:
    """The ``rotormodel`` argument parser, with the subcommands of every importable package.

    The model's own subcommands (``modes``, ``campbell``, ``plant``), then
    those the packages of :data:`COMMAND_PACKAGES` register (entry points
    ``rotormodel.commands``, or the modules by name in a checkout). The
    parser's ``missing_packages`` maps a package that cannot be imported to
    its ``ImportError``.

    Parameters
    ----------
    packages : sequence of str, optional
        Only these packages' subcommands (``main`` passes what the command
        line needs); default all.

    Returns
    -------
    argparse.ArgumentParser
        Bad input makes it print one line (JSON too with ``--json``) and exit
        with status 2.
    """
    from . import __version__

    p = _Parser(
        prog="rotormodel",
        description="Finite-element models of bladed rotors on magnetic bearings: modes, Campbell "
                    "diagrams, reduced plants, closed-loop checks, FMUs and the end-to-end demo.",
        epilog=EXIT_HELP)
    p.add_argument("--version", action="version", version=f"rotormodel {__version__}")
    sub = p.add_subparsers(dest="command", required=True, metavar="COMMAND")

    sp = sub.add_parser("modes", help="damped modes at one speed",
                        description="Damped modes of the full FE model at one speed.",
                        epilog=EXIT_HELP)
    add_case_arguments(sp)
    sp.add_argument("--speed", type=SPEED_ARG, default=0.0, help="spin speed [rad/s] (default 0)")
    _amb_stiffness_argument(sp)
    sp.add_argument("--n-modes", type=int_arg(ge=1, le=MAX_DOFS), default=10,
                    help="number of modes (default 10)")
    sp.set_defaults(func=cmd_modes)

    sp = sub.add_parser("campbell", help="Campbell diagram and critical speeds",
                        description="Campbell diagram (tracked modes) and synchronous critical speeds.",
                        epilog=EXIT_HELP)
    add_case_arguments(sp)
    sp.add_argument("--speed-max", type=float_arg(gt=0.0, le=MAX_SPEED, unit="rad/s"), default=None,
                    help="highest speed [rad/s] (default: the rotor file's)")
    sp.add_argument("--n-speeds", type=int_arg(ge=2, le=MAX_SPEEDS), default=41,
                    help="number of speeds (default 41)")
    sp.add_argument("--n-modes", type=int_arg(ge=1, le=MAX_DOFS), default=8,
                    help="modes tracked (default 8)")
    _amb_stiffness_argument(sp)
    sp.add_argument("--out", help="image file for the diagram (PNG unless the name says .pdf, "
                                  ".svg, ...; .png is added to a name without extension)")
    sp.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    sp.set_defaults(func=cmd_campbell)

    sp = sub.add_parser("plant", help="reduce the model and write the plant",
                        description="Reduce the model with the rotor file's [reduction] settings, "
                                    "print the plant's size and signals, and write the LPV family "
                                    "A(speed) = A0 + speed A1 + speed^2 A2, B, C as .npz.",
                        epilog=EXIT_HELP)
    add_case_arguments(sp)
    sp.add_argument("--out", help=".npz file for the plant (.npz is added to a name without it)")
    sp.add_argument("--force", action="store_true", help="overwrite --out if it exists")
    sp.set_defaults(func=cmd_plant)

    found, missing = _plugins(packages)
    for _, register in found:
        register(sub, add_case_arguments)
    p.missing_packages = missing
    if missing:
        p.epilog = (p.epilog or "") + " | unavailable (cannot import " + ", ".join(
            sorted(missing)) + "): " + ", ".join(c for n in sorted(missing)
                                                 for c in COMMAND_PACKAGES.get(n, ("", ()))[1])
    return p


def main(argv: list[str] | None = None) -> int:
    """Run the ``rotormodel`` command line (the console script).

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit status, one of :data:`EXIT_CODES`: 0 success, 1 a check
        failed, 2 bad input (reported in one line, never raised), 3 an
        internal error, 130 interrupted. ``--help``, ``--version`` and a flag
        argparse refuses exit through ``SystemExit`` instead.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    as_json = "--json" in argv
    _Parser.json_errors = as_json
    parser = build_parser(_packages_for(argv))
    gone = _missing_command(argv, parser.missing_packages)
    if gone is not None:
        command, package, exc = gone
        report_error(f"rotormodel {command}", f"this subcommand comes from the package "
                     f"'{package}', which cannot be imported ({exc}); install rotormodel (pip "
                     "install . in the checkout) or put the checkout on PYTHONPATH",
                     as_json=as_json)
        return EXIT_BAD_INPUT
    args = parser.parse_args(argv)
    prog = f"rotormodel {args.command}"
    from ._threads import single_threaded_blas

    try:
        # many small dense solves: one BLAS thread is several times faster here
        with single_threaded_blas():
            return args.func(args)
    except BrokenPipeError:
        # the reader of stdout is gone (``| head``): say nothing more, and keep the
        # interpreter's final flush from printing a traceback
        import os

        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_BROKEN_PIPE
    except KeyboardInterrupt as exc:
        report_error(prog, f"interrupted{f': {exc}' if str(exc) else ''}", as_json=as_json,
                     status=EXIT_INTERRUPTED)
        return EXIT_INTERRUPTED
    except (ValueError, OSError, MemoryError) as exc:
        # bad input: RotorFileError, the library's ValueErrors, a file that exists or
        # cannot be written, a model too large for memory
        report_error(prog, _describe(exc), as_json=as_json)
        return EXIT_BAD_INPUT
    except Exception as exc:
        import traceback

        traceback.print_exc()
        report_error(prog, f"internal error ({type(exc).__name__}: {exc}); please report it with "
                     "the traceback above", as_json=as_json, status=EXIT_INTERNAL)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
