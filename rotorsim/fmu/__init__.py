"""The FMU sources that ship with rotorsim (package data, copied into every FMU it builds).

- ``rotorsim_rotor.py``: the rotor's model (``RotorsimRotor``, a pythonfmu ``Fmi2Slave``),
  a thin adapter over :class:`rotorsim.stepper.RotorStepper`;
- ``rotorsim_drive.py``: the example drive (``RotorsimDrive``: PI speed control, motor);
- ``fmi2_backend.c`` and ``fmi2_loader.py``: rotorsim's FMI 2.0 co-simulation backend,
  the FMU's binary and its Python half, and ``binaries/linux64/rotorsim_fmi2.so``, the
  binary compiled from that source (:mod:`rotorsim.fmu.backend` builds it and writes
  FMUs around a model).

The model files are not imported by rotorsim itself: they run inside the FMU, in the
importer's Python.  Building: :mod:`rotorsim.fmubuild` (``rotorsim fmu``); docs/fmu.md.
"""

from pathlib import Path

HERE = Path(__file__).resolve().parent
ROTOR_SCRIPT = HERE / "rotorsim_rotor.py"
DRIVE_SCRIPT = HERE / "rotorsim_drive.py"
