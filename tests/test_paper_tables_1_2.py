"""Reference: Jei & Lee, Table 1 (whirl speeds at 15000 rpm) and Table 2 (major critical speeds),
uniform asymmetric shaft, 5 elements, rotary inertia on, shear off.

Table 2 lost its numbers in the OCR; the reference values are the reconstruction of
PAPER-NOTES (Eq. 41, exact / 5 elements).  Tolerance 0.05 % as in the issue: the
printed values have 6 significant digits and the FE-vs-exact differences reach 0.5 %.
"""

import dataclasses

import numpy as np
import pytest

from rotorsim.analysis.critical import critical_speeds
from rotorsim.analysis.modal import whirl
from rotorsim.assembly import assemble

from .conftest import RPM

TABLE1_EXACT = [4599.67, 5090.49, 10402.4, 19552.5, 25178.8, 27090.4, 34733.2, 56420.1]
TABLE1_FEM = [4594.84, 5111.91, 10402.0, 19552.8, 25190.4, 27225.6, 34751.1, 56557.5]
TABLE2_EXACT = [4367.83, 4723.36, 10268.79, 10583.02, 19384.90, 21232.18, 40160.91, 47020.43]
TABLE2_FEM = [4368.09, 4723.59, 10272.06, 10585.57, 19405.13, 21251.08, 40312.18, 47194.02]


def refined(scenario, n):
    rotor = scenario.rotor
    return assemble(dataclasses.replace(rotor, elements=tuple(dataclasses.replace(e, subdivisions=n) for e in rotor.elements)))


def test_table1_fem_column(uniform_system):
    w = whirl(uniform_system, 15000 / RPM).whirl_speeds[:8] * RPM
    np.testing.assert_allclose(w, TABLE1_FEM, rtol=5e-4)


def test_table1_exact_column_refined_mesh(uniform_scenario):
    w = whirl(refined(uniform_scenario, 16), 15000 / RPM).whirl_speeds[:8] * RPM
    np.testing.assert_allclose(w, TABLE1_EXACT, rtol=5e-4)


def test_table2_fem_column(uniform_system):
    np.testing.assert_allclose(critical_speeds(uniform_system)[:8] * RPM, TABLE2_FEM, rtol=5e-4)


def test_table2_exact_column_refined_mesh(uniform_scenario):
    np.testing.assert_allclose(critical_speeds(refined(uniform_scenario, 16))[:8] * RPM, TABLE2_EXACT, rtol=5e-4)


@pytest.mark.parametrize("n", [1, 2, 4, 8])
def test_mesh_convergence_is_monotone_toward_exact(uniform_scenario, n):
    """Refining the mesh brings every critical speed closer to the exact column."""
    coarse = np.abs(critical_speeds(refined(uniform_scenario, n))[:8] * RPM - TABLE2_EXACT)
    fine = np.abs(critical_speeds(refined(uniform_scenario, 2 * n))[:8] * RPM - TABLE2_EXACT)
    assert np.all(fine <= coarse + 0.02)
