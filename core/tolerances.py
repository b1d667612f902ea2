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
# dissertation listing's threshold, docs/METHOD.md section 6).
HINGE_RATIO = 1e4

# fit_joint also calls a joint a hinge when circles in the least-variance plane explain the
# samples nearly as well as spheres do: in-plane radial residual variance under this multiple
# of the sphere fit's. A hinge's markers move on circles (ratio about 1, even when noisy parent
# frames blur them out of plane by millimetres, far above what HINGE_RATIO allows); a ball
# joint's sweep 2-D patches whose projections fill discs (ratio 5 or more at +-10 degrees of
# secondary motion).
HINGE_RESIDUAL_RATIO = 2.0

# Cap half-angle (degrees) under which the closed form loses to the MLE (docs/METHOD.md section 3):
# refine='auto' then takes Gauss-Newton steps on the geometric error.
SMALL_CAP_DEGREES = 30.0
GAUSS_NEWTON_STEPS = 2
# ...and on, damped, until a step moves the centre less than this fraction of the radius (the
# closed form at a 20 degree cap can start centimetres off), at most MAX_STEPS, halving a step
# that raises the error at most HALVINGS times.
GAUSS_NEWTON_TOLERANCE = 1e-6
GAUSS_NEWTON_MAX_STEPS = 50
GAUSS_NEWTON_HALVINGS = 12
# The noise correction (C - sigma^2 I) may take at most this fraction of the scatter's smallest
# eigenvalue across the cap (the second smallest for joints, whose hinges legitimately have
# none): past it the correction would flip the fit through a singular matrix, sending the
# centre metres away, when the noise is as large as the cap is deep.
NOISE_CORRECTION_CAP = 0.5
# A joint fit whose ball centre lies over this many times the samples' RMS spread from their
# mean is treated as planar (in-plane, like a hinge): a real joint's markers sit 1-5 spreads from
# it even at 20 degree caps, a flat cloud sends the centre metres away.
FAR_CENTRE = 20.0
# ...and also when the noise exceeds this fraction of a marker's cap depth r (1 - cos theta):
# the algebraic fit's bias grows with (noise / depth)^2 while the MLE's does not; at 0.05 the
# bias is still under a tenth of the standard error, past it the steps pay for themselves.
CAP_DEPTH_NOISE = 0.05

# The net turning of a hinge's markers must exceed this fraction of their scatter for the
# right-hand rule to set the axis sign; otherwise the largest component is made positive.
AXIS_SIGN_MIN_TURN = 0.05

# Frame construction: two markers closer than 0.1 mm cannot define a direction.
MIN_FRAME_EDGE = 1e-4

# A baked rotation key counts as outside a figure's limit when it passes it by more than this
# (radians, 0.006 degrees): keys and limits are stored in float32 (1e-7 relative) and the Euler
# decomposition is exact to 1e-12, so anything past it is the data, not rounding.
LIMIT_SLACK = 1e-4

# A solved hinge axis twists the bones it turns (Bake Figure) only when it lies within this many
# degrees of square to them (median over frames): a knee or elbow axis is within 10-15 degrees of
# square to its bones on real captures; one at 35 degrees (seen on a CMU breakdance take's knee)
# is a poor fit whose twist would be wrong by tens of degrees, so the markers give it instead.
HINGE_TWIST_DEGREES = 30.0

# Bake Figure keys a child bone's location only where the data moves its head more than this
# (metres) off its rest offset from the parent (the subject's median segment length): under it
# the bone's length alone keeps the head within the 1 mm the bake promises, and fewer bones carry
# location keys.
STRETCH_KEY = 1e-3

