"""Every numerical threshold of the solver, with its reason. Lengths in metres."""

# Moments are summed raw (fast); when |mean|^2 exceeds this multiple of the per-sample variance
# the raw sums would lose more than 6 of float64's 16 digits, so they are summed about the first
# sample instead.
RAW_MOMENT_CANCELLATION = 1e6

# Total positional variance (m^2) below which a marker "does not move": 1e-10 m^2 is a spread
# of 0.01 mm, far below any optical system's noise.
STATIONARY_VARIANCE = 1e-10

# Second-largest / largest eigenvalue of the corrected scatter under which the samples lie on
# a line: a rotation point is then undefined (double precision leaves ~1e-16; motion gives >1e-6).
COLLINEAR_RATIO = 1e-9

# Largest / smallest eigenvalue ratio above which the motion is planar: a hinge (the
# dissertation listing's threshold, METHOD.md section 6).
HINGE_RATIO = 1e4

# fit_joint also calls a joint a hinge when circles in the least-variance plane explain the
# samples nearly as well as spheres do: in-plane radial residual variance under this multiple
# of the sphere fit's. A hinge's markers move on circles (ratio about 1, even when noisy parent
# frames blur them out of plane by millimetres, far above what HINGE_RATIO allows); a ball
# joint's sweep 2-D patches whose projections fill discs (ratio 5 or more at +-10 degrees of
# secondary motion).
HINGE_RESIDUAL_RATIO = 2.0

# Cap half-angle (degrees) under which the closed form loses to the MLE (METHOD.md section 3):
# refine='auto' then takes Gauss-Newton steps on the geometric error.
SMALL_CAP_DEGREES = 30.0
GAUSS_NEWTON_STEPS = 2
# ...and also when the noise exceeds this fraction of a marker's cap depth r (1 - cos theta):
# the algebraic fit's bias grows with (noise / depth)^2 while the MLE's does not; at 0.05 the
# bias is still under a tenth of the standard error, past it the steps pay for themselves.
CAP_DEPTH_NOISE = 0.05

# The net turning of a hinge's markers must exceed this fraction of their scatter for the
# right-hand rule to set the axis sign; otherwise the largest component is made positive.
AXIS_SIGN_MIN_TURN = 0.05

# Frame construction: two markers closer than 0.1 mm cannot define a direction.
MIN_FRAME_EDGE = 1e-4

# Stable-frame filter: samples this many frames from a gap are dropped (interpolated or
# ramping marker reconstructions), and samples whose distance to a segment mate departs from
# its median by more than max(SWAP_DISTANCE, SWAP_MADS median absolute deviations) are taken
# for marker swaps or ghosts (rigid mates keep their distance within a few millimetres).
GAP_EDGE_FRAMES = 2
SWAP_DISTANCE = 0.015
SWAP_MADS = 8.0

# A joint seen in fewer frames than this is left unsolved: four samples define a sphere, but a
# handful of frames says nothing about a joint's motion (and the stable-frame filter needs
# context around each sample).
MIN_JOINT_FRAMES = 10

# A joint whose markers sweep less than this (degrees) about the centre gets a warning:
# functional methods need about 20 degrees or more (Ehrig et al. 2006).
LOW_MOTION_DEGREES = 20.0
# Under this sweep of the farthest marker (degrees) the markers only jitter about their parent
# (a marker glued to the wrong segment, a joint held still): the fit would model noise, so the
# joint is left unsolved.
MIN_MOTION_DEGREES = 5.0
