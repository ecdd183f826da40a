"""FMU misuse (hardening): lifecycle abuse in the importer's process must never crash it.

Reference: the FMI 2.0 calling sequence. Each case runs in a subprocess (FMPy hosts the FMU
in its own interpreter): memory stays flat over 40 instantiate/free cycles, reset and
re-initialise reproduce a fresh instance's step bit for bit, and zero-length, out-of-order
and wrong-time calls are refused with fmi2Error and a logged message while the process
lives on (and exits with status 0: run_host asserts it).
"""

import pytest

from tests.fmu_hosts.common import run_host


@pytest.fixture(scope="module")
def rotor_fmu(shared_fmu):
    return shared_fmu("kinematic")  # the session's build (read only)


def test_fmu_lifecycle_misuse(rotor_fmu):
    r = run_host("fmpy_misuse.py", str(rotor_fmu), timeout=300)
    assert r["rss_after_40_cycles_mb"] - r["rss_after_10_cycles_mb"] < 20.0, r
    assert r["reset_same"]
    for case in ("zero_step", "exit_without_enter", "step_at_wrong_time"):
        assert r[case]["status"] == 3, (case, r[case])  # fmi2Error
        assert len(r[case]["messages"]) == 1, (case, r[case])
    assert r["fresh_after_misuse"] > 0  # the spin speed of a fresh instance: the process lived on
