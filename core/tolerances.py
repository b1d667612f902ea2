"""Every numerical threshold of the solver, with its reason. Lengths in metres."""

# Total positional variance (m^2) below which a marker "does not move": 1e-10 m^2 is a spread
# of 0.01 mm, far below any optical system's noise.
STATIONARY_VARIANCE = 1e-10

# Second-largest / largest eigenvalue of the corrected scatter under which the samples lie on
# a line: a rotation point is then undefined (double precision leaves ~1e-16; motion gives >1e-6).
COLLINEAR_RATIO = 1e-9

# Largest / smallest eigenvalue ratio above which the motion is planar: a hinge (the
# dissertation listing's threshold, METHOD.md section 6).
HINGE_RATIO = 1e4

# Cap half-angle (degrees) under which the closed form loses to the MLE (METHOD.md section 3):
# refine='auto' then takes Gauss-Newton steps on the geometric error.
SMALL_CAP_DEGREES = 30.0
GAUSS_NEWTON_STEPS = 2

# The net turning of a hinge's markers must exceed this fraction of their scatter for the
# right-hand rule to set the axis sign; otherwise the largest component is made positive.
AXIS_SIGN_MIN_TURN = 0.05
