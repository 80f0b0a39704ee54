"""AMB controllers and closed-loop analyses for rotormodel plants.

This package holds the PID and LQ magnetic-bearing controllers and the
closed-loop stability checks; it depends on ``rotormodel`` and never the
other way round. Nothing is exported yet.
"""

__all__: list[str] = []
