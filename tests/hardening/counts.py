"""How many inputs and faults each hardening test tries: one table, used by the tests (as
hypothesis ``max_examples``) and written into docs/reliability.md, which a test keeps in sync.

Each entry: test name -> (what it counts, examples in the default run, examples with -m slow).
The default run is derandomized (the same inputs every time); so is the slow run (a larger sample),
unless ROTORSIM_FRESH_FUZZ=1 asks for fresh draws.
"""

from __future__ import annotations

#: Bad inputs: scenario files and [simulation] tables that are damaged on purpose.
BAD_INPUTS: dict[str, tuple[str, int, int]] = {
    "test_mutated_scenarios_load_or_fail_clearly": ("mutated scenario documents (loads + assemble)", 250, 0),
    "test_mutated_scenarios_slow": ("mutated scenario documents (loads + assemble)", 0, 4000),
    "test_mutated_simulation_tables": ("mutated [simulation] tables (run_settings)", 60, 0),
    "test_mutated_simulation_tables_slow": ("mutated [simulation] tables (run_settings)", 0, 1500),
    "test_damaged_toml_text": ("cut, spliced and garbled TOML text", 150, 0),
    "test_damaged_toml_text_slow": ("cut, spliced and garbled TOML text", 0, 2000),
    "test_cli_on_mutated_scenarios": ("mutated scenarios through `rotorsim critical`", 3, 0),
    "test_cli_on_mutated_scenarios_slow": ("mutated scenarios through `rotorsim critical`", 0, 40),
}

#: Random and extreme rotors whose matrices and results are checked.
ROTORS: dict[str, tuple[str, int, int]] = {
    "test_random_rotor_invariants": ("random rotors: symmetry, skewness, M > 0, no NaN", 100, 0),
    "test_random_rotor_invariants_slow": ("random rotors: symmetry, skewness, M > 0, no NaN", 0, 2000),
    "test_unsupported_rotor_has_four_rigid_body_modes": ("random rotors on no bearings", 50, 0),
    "test_unsupported_rotor_has_four_rigid_body_modes_slow": ("random rotors on no bearings", 0, 1000),
    "test_extreme_rotors_are_accurate_or_warned": ("extreme rotors against 50-digit eigenvalues", 40, 0),
    "test_extreme_rotors_are_accurate_or_warned_slow": ("extreme rotors against 50-digit eigenvalues", 0, 1000),
}

#: Faults injected into runs and into their log files.
FAULTS: dict[str, tuple[str, int, int]] = {
    "test_interrupt_at_any_line_of_the_writer": ("KeyboardInterrupt at a random line of RunRecorder, mcap or safeio", 100, 0),
    "test_interrupt_at_any_line_of_the_writer_slow": (
        "KeyboardInterrupt at a random line of RunRecorder, mcap or safeio",
        0,
        2000,
    ),
    "test_damaged_log_is_read_or_refused_cleanly": ("cut and byte-flipped CLI logs through read_run", 200, 0),
    "test_damaged_log_is_read_or_refused_cleanly_slow": ("cut and byte-flipped CLI logs through read_run", 0, 3000),
    "test_random_interrupts": ("SIGINT, SIGTERM or SIGKILL at a random moment of simulate --out, replay --csv, fmu", 32, 0),
    "test_random_interrupts_slow": ("SIGINT, SIGTERM or SIGKILL at a random moment of simulate --out, replay --csv, fmu", 0, 240),
}


def examples(name: str, slow: bool = False) -> int:
    for table in (BAD_INPUTS, ROTORS, FAULTS):
        if name in table:
            return table[name][2 if slow else 1]
    raise KeyError(name)


def markdown(table: dict[str, tuple[str, int, int]]) -> str:
    """The rows of a docs/reliability.md table."""
    rows = ["| test | what | default run | `-m slow` |", "|---|---|---|---|"]
    for name, (what, default, slow) in table.items():
        rows.append(f"| `{name}` | {what} | {default or '—'} | {slow or '—'} |")
    return "\n".join(rows)
