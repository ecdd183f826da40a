"""The ``--standalone`` options of ``rotorsim fmu`` (the hook in :mod:`rotorsim.fmubuild`)."""

from __future__ import annotations

import argparse


def add_standalone_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--standalone [--modes R | --full] [--drive kinematic|torque] [--target T]`` to ``rotorsim fmu``.

    ``parser`` is the ``fmu`` subcommand's parser (:func:`rotorsim.fmubuild.add_fmu_command`);
    its command runs as before unless ``--standalone`` is given.
    """
    from .build import CROSS_TARGETS

    g = parser.add_argument_group("standalone FMU (compiled C, no Python in the importer: docs/standalone-fmu.md)")
    g.add_argument("--standalone", action="store_true", help="build the standalone FMU: the rotor compiled to C")
    modes = g.add_mutually_exclusive_group()
    modes.add_argument("--modes", type=int, metavar="R", help="modes per plane of the reduced model (start value of modes)")
    modes.add_argument("--full", action="store_true", help="the full model (modes = 0)")
    if "--drive" not in parser._option_string_actions:  # the pythonfmu FMU may have added it already
        g.add_argument("--drive", choices=("kinematic", "torque"), help="the drive compiled in (default: the scenario's [fmu])")
    g.add_argument(
        "--target",
        action="append",
        default=[],
        choices=sorted(CROSS_TARGETS),
        help="also cross-compile for this platform (needs the ziglang package); repeatable",
    )
    pythonfmu = parser.get_default("func")

    def run(args) -> None:
        if not args.standalone:
            return pythonfmu(args)
        print(f"wrote {build_from_args(args)}")

    parser.set_defaults(func=run)


def build_from_args(args) -> str:
    """Build the standalone FMU that ``args`` ask for; returns its path."""
    from .build import build_standalone_fmu

    if not args.scenario:
        raise ValueError("give a SCENARIO for --standalone")
    modes = 0 if args.full else args.modes
    return str(
        build_standalone_fmu(args.scenario, args.output or "Rotor.fmu", modes=modes, drive=args.drive, targets=tuple(args.target))
    )