# Blender's FBX importer gives a bone its tail on its children's mean offset along +Y and connects
# a child whose head meets that tail to 1e-6 relative in every coordinate; a connected bone drops
# its location keys (the default bake's FBX came back 43-52 mm off on CMU takes). When the file has
# a bind pose (a skinned mesh goes with it), each located child's rest head is moved this fraction
# of the armature's extent (at least 1 m) across its parent's axis for the export, its keys
# compensating: 4e-6 clears the importer's test even on the coordinate holding the extent (the
# move splits over three axes, each at least 1/sqrt(3) of it).
FBX_OFF_AXIS = 4e-6
# Without a bind pose the importer's rest is the pose the export is made from: a frame before the
# take where each located child stands this fraction of the extent off its parent's axis. No frame
# of the take changes, so it is large, 25 times clear of the test: 0.17 mm on a 1.7 m figure.
FBX_STATIC_OFF_AXIS = 1e-4

# Stable-frame filter: samples this many frames from a gap are dropped (interpolated or
# ramping marker reconstructions), and samples whose distance to a segment mate departs from
# its median by more than max(SWAP_DISTANCE, SWAP_MADS median absolute deviations) are taken
# for marker swaps or ghosts (rigid mates keep their distance within a few millimetres).
GAP_EDGE_FRAMES = 2
SWAP_DISTANCE = 0.015
SWAP_MADS = 8.0
# A sample farther than this (m) from where most of its segment mates keep it (and past SWAP_MADS
# deviations) frames nothing either: skin markers slide up to 30 mm over the bone (bone-pin studies,
# as SEGMENT_SCATTER), so only a ghost or a swap lands farther.
GHOST_DISTANCE = 0.030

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
# ...and when no marker's spread in the parent's frame reaches this multiple of what its
# frame-to-frame jitter alone gives (1 for pure noise; smooth motion at 100 Hz gives thousands).
MOTION_OVER_JITTER = 10.0

# --- real captures -------------------------------------------------------------------------

# Cluster frames: the second singular value of a frame's marker scatter (squared extents) under
# this fraction of the first means the visible markers are (nearly) collinear: no rotation is
# defined. 1e-3 is a triangle about 3% as wide as it is long (a foot's heel-toe-metatarsal
# triangle is 20%).
CLUSTER_MIN_SPREAD = 1e-3

# Gaps up to this long (seconds) are bridged by cubic interpolation for building segment frames
# only (never as fitting samples): about a fifth of a gait cycle, over which a marker's path
# stays close to a cubic (Vicon and Qualisys fill comparable gaps by default).
MAX_FILL_SECONDS = 0.25
# ...with the tangents at each edge from a parabola through this many samples (a one-frame
# difference would carry twice the marker noise into the whole gap; a line's slope belongs to
# the middle of its samples, not to the edge).
FILL_SLOPE_SAMPLES = 12

# Rigidity: frames whose RMS change of a segment's inter-marker distances exceeds
# RIGIDITY_MIN + RIGIDITY_MADS median absolute deviations of its median are soft-tissue bursts
# or marker swaps; they get no weight in the joint fits (skin markers slide 1-3 cm, so the
# floor is set at 8 mm).
RIGIDITY_MIN = 0.008
RIGIDITY_MADS = 4.0

# A marker no marker set names joins the segment whose markers keep their distances to it:
# distance standard deviation under JOIN_STD (wands and clusters stay within 1-3 mm; skin
# markers of a neighbouring segment drift by centimetres), at least JOIN_CONTRAST times lower
# than for any other segment (a static trial, where everything is rigid, joins nothing).
JOIN_STD = 0.006
JOIN_CONTRAST = 3.0

# A marker seen in fewer than this share of the frames of any take is left out: a static
# trial's knee alignment device, pooled with walks that lack it, would leave the thigh without
# a consistent set of frame markers.
TRACK_MIN_SHARE = 0.2

# The parent's frame is smoothed for the joint fits (core/maths/smoothing.py) by a quadratic
# Savitzky-Golay fit over this many seconds either side of each frame: 5 frames at 120 Hz, 11 in
# all, whose response (from its weights) is 0.97 at 6 Hz, 0.83 at 10 Hz and down 3 dB at 11.8 Hz,
# while white noise passes at 0.46; nearly all of a body segment's motion in walking and running
# lies below 6 Hz (Winter 2009, Biomechanics and Motor Control of Human Movement, ch. 2). The
# truth benchmark measured 3 and 5 frames at 120 Hz over its grid: the worst joint of the clean
# cells 6.3 and 6.0 mm, against 9.8 mm unsmoothed; the cells with soft tissue within 0.1 mm.
FRAME_SMOOTHING_SECONDS = 5 / 120

