"""Component equations: one module per component of Sec. 2.

Every inertial component goes through :mod:`rotorsim.elements.section`, the
kinetic energy of a rigid cross section in the rotating frame (Eqs. 1 and 11);
the rigid disk applies it at a node (a point mass is a symmetric disk, a pedestal's
mass a point mass without rotations), the shaft element integrates it along the
element with the Timoshenko shape functions of App. B.  Every support to ground or
to a pedestal (bearing, spring, damper, rigid support) goes through
:mod:`rotorsim.elements.bearing`.
"""
