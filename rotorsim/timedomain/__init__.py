"""Time integration of Eq. (25) in rotating coordinates: one core, two drivers.

- :mod:`.settings`: what a run is given (loads, forces, integrator settings);
- :mod:`.equations`: the equations in the integrated coordinates (full or reduced);
- :mod:`.model`: basis management, the right-hand side and Jacobian for solve_ivp,
  steady and static states;
- :mod:`.propagators`: exact transition, Magnus steps, step maps interpolated in speed;
- :mod:`.output`: states -> stationary displacements, bearing forces, static correction;
- :mod:`.choice`: ``modes = "auto"`` and the solve_ivp method by stiffness.

:func:`rotorsim.simulate.simulate` (batch) and :class:`rotorsim.stepper.RotorStepper` (step by
step, the FMU's engine) drive this package and do not import each other.  The equations,
propagators and output map are described in docs/time-integration.md.
"""

from .settings import IVP_METHODS, METHODS, STANDARD_GRAVITY, Force, Loads, SimulationError, SolverSettings

__all__ = ["IVP_METHODS", "METHODS", "STANDARD_GRAVITY", "Force", "Loads", "SimulationError", "SolverSettings"]