# Jackknife over time: blocks of consecutive frames (docs/METHOD.md section 13: K >= 10).
JACKKNIFE_BLOCKS = 10

# Anatomical priors: the standard deviation per axis (m) of each rule's joint centre, by the rule
# it came from (core.maths.anatomy.JointPrior.source).
# - davis: the Davis regression is 25.0 +- 6.7 mm from CT (Mantovani et al. 2016, via Fiorentino
#   et al. 2016): sqrt((25.0^2 + 6.7^2) / 3) = 14.9 mm per axis.
# - chord: Plug-in Gait's knee and ankle from a caliper width and a palpated lateral marker: a few
#   millimetres of palpation and caliper error.
# - anchor, chord (figure depth), centroid, landmarks, anchor pair: the figure's offset from the
#   subject's markers. Measured by `benchmarks/truth.py --priors 15` (30 synthetic subjects unlike
#   the figure: height 0.9-1.1, segments 5-10% apart, markers 10 mm from the set's places, soft
#   tissue 0-15 mm on the thigh, walking and wide-range motion): RMS per axis 9.3 mm for a single
#   anchor marker over all soft tissues (knees, elbows, ankles, shoulders: 7.0-10.4; see below for
#   its clean part), 7.6 mm for the centroid rule (hips,
#   waist, neck: 5.1-8.9), 5.7 mm for two straddling markers (the wrists: 5.3-6.1). Their mean
#   offsets, 1-5 mm, are within what 30 subjects can tell from zero, so no bias is removed.
#   A single anchor marker is a skin marker: its soft tissue moves the centre with it, so the rule
#   claims sqrt(anchor^2 + the parent's soft tissue seen); `benchmarks/truth.py --priors 6` (192
#   anchors per thigh soft tissue) measures 7.7 mm per axis clean, 8.6 and 8.8 at 8 and 15 mm with
#   2.5 and 4.7 mm seen (claimed 7.7, 8.1 and 9.0).
PRIOR_SD = {"davis": 0.0149, "chord": 0.008, "chord (figure depth)": 0.0093, "anchor": 0.0077,
            "centroid": 0.0076, "landmarks": 0.0057, "anchor pair": 0.0057}
