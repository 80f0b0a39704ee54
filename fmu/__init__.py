"""FMI co-simulation export of rotormodel plants and controllers.

Depends on ``rotormodel`` and ``controllers``. Nothing is exported yet.
"""

__all__: list[str] = []
