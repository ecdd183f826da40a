"""Helpers of the hardening tests (tests/test_hardening_*.py): a TOML emitter, scenario
mutations, and the counts reported in docs/reliability.md."""