# A single anchor marker on the joint's flexion axis (a lateral epicondyle or malleolus: the knee,
# elbow and ankle markers; its offset taken along the fitted axis where that is trusted, else the
# figure's offset within AXIS_TRUST_DEGREES of the figure's first rotation axis): the standard
# deviation (m) along the offset and per axis across it, before its soft tissue (added in every
# direction as for PRIOR_SD's anchor). The offset is the joint's half width, which scales with the
# subject; where the marker sits around the axis is the palpation's error. `benchmarks/truth.py
# --priors 6` (144 knees, elbows and ankles, clean) measures 3.1 mm along and 9.3 mm across (10.5
# and 10.9 across at 8 and 15 mm thigh soft tissue, claimed 9.9 and 10.9): the isotropic 7.7 mm
# claimed 2.5 times the error along and 0.8 of it across. The shoulders' acromion markers, off that
# axis, keep PRIOR_SD's anchor (7.7 mm measured per axis on them).
PRIOR_AXIS_SD = (0.0031, 0.0093)
# A prior is set aside when the data and it lie farther apart than their covariances allow: their
# squared Mahalanobis distance over the directions the data measure past the 99.9% point of
# chi-square with that many degrees of freedom (1, 2 or 3). A figure of other proportions (a
# 1.1 m shin) then does not drag a well-measured centre hundreds of millimetres, and one consistent
# subject in a thousand loses its prior by chance.
PRIOR_CONFLICT_CHI2 = {1: 10.83, 2: 13.82, 3: 16.27}
# ...with the data's standard deviations allowed to be this many times what they claim: the truth
# benchmark measures the error over the claimed deviation at up to 2 (RMS) for ankles and wrists in
# walking with soft tissue, where the artefact repeats every stride and no resampling sees it.
DATA_SD_SLACK = 2.0
# One subject has one skeleton: the standard deviation (m) of the difference between a left and a
# right limb bone's length. Anatomical leg-length differences average 5.2 mm (Knutson 2005, Chiropr
# Osteopat 13:11): a mean absolute difference of 5.2 mm is a spread of 5.2 / sqrt(2 / pi) = 6.5 mm
# for the leg, 6.5 / sqrt(2) = 4.6 mm for each of its two bones. The arms are taken alike.
SYMMETRY_SD = 0.0046
# ...applied only to a pair whose difference is within this many standard deviations of the
# difference's combined spread (the data's along the bones and SYMMETRY_SD): the usual 3-sigma
# gate, which passes 99.7% of pairs that are as symmetric as anatomy says; past it the difference
# is real (a prosthesis, a marker on the wrong segment) and forcing agreement would hide it.
SYMMETRY_GATE = 3.0
# Two markers whose midpoint lies within ANCHOR_PAIR of the figure's joint straddle it; otherwise
# the nearest marker within ANCHOR_MAX anchors it.
# A measured hinge axis places the anchor's offset (the lateral knee marker lies on the flexion
# axis) only within this angle of the figure's axis; marker placement differs from the figure's
# by 10-20 degrees, pronation or soft tissue send a fitted elbow axis anywhere.
AXIS_TRUST_DEGREES = 30.0
# Soft tissue shifts a joint fit systematically by its slow RMS times a single sample's error
# (a bias no resampling sees) when the motion is narrow; over a wide sweep the artefact, a function
# of the pose, changes and partly averages out. The truth benchmark (benchmarks/truth.py, the
# data's error over its claimed deviation per joint and motion) measures that ratio at about 1 up
# to 45 degrees of sweep, 0.4 at 100 and 0.25 at 180 (hips, knees, shoulders, elbows, waist, neck):
# past this sweep the bias term is scaled by (STA_SWEEP_DEGREES / sweep)^2.
STA_SWEEP_DEGREES = 45.0
# Functional methods on skin markers are not better than about a centimetre (Ehrig et al. 2006):
# clusters and wands slide over the bone as rigid bodies, which no rigidity test and no
# resampling in time can see. Every measured direction of a data estimate carries at least this
# standard deviation (m).
MODEL_SD = 0.01
# ...in full once the capture's markers show this much slow soft-tissue motion (RMS change of
# their distances, m; skin markers show 3-15 mm), in proportion below it (rigid markers: none).
STA_FULL = 0.003
ANCHOR_PAIR = 0.02
ANCHOR_MAX = 0.08
# PROCESSING lengths are millimetres (Vicon); a value under this is already metres.
PROCESSING_METRES_BELOW = 5.0
# Smallest standard deviation (m) a data estimate is credited with in a direction it measures:
# below a tenth of a millimetre nothing is physically known.
COVARIANCE_FLOOR = 1e-4

# Plausibility: a bone outside IMPLAUSIBLE_SHORT..IMPLAUSIBLE_LONG times its figure length, or
# a centre farther from its nearest marker than IMPLAUSIBLE_DEPTH metres plus twice the figure's
# depth, is flagged. Adults' statures span 1.45-2.05 m against the figure's 1.75 m (+-17%) and a
# segment's share of stature varies by +-15% (Winter's anthropometric tables): 0.7-1.4; the bounds
# leave a margin beyond that (every lab capture in the real-captures benchmark lies within
# 0.75-1.35).
IMPLAUSIBLE_SHORT = 0.6
IMPLAUSIBLE_LONG = 1.6
IMPLAUSIBLE_DEPTH = 0.05
# ...and a left and a right bone (thigh, shank, upper arm, forearm) whose lengths differ by more
# than this (m). Anatomical leg-length differences average 5.2 mm, SD 4.1 mm (Knutson 2005, Chiropr
# Osteopat 13:11); 20 mm is where a difference counts as clinically significant (Gurney 2002, Gait
# Posture 15:195). Twice that is a marker on the wrong segment or a centre off its limb, not a
# person: the real-captures benchmark's solves differ by 11 mm at most.
IMPLAUSIBLE_LEFT_RIGHT = 0.04

