"""Analyses of an assembled :class:`~rotorsim.system.System`, as free functions.

- :mod:`.modal`: whirl speeds, log decrements, mode shapes (Eqs. 26-29), Campbell
  diagrams, undamped whirl along a whirl ratio (Eq. 30);
- :mod:`.critical`: major critical speeds (Eq. 41);
- :mod:`.stability`: instability regions over a speed range;
- :mod:`.reduction`: modal transform (Eqs. 31-35);
- :mod:`.forced`: unbalance and gravity forced response (Eqs. 36-40);
- :mod:`.method`: which formulation a rotor needs (rotating-frame LTI, stationary-frame
  LTI, Floquet) and the whirl analysis that dispatches on it; the analyses above dispatch too;
- :mod:`.stationary`: an axisymmetric rotor on anisotropic bearings in the stationary frame;
- :mod:`.floquet`: periodic coefficients (asymmetric rotor, anisotropic bearings): monodromy
  over half a revolution, Hill's method, frequencies resolved by mode-shape content;
- :mod:`.harmonic`: the steady periodic response by multi-harmonic balance.
"""

RPM = 30.0 / 3.141592653589793  # rad/s -> rpm


def rpm_to_rad(speed_rpm):
    """Convert rpm to rad/s."""
    return speed_rpm / RPM
