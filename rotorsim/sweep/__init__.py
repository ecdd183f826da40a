"""Design studies: parameter sweeps and Monte Carlo over scenario keys, run on Dask.

The pipeline of a sweep, one module per room:

- :mod:`.spec`: the sweep file (TOML, ``docs/sweep-format.md``) → the list of cases, each a
  set of overrides of the base scenario's keys, its scenario text and its content hash;
- :mod:`.case`: one case on a worker: the varied scenario through
  :func:`rotorsim.scenario.loads`, the chosen analyses, the summary numbers, the time limit;
- :mod:`.store`: the results table (Parquet), written in parts as cases finish;
- :mod:`.runner`: the Dask driver (local cluster or ``--scheduler``), one task per case.

:mod:`.spec` and :mod:`.case` need only the core install (plus tomli-w); the driver and
the table need the ``rotorsim[sweep]`` extra (dask[distributed], pyarrow).
"""

from .spec import Case, Sweep, SweepError, load_sweep, loads_sweep

__all__ = ["Case", "Sweep", "SweepError", "load_sweep", "loads_sweep"]
