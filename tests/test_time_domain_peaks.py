"""Time-domain peaks against independent references.

- Gravity 2× response (stationary frame) of the uniform asymmetric shaft with bearing damping,
  simulated from the static sag at a sweep of constant speeds: the peak is at the Eq. (30)
  root for whirl ratio σ = 1 (half the major critical speed), within the sweep's resolution
  refined by a parabola (0.5 %).
- Reduced model (Sec. 4, r chosen by the user) vs full model: the peak amplitudes of a
  run-up through the first two critical speeds agree within 1 %.
"""

import dataclasses

import numpy as np
import pytest

from rotorsim.analysis.modal import undamped_whirl
from rotorsim.assembly import assemble
from rotorsim.model import Bearing
from rotorsim.profiles import SpeedTable
from rotorsim.simulate import Loads, SolverSettings, simulate

from .conftest import RPM


def test_gravity_2x_peak_is_at_eq30_sigma_one(uniform_scenario):
    rotor = uniform_scenario.rotor
    rotor = dataclasses.replace(rotor, bearings=tuple(Bearing.isotropic(b.node, b.kyy, 1e4) for b in rotor.bearings))
    system = assemble(rotor)
    sigma1 = undamped_whirl(system, 1.0)[0] * RPM
    speeds = np.linspace(0.9, 1.1, 9) * sigma1
    amp = []
    for rpm in speeds:
        res = simulate(system, SpeedTable.constant(rpm / RPM), 0.5, sample_rate=4000, modes=6, nodes=[3], initial="sag")
        late = res.t >= 0.3  # transients decay as e^{-25 t}
        p = res.stationary.y[late, 0] + 1j * res.stationary.z[late, 0]
        amp.append(abs(np.mean(p * np.exp(-2j * res.angle[late]))))  # the 2× circle
    i = int(np.argmax(amp))
    assert 0 < i < len(speeds) - 1
    a, b, _ = np.polyfit(speeds[i - 1 : i + 2], amp[i - 1 : i + 2], 2)
    peak = -b / (2 * a)
    assert peak == pytest.approx(sigma1, rel=5e-3)


def test_reduced_runup_peaks_match_full_model(general_scenario):
    rotor = general_scenario.rotor
    disks = (
        dataclasses.replace(rotor.disks[0], eccentricity=(1e-5, 0.0)),
        dataclasses.replace(rotor.disks[1], eccentricity=(0.0, 2e-5)),
    )
    system = assemble(dataclasses.replace(rotor, disks=disks))
    profile = SpeedTable.ramp(0.0, 5000 / RPM, 5000 / RPM / 0.5)  # through 2556 ... 3802 rpm
    common = dict(sample_rate=4000, loads=Loads(), initial="sag", solver=SolverSettings(rtol=1e-8))
    full = simulate(system, profile, 0.5, **common)
    reduced = simulate(system, profile, 0.5, modes=6, **common)
    pf, pr = full.peaks(), reduced.peaks()
    for a, b in zip(pf, pr):
        assert b["amplitude_m"] == pytest.approx(a["amplitude_m"], rel=1e-2), (a, b)
