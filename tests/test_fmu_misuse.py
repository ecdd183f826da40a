"""FMU misuse (hardening): lifecycle abuse in the importer's process must never crash it.

Reference: the FMI 2.0 calling sequence. Each case runs in a subprocess (FMPy hosts the FMU
in its own interpreter): memory stays flat over 40 instantiate/free cycles, reset and
re-initialise reproduce a fresh instance's step bit for bit, and zero-length, out-of-order
and wrong-time calls are refused with a logged message while the process lives on.
"""

import pytest

from tests.fmu_hosts.common import build, run_host


@pytest.fixture(scope="module")
def rotor_fmu(tmp_path_factory):
    return build(tmp_path_factory.mktemp("fmu"))


def test_fmu_lifecycle_misuse(rotor_fmu):
    r = run_host("fmpy_misuse.py", str(rotor_fmu), timeout=300)
    assert r["rss_after_40_cycles_mb"] - r["rss_after_10_cycles_mb"] < 20.0, r
    assert r["reset_same"]
    for case in ("zero_step", "exit_without_enter", "step_at_wrong_time"):
        assert r[case]["raised"], (case, r[case])
        assert r[case]["messages"], (case, r[case])
    assert r["fresh_after_misuse"] == r["fresh_after_misuse"]  # a number, not NaN: the process lived on
