"""The standalone FMU: the rotor compiled to C, no Python in the importer (docs/standalone-fmu.md).

:func:`build_standalone_fmu` writes it; :func:`rotorsim.standalone.model.model_data` is the one
place its model data come from.
"""

from .build import CROSS_TARGETS, BuildError, build_standalone_fmu
from .model import model_data

__all__ = ["BuildError", "CROSS_TARGETS", "build_standalone_fmu", "model_data"]
