"""rotorsim: finite-element simulator of asymmetrical rotor-bearing systems (Jei & Lee).

The pipeline is the package tree: :mod:`rotorsim.model` (input) →
:mod:`rotorsim.elements` (component equations) → :mod:`rotorsim.assembly` →
:class:`rotorsim.system.System` (Eq. 25) → :mod:`rotorsim.analysis` →
:mod:`rotorsim.simulate` → sinks (:mod:`rotorsim.mcaplog`) and adapters (``fmu/``, CLI).
"""

__version__ = "0.1.0"