# Orientation sanity at import: markers whose median height is under minus this (m) are well
# below the floor, the capture upside down; markers spreading more than SIDEWAYS_RATIO times wider
# across the floor than upward in most frames, over at least SIDEWAYS_MIN_EXTENT metres, lie on
# their side (a standing or walking person is about three times taller than wide).
UPSIDE_DOWN_DEPTH = 0.2
SIDEWAYS_RATIO = 1.5
SIDEWAYS_MIN_EXTENT = 0.5

# Segments from the motion (core.maths.segmentation, docs/METHOD.md section 17). Distance spreads
# are taken over SEGMENT_FRAMES evenly spaced frames (a 5000-frame take's spread differs from the
# full take's by under 0.2 mm on the truth benchmark's subjects), needing SEGMENT_MIN_FRAMES of them
# with both markers seen. A pair's spread is half its distance's central 90% range. On the truth
# benchmark's subjects (1 mm noise) markers of one segment stay under 2.5 mm clean and 5.7 mm with
# 8 mm thigh soft tissue: SEGMENT_TIGHT merges need no more than the tests of a turn below
# (distances alone can miss a turn: a walking elbow flexes 30 degrees while CMU's upper-arm
# marker keeps its distances to the forearm's within 3-7 mm). Real technical
# clusters deform more (the Eb015 pelvis cluster's fourth marker: 15 mm; synthetic upper arms at
# 15 mm thigh soft tissue: 12 mm): up to SEGMENT_LOOSE a merge also needs to span under
# SEGMENT_EXTENT metres (a body segment's skin markers lie within 0.35 m of each other: trunk,
# thigh, foot). Every merge needs the two clusters not to turn against each other by more than
# SEGMENT_TURN degrees (half the central 90% range of the angle between one marker pair of each;
# a rigid pair 10 cm apart with 5 mm of skin motion turns by under 3 degrees, a walking ankle or
# knee by 10 or more); a lone marker joining three or more must stray from its place in their frame by under
# SEGMENT_SCATTER, and one joining a pair from its place beside it by as little (the turn of the
# pair's direction against the direction to it, times that arm) (90th percentile; bone-pin studies
# measure thigh skin markers moving up to 30 mm; the Eb015 pelvis cluster's wobbling fourth
# marker: 21 mm, a hand marker beside the forearm on the truth benchmark: 100 mm, a walking shin
# marker beside the thigh and knee markers: 38 mm at 60 degrees of flexion).
SEGMENT_FRAMES = 400
SEGMENT_MIN_FRAMES = 40
SEGMENT_TIGHT = 0.006
SEGMENT_LOOSE = 0.020
SEGMENT_TURN = 6.0
SEGMENT_EXTENT = 0.45
SEGMENT_SCATTER = 0.030
# A found cluster of five or more markers is split where a pair at least SEGMENT_PAIR metres apart
# turns against the others by over SEGMENT_TURN (the "rigid pair 10 cm apart" above; on the truth
# benchmark's walks the pairs of one segment turn by at most 4.5 degrees against the rest, with
# 15 mm thigh soft tissue, an upper arm's pair against its forearm's markers by 8.9).
SEGMENT_PAIR = 0.10
# The tree of clusters (core.maths.articulation): joint fits over JOINT_FRAMES evenly spaced frames;
# a joint joins only where its geometric RMS residual is under JOINT_COST metres (the truth
# benchmark's joints: under 12 mm RMS with 15 mm thigh soft tissue; a box or a chair moved by the
# subject: over 40 mm) with its centre within JOINT_REACH (and twice its standard error) of the
# markers (a hip centre lies 0.1-0.2 m from the pelvis and thigh markers); among joints that do,
# the residual and the centre's standard error in quadrature rank them (a lone marker's residual
# alone).
JOINT_FRAMES = 600
JOINT_COST = 0.025
JOINT_REACH = 0.30
# ...and once nothing joins the person's tree within that, a cluster whose joint to one of its
# clusters of three or more markers lies within JOINT_REACH_LAST: a walk with 15 mm of thigh soft
# tissue fits a two-marker thigh's hip 0.32 m from its nearest marker (0.23 m true, 90 mm along the
# hip's barely turned flexion axis; the labels-free synthetic take of seed 4), and the whole leg
# was left out as an object that is not the person. Half as far again as JOINT_REACH leaves room
# for a centre that far off on a larger subject; a box or a chair still fails JOINT_COST.
JOINT_REACH_LAST = 0.45
# Onto the figure (core.maths.mapping): each cluster's median height above the floor (the
# FLOOR_PERCENTILE-th percentile of the person's marker heights) and distance from the trunk's
# vertical against its segment's at the figure's rest, in units of PLACE_SCALE metres (segment
# centres of adults 1.5-1.9 m tall lie within 0.15 m of a 1.75 m figure's), each at most
# PLACE_CAP (under EXTRA_CLUSTER: hands and feet move far from their rest, and a cluster the
# topology places is better used than left out); a leaf segment's
# place is LEAF_REACH beyond its joint. Each figure segment with no cluster costs EMPTY_SEGMENT
# where its joint is fixed and its children still find theirs (a neck without markers), and
# MISSING_SEGMENT where its whole branch is missing (a lower-body set's arms) or its joint turns
# and its children find theirs (a marker set with forearm but no upper-arm markers is as rare as
# one without the hand's), each segment below a missing branch's first adding MISSING_BELOW (a
# study leaves a limb unmarked whole, so one arm missing costs less than a lone cluster laid on
# that arm's upper arm with its forearm and hand missing: chest, head and one arm, numbered, were
# laid with the head as the other upper arm, a margin of 0.07-0.9; `benchmarks/any_markerset.py`
# part 6 solves 12 of 24 cells without the left arm at 0.5, against 5 at 1.0; at 0.75 the three
# wide-range takes of seed 5 stay refused, at 0.25 part 5 lays a walk's upper body wrong, none of its
# 23 markers on its segment); each of the person's clusters no segment
# takes costs EXTRA_CLUSTER, and BETWEEN_CLUSTER where it sits between two segments (a scapula
# between chest and upper arm): more than two capped places, so that a limb's chain is never
# shifted by one to spare a poor fit. The trunk travelling over WALK_TRAVEL metres gives the forward
# direction where no feet or forearms do.
# The person's size against the figure's is not known: the layout is scored with the data's
# heights and distances divided by each of STATURE_SCALES, plus (log scale / STATURE_SD)^2 (in
# the units of the place cost: squared standard scores), and the best kept. Adult stature is
# about 1.76 +- 0.07 m in men and 1.63 +- 0.07 m in women (NCD Risk Factor Collaboration, eLife
# 2016): against the figure's own size a spread of 4% each and 8% between them, 6% together. A
# step of 7.5% puts a segment centre 1.2 m up within 4.5 cm of its scaled place, a tenth of
# PLACE_SCALE's cost. The size's own cost keeps an unlikely size from fitting a wrong layout (a
# lower body's leg laid as an arm at 0.85).
STATURE_SCALES = (0.85, 0.925, 1.0, 1.075, 1.15)
STATURE_SD = 0.06
# A segment laid between two found joints also scores how far their distance (over the person's
# size) lies from the figure's between the segments' joints, in standard scores: the spread is
# BONE_SPREAD of the figure's length and the two joints' costs in quadrature, free within
# BONE_FREE standard scores, at most BONE_CAP (two joints placed badly by a narrow arc mislead).
# Limb proportions vary by about 4% between people (arm length over anterior iliac spine height
# 0.76 +- 0.03, Brush Foundation study, Acta Orthopaedica 2017); the truth benchmark's subjects'
# segments by 5-10%: within 2 x 10% every real bone is free, while an upper arm laid across the
# forearm (the wrist at the elbow: half the figure's length) is 5 standard scores short.
BONE_SPREAD = 0.10
BONE_FREE = 2.0
BONE_CAP = 9.0
FLOOR_PERCENTILE = 1.0
PLACE_SCALE = 0.15
PLACE_CAP = 1.5
LEAF_REACH = 0.10
EMPTY_SEGMENT = 0.5
MISSING_SEGMENT = 1.0
MISSING_BELOW = 0.5
EXTRA_CLUSTER = 2.0
BETWEEN_CLUSTER = 4.0
WALK_TRAVEL = 1.0

