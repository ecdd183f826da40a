"""A real co-simulation: the example drive FMU (PI speed control, torque-limited motor) runs the rotor FMU up.

libcosim connects drive.drive_torque -> rotor.drive_torque and rotor.spin_speed ->
drive.speed (fmu/cosim_runup.py) and steps both at 1 ms for 3 s while the set point
ramps at 150 rad/s² to 450 rad/s (4297 rpm), through the first two pairs of critical
speeds of the general rotor (Eq. 41: 2555.8/2558.0 and 3792.1/3802.3 rpm, Table 5).
Checks: the speed follows the set point (the PI loop is type 2: no lag on a ramp once
settled); the unbalance response peaks just above the critical speeds (a run-up
passes a resonance before its amplitude builds up, so the peak lags: a few percent
at this rate).
"""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from rotorsim.analysis.critical import critical_speeds
from rotorsim.assembly import assemble
from rotorsim.scenario import load
from tests.fmu_hosts.common import ROOT, SCENARIO, env

RPM = 30.0 / math.pi


@pytest.fixture(scope="module")
def runup(shared_fmu):
    rotor, drive = shared_fmu("torque"), shared_fmu("drive")  # the session's builds (read only)
    run = subprocess.run(
        [sys.executable, str(ROOT / "fmu" / "cosim_runup.py"), "--rotor", str(rotor), "--drive", str(drive), "--stop", "3.0"],
        capture_output=True,
        text=True,
        env=env(),
        timeout=300,
    )
    assert run.returncode == 0, run.stderr[-3000:]
    data = json.loads(run.stdout.strip().splitlines()[-1])
    return {k: np.array(v) for k, v in data["series"].items()}


def test_speed_follows_the_set_point(runup):
    t, speed, setpoint = runup["t"], runup["spin_speed"], runup["speed_setpoint"]
    assert t[-1] == pytest.approx(2.999)
    settled = t > 1.0  # the integral action has caught up with the ramp
    assert np.abs(speed - setpoint)[settled].max() < 3.0  # rad/s (< 30 rpm) while ramping at 150 rad/s²
    assert speed[-1] * RPM == pytest.approx(4297, abs=30)
    assert np.abs(runup["drive_torque"]).max() <= 1500.0 + 1e-9  # the motor's torque limit


def _amplitude(runup, node, width=100.0):
    """Half the peak-to-peak of y and z per speed bin of ``width`` rpm: the vibration about the static sag."""
    rpm = runup["spin_speed"] * RPM
    edges = np.arange(0.0, rpm.max(), width)
    amp = []
    for lo in edges:
        m = (rpm >= lo) & (rpm < lo + width)
        amp.append(0.5 * max(np.ptp(runup[f"node{node}.y"][m]), np.ptp(runup[f"node{node}.z"][m])) if m.sum() > 3 else 0.0)
    return edges + 0.5 * width, np.array(amp)


def test_response_peaks_near_the_critical_speeds(runup):
    crit = critical_speeds(assemble(load(SCENARIO).rotor)) * RPM
    first, second = crit[0], crit[2]  # 2555.8 and 3792.1 rpm
    speed, amp = _amplitude(runup, 1)  # disk 1 (196 kg) leads the first pair of modes
    assert first <= speed[np.argmax(amp)] <= 1.15 * first
    speed, amp = _amplitude(runup, 8)  # disk 2 (55 kg) leads the second
    window = (speed > 3300) & (speed < 4200)
    assert second <= speed[window][np.argmax(amp[window])] <= 1.10 * second
    assert amp[window].max() > 2 * amp[(speed > 3000) & (speed < 3300)].max()
