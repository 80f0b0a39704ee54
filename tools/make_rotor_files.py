"""(Re)write the rotor files shipped in ``rotormodel/data`` from the example functions.

Run from the repository root: ``python tools/make_rotor_files.py``. The header of
each file is the docstring of the function that builds the rotor; tests check
that the shipped files assemble to exactly the examples' matrices.
"""

from __future__ import annotations

import inspect
from pathlib import Path

import numpy as np

from controllers import examples as cex
from rotormodel import examples
from rotormodel.rotorfile import RotorFile, save_rotor_file

DATA = Path(__file__).resolve().parents[1] / "rotormodel" / "data"


def _header(func, source: str, extra: str = "") -> str:
    doc = inspect.getdoc(func) or ""
    text = doc.split("\nParameters\n")[0].strip().replace("``", "")
    extra = f"\n\n{extra.strip()}" if extra else ""
    return f"{text}{extra}\n\nWritten from {source}.\nRegenerate with: python tools/make_rotor_files.py"


def shipped() -> dict:
    """File stem -> RotorFile."""
    out = {}
    out["two_disc_rotor"] = RotorFile(
        examples.two_disc_rotor(), speeds=np.linspace(0.0, 1000.0, 51),
        name="two-disc", description="1 m stepped steel shaft, two rigid discs, two bearings",
        header=_header(examples.two_disc_rotor, "rotormodel.examples.two_disc_rotor()"))
    out["bladed_shaft_rotor"] = RotorFile(
        examples.bladed_shaft_rotor(), speeds=np.linspace(0.0, 3000.0, 31),
        name="bladed-shaft", description="0.6 m steel shaft with a row of 20 staggered blades",
        header=_header(examples.bladed_shaft_rotor, "rotormodel.examples.bladed_shaft_rotor()"))
    out["paper_pendulum"] = RotorFile(
        examples.paper_pendulum(), speeds=np.linspace(0.0, 1000.0, 11),
        name="pendulum", description="Genta and Tonoli's example 1: ten rotating pendulums",
        header=_header(examples.paper_pendulum, "rotormodel.examples.paper_pendulum()"))
    out["paper_blade_row"] = RotorFile(
        examples.paper_blade_row(), speeds=np.linspace(0.0, 3000.0, 31),
        name="blade-row", description="Genta and Tonoli's example 2: 20 prismatic blades",
        header=_header(examples.paper_blade_row, "rotormodel.examples.paper_blade_row()"))
    out["bladed_disc_rotor"] = RotorFile(
        examples.bladed_disc_rotor(), speeds=np.linspace(0.0, 3000.0, 31),
        name="bladed-disc", description="shaft with a flexible bladed disc on rigid bearings",
        header=_header(examples.bladed_disc_rotor, "rotormodel.examples.bladed_disc_rotor()"))
    rotor = cex.staggered_rotor(0.5)
    m = rotor.mass
    out["staggered_rotor"] = RotorFile(
        rotor, speeds=np.linspace(0.0, 3000.0, 7),
        reduction={"method": "modal", "cutoff_hz": 2500.0, "max_speed": 3000.0, "modal_damping": 1e-3},
        controller=dict(cex.WARNING_PID, mass={"amb_a": m / 2, "amb_b": m / 2, "amb_z": m}),
        check={"zone": "B"},
        name="staggered", description="shaft on two radial AMBs and a thrust AMB, 20 blades at "
                                      "stagger 0.5 rad (Genta and Tonoli's warning)",
        header=_header(cex.staggered_rotor, "controllers.examples.staggered_rotor(0.5)",
                       "The controller is that of controllers.examples.warning_case: radial PD\n"
                       "loops and the axial industrial chain, tuned for the rigid rotor (1 MN/m,\n"
                       "damping ratio 0.4), as two [[controller.loops]]."))
    out["turbomolecular_pump"] = RotorFile(
        examples.turbomolecular_pump(), speeds=np.linspace(0.0, 4000.0, 9),
        reduction=dict(cex.PUMP_REDUCTION), controller=dict(cex.PUMP_PID), check={"zone": "B"},
        name="turbomolecular-pump",
        description="pump-like rotor: 4 bladed aluminium discs, two radial AMBs and a thrust AMB",
        header=_header(examples.turbomolecular_pump, "rotormodel.examples.turbomolecular_pump()",
                       cex.PUMP_NOTE))
    return out


def main() -> None:
    DATA.mkdir(parents=True, exist_ok=True)
    for stem, rf in shipped().items():
        print(save_rotor_file(rf, DATA / f"{stem}.toml", overwrite=True))


if __name__ == "__main__":
    main()