# A bundled set's labels decide a capture's segments where they name at least LABELLED_SHARE of its
# markers (the real-captures benchmark's lab captures: 0.78-1.0; captures of other sets that a
# bundled set happens to name in part: 0.18-0.27); elsewhere the motion decides. A person is
# found when the figure's layout puts at least MIN_PERSON_SEGMENTS segments on clusters (a pelvis
# and one leg's thigh and shank; a chest, upper arm and forearm).
LABELLED_SHARE = 0.6
MIN_PERSON_SEGMENTS = 3
# A found layout is trusted ('high' confidence) when the next layout scores CONFIDENT_MARGIN
# worse and geometry, not labels, decided the sides (the truth benchmark's wide-range subjects:
# margins 7.8-14; a quarter of it is 'medium', below that 'low').
CONFIDENT_MARGIN = 4.0
# A layout is also 'low' where over MISPLACED_SHARE of the clusters on its segments between two
# joints (a leaf's place is a guess, LEAF_REACH beyond its joint) lie beyond PLACE_CAP of their
# place at the figure's rest: then the topology alone laid them (measured: the truth benchmark's
# numbered walks upright, at most 1 of 9, and turned onto their side, 9 of 9 and 10 of 10; the real
# captures solved from the motion, at most 1 of 10; a lower-body cluster walk, counting its feet as well, 4
# of 7, as its feet hang in the air and its sacral cluster sits 14 cm behind the hips).
MISPLACED_SHARE = 0.5
# Landmarks calibrated by a static trial (core.maths.calibration) give a found segment's markers
# places on the figure where three or more, off one line by CALIBRATION_SPAN metres (a landmark
# palpated 1 cm off turns a narrower triangle by over 30 degrees), fit the set's places (scaled,
# turned and shifted) within CALIBRATION_RMS metres RMS. Measured on the truth benchmark's subjects
# with technical clusters (core.synthetic.clusters; landmarks 10 mm off the set's places,
# proportions 5% off the figure; 8 subjects, 54 segments): 2-17 mm; the same with two landmarks
# swapped: medial and lateral condyles 28-36 mm, malleoli 41-48, an ASIS and a PSIS 110.
# Palpated landmarks scatter by up to 21 mm between examiners (Della Croce, Cappozzo, Kerrigan
# 1999, Med Biol Eng Comput 37:155).
CALIBRATION_SPAN = 0.02
CALIBRATION_RMS = 0.025
# Placement (core.maths.placement): a segment's found markers take a bundled set's labels and
# positions where the median distances among them and the segment's joints match the set's
# within PLACEMENT_RMS metres RMS (the truth benchmark's wide-range subjects, placed 10 mm off
# the set, proportions 5-10% off the figure, 0-15 mm thigh soft tissue, 108 subject-cases: the
# right assignment misfits by 8.6 mm median, 17.8 mm at the 95th percentile, over 30 mm for one
# subject's upper arm under soft tissue, which then keeps the motion's estimate alone) with no
# quadruple of points whose signed volume exceeds PLACEMENT_VOLUME m^3 (edges of 6 cm; a
# centimetre of misplacement flips smaller ones) flipping its handedness, weighted by volume,
# over PLACEMENT_FLIPS (a mirror image flips them all; the truth benchmark's correct assignments
# flip under 10%) where PLACEMENT_QUADRUPLES or more are that large (two markers and two joints
# give one: too few to tell a mirror from misplacement). Each assignment is scored at the scale
# that fits it best within PLACEMENT_SCALE times the subject's limb-to-figure ratio (segments'
# proportions vary by +-15% around stature's). Assignments are scored for up to PLACEMENT_MAX
# markers per segment and PLACEMENT_ASSIGNMENTS ways to assign them (the bundled sets' most:
# 9 markers on one segment, 9! = 362,880; a user's set with more is not tried), the
# PLACEMENT_CANDIDATES best checked for handedness, on the medians of PLACEMENT_FRAMES of the
# tree's frames.
PLACEMENT_RMS = 0.030
PLACEMENT_VOLUME = 2e-4
PLACEMENT_FLIPS = 0.25
PLACEMENT_QUADRUPLES = 3
PLACEMENT_SCALE = 1.25
PLACEMENT_MAX = 8
PLACEMENT_ASSIGNMENTS = 400_000
PLACEMENT_CANDIDATES = 20
PLACEMENT_FRAMES = 200
# Assignments whose misfits lie within PLACEMENT_TIE metres RMS of the best that is not a mirror
# image fit alike (a forearm's two wrist markers, which straddle the wrist, swapped keep every
# distance to the forearm marker and the elbow: their misfits are equal): the one that flips the
# least of the quadruples' volume wins, counted also where fewer than PLACEMENT_QUADRUPLES are
# large. A millimetre is a tenth of what the markers' placement (10 mm) lets distances tell.
PLACEMENT_TIE = 0.001
# A hinge's centre is taken level with the markers nearest its axis (core.maths.placement.level),
# each weighted by 1 / (its distance from the axis line)^2, that distance taken as at least this
# (metres): an epicondyle marker's size and palpation (a centimetre), under a tenth of the other
# markers' 10-25 cm.
HINGE_LEVEL_FLOOR = 0.01
# A segment no set places with its joint centres (a walk's shoulder and elbow centres lie anywhere
# along their axes) takes the set's labels by its markers' median distances to the markers placed
# on the segments it joins, and among its own, against the set's at rest: within
# PLACEMENT_NEIGHBOUR_RMS metres RMS (distances across a joint change with its angle; the truth
# benchmark's walks place hands and upper arms so at 8-34 mm) and PLACEMENT_CONTRAST times nearer than
# any other assignment (there an upper arm's pair fits at 24 mm, swapped at 116: 4.9 times).
PLACEMENT_NEIGHBOUR_RMS = 0.050
PLACEMENT_CONTRAST = 2.0
# The batch report (core.batch.report) marks a take's bone as an outlier among its subject's
# takes when its modified z-score, 0.6745 |x - median| / MAD, exceeds BONE_OUTLIER_Z (Iglewicz &
# Hoaglin 1993's recommended 3.5) and it is over BONE_OUTLIER_FLOOR metres from the median
# (functional hip centres on skin markers are 11 +- 3 mm from dual fluoroscopy, Fiorentino et al.
# 2016: a difference under a centimetre says nothing of a take), among BONE_OUTLIER_TAKES or more
# takes (a median and its deviation need three).
BONE_OUTLIER_Z = 3.5
BONE_OUTLIER_FLOOR = 0.010
BONE_OUTLIER_TAKES = 3

# The fastest a body segment turns (degrees per second). The fastest joint rotation measured in
# sport, elbow extension in baseball pitching, peaks at about 2,300-2,500 deg/s (Fleisig et al.
# 1995, Am J Sports Med 23:233); a fifth above it, a segment frame turning faster between two
# frames is a marker swap or a ghost (core.maths.frames.too_fast: those frames are left to be
# bridged), and a Taylor channel changing faster is an Euler channel swinging through gimbal lock,
# or a flip (core.maths.taylor.breaks: a window edge goes between the two samples).
FASTEST_TURN_DEGREES_PER_SECOND = 3000.0
