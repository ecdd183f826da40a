"""Reference: Jei & Lee, Table 4 (damped whirl speeds / log decrements at 20000 rpm, full and
truncated modal models) and Table 5 (undamped major critical speeds) of the general rotor
(Table 3 data as reconstructed in PAPER-NOTES).

Tolerances from the issue: frequency 0.05 % (full) and 0.1 % (truncated), log decrement 3 %
(the reconstruction reproduces the printed log decrements to about 1 %).  The first row of
the full column uses 3113.55 (PAPER-NOTES: 3133.55 is a misprint).
"""

import numpy as np
import pytest

from rotorsim.analysis.critical import critical_speeds
from rotorsim.analysis.modal import whirl
from rotorsim.analysis.reduction import modal_basis, reduce, reduced

from .conftest import RPM

TABLE4_FULL = [
    (3113.55, 0.1604e0),
    (12989.1, 0.1097e-3),
    (15543.7, 0.2842e-1),
    (16048.1, 0.1516e-1),
    (17229.8, 0.7069e-2),
    (21739.8, 0.8733e-3),
    (23388.6, 0.7736e-2),
    (23890.1, 0.6500e-2),
    (24742.7, 0.3460e-1),
]
TABLE4_TRUNCATED = {
    10: [3113.48, 12988.9, 15544.1, 16047.9, 17229.8, 21740.0, 23388.6, 23890.5, 24744.2],
    8: [3113.47, 12986.9, 15549.3, 16047.7, 17229.6, 21744.3, 23390.2, 23897.8, 24748.7],
    6: [3112.03, 12923.8, 15663.3, 16036.5, 17228.3, 21767.1, 23401.9, 24102.5],
    4: [3075.59, 12613.5, 15957.7, 17107.8, 22835.7, 23873.4],
    2: [15942.2, 17100.8, 22854.3, 23920.3],
}
TABLE5 = [2555.86, 2558.07, 3792.10, 3802.38, 5920.83, 6198.84, 16079.3, 16390.5]
SPEED = 20000 / RPM


def test_table4_full_model(general_system):
    modes = whirl(general_system, SPEED)
    ref_w, ref_d = np.array(TABLE4_FULL).T
    np.testing.assert_allclose(modes.whirl_speeds[:9] * RPM, ref_w, rtol=5e-4)
    # The second mode's log decrement is 1e-4: printed 0.1097E-3, reproduced 0.1111E-3 (1.3 %).
    np.testing.assert_allclose(modes.log_decrements[:9], ref_d, rtol=3e-2)


@pytest.mark.parametrize("r", sorted(TABLE4_TRUNCATED, reverse=True))
def test_table4_truncated_columns(general_system, r):
    """Eq. (31)-(34) with the basis from (k − Ω²n) (PAPER-NOTES erratum); each printed value
    is matched to the nearest computed whirl speed (the printed columns skip some rows)."""
    w = whirl(reduced(general_system, SPEED, r), SPEED).whirl_speeds * RPM
    for ref in TABLE4_TRUNCATED[r]:
        nearest = w[np.argmin(np.abs(w - ref))]
        assert abs(nearest - ref) <= 1e-3 * ref, (r, ref, nearest)


def test_table5_critical_speeds(general_system):
    np.testing.assert_allclose(critical_speeds(general_system)[:8] * RPM, TABLE5, rtol=5e-4)


def test_ritz_basis_at_neighbouring_speed(general_system):
    """Eq. (35): the r = 10 basis of 20000 rpm still gives the whirl speeds at 19000 rpm within
    0.1 % of the full model (invariant: the Ritz estimate converges to the full model)."""
    basis = modal_basis(general_system, SPEED, 10)
    near = 19000 / RPM
    w_ritz = whirl(reduce(general_system, basis), near).whirl_speeds[:9]
    w_full = whirl(general_system, near).whirl_speeds[:9]
    np.testing.assert_allclose(w_ritz, w_full, rtol=1e-3)


def test_full_basis_reproduces_full_model(general_system):
    """Invariant: with every mode of both planes the transform is exact."""
    w_red = whirl(reduced(general_system, SPEED, general_system.half), SPEED).whirl_speeds
    w_full = whirl(general_system, SPEED).whirl_speeds
    np.testing.assert_allclose(w_red, w_full, rtol=1e-9)
