"""The part tree: level-1 parts split at their joints and into their own salient parts.

Level 1 is the paper's decomposition (body 0, parts 1..K). Every node below the requested
depth is then refined once, and its children in turn:

- **Along its length** (a tube: an arm, a leg, a finger). Faces are binned by their
  geodesic distance t from the node's border (the ring where it meets its parent); each
  bin is a ring around the limb. A ring's perimeter is dA/dt (the bin's area over its
  width: exact for a geodesic distance) and its centre the bin's area-weighted centroid.
  A *narrowing* (wrist, ankle) is a perimeter minimum with the limb at least NARROWING
  wider on both sides; a *widening* (a neck's end under a head) is where a limb as thin as
  it has been since the border starts to widen by WIDENING; a *bend* (elbow, knee) is a
  corner of the centre line (of its Douglas-Peucker simplification, so that short upper
  arms and forearms are measured only along themselves) that turns by at least
  BEND_DEGREES, or whose straight pieces do where the corner is a kink (the pieces
  straight, STRAIGHT_DEGREES, or the corner holding KINK_SHARE of the centre line's
  turning; a steady curl, a tentacle's, is none). Only rings that are one loop count
  (not the fingers of a palm, not the two arms of a mug's handle). A straight tube
  LENGTH_RADII long up to its first narrowing is cut halfway first (a straight elbow or
  knee). The first joint from the border splits the node: the node keeps the part before
  it, a child takes the rest (so a limb is a chain, as bones are: upper arm -> forearm ->
  hand).
- **Into salient parts** (a hand's fingers, a head's ears), when it has no joint: the same
  pipeline runs on the node's faces with the node in the role of the body. A part found
  there is kept only if it is salient at this scale: it does not touch the node's border
  (that is where the node itself sticks out of its parent), it is at least
  MIN_SUBPART_SHARE of the node's area, and its neck is under SUBPART_NECK_RATIO of the
  node's widest ring (the tip of a plain tube is cut off by a whole cross-section, a finger
  of a palm by a fraction of it).

- **Hands** (depth >= 2, after the tree is grown): below a node with fingers (children
  of kind finger or sub-part), the palm is cut off the forearm where the rings from the
  fingers' roots have narrowed into the arm (PALM_WIDENING, PALM_CUT); a finger level 1
  left in the palm (MISSED_FINGER_*) and a second finger in a finger's part become finger
  nodes of their own.

- **The body at its waists** (depth >= 2): where the body is a chain of tubes (an ant's
  head and thorax), the same profile from one end of its longest geodesic path splits it
  at every narrowing (BODY_TUBE_RATIO, BODY_NARROWING, BODY_MIN_SHARE); the body keeps its
  largest piece, the others are level-2 nodes below it (BODY_PIECE_LEVEL: level 1 is the
  paper's parts, `labels` unchanged), numbered after the level-1 parts. A piece that
  carries two or more level-1 parts at its far end is an arm instead (ARM_CARRIED_SHARE):
  a level-1 part with those parts as its fingers.

Thresholds were set on the PSB development models (Hand 181-184, Human 1-4, Fourleg,
Armadillo, Teddy, Ant, Octopus) and the articulated creatures of bench/articulated.py;
`python -m bench.evaluate --depth N` and `python -m bench.articulated` measure them.
"""

import functools
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.csgraph as csgraph

from . import labelling
from .cores import by_slices, flatnonzero, no_tick, quietly
from .dual_graph import entries_within, kept_entries

# A ring is a narrowing when the limb's perimeter within JOINT_REACH radii on both sides
# exceeds the ring's by this share (wrists and ankles: 25-60%, PSB elbows and knees
# 10-20%, the noise of a 10k-face limb's profile about 5%).
NARROWING = 0.15
# A neck ends where the perimeter, after staying within WIDENING_START of its thinnest
# ring since the border, rises to WIDENING more within JOINT_REACH radii (a head's rings
# are 1.4-3 times its neck's: the articulated creatures' from 1.4, so 0.5 missed some;
# a forearm widens to an elbow by 10-20%; 0.35 against 0.5: creatures' leaf count right
# on 10 against 7, PSB leaves the same but Glasses 0.154 against 0.145).
WIDENING = 0.35
WIDENING_START = 0.1
# ... and stays that wide for WIDE_RADII neck radii (a head does; the bulge of the rings on
# the outside of a sharp bend, up to 60% on a tube bent round 1.2 radii, is shorter).
WIDE_RADII = 1.0
# A kink of the centre line by at least this angle is a joint (the generator's joints
# 30-60 degrees, measured 25-55 after the centre line's smoothing; bent elbows and knees
# of the PSB humans 40-80; a straight arm's elbow under 10).
BEND_DEGREES = 25.0
# A narrowing is the smallest ring within NARROWING_WINDOW radii on each side, and the
# limb is compared with it up to JOINT_REACH radii away (a foot widens over 2-4 ankle
# radii). The centre line's turn is measured over BEND_REACH radii on each side.
NARROWING_WINDOW = 1.0
JOINT_REACH = 4.0
BEND_REACH = 2.5
# The centre line's corners are those of its simplification to within CORNER_TOLERANCE
# radii; the turn at one is measured up to its neighbours, at least MIN_BEND_REACH radii.
CORNER_TOLERANCE = 0.25
# ... or SHORT_CORNER_SHARE of the node's length, if that is less, where the node's border
# is a clean cross-section (_corner_tolerance).
SHORT_CORNER_SHARE = 0.05
# A bend's straight pieces are fitted to the centre line from KINK_CLEARANCE radii away
# from its corner (where the rings round it off).
KINK_CLEARANCE = 1.0
MIN_BEND_REACH = 1.0
# Where a part meets its parent its rings may be no cross-sections of it: the level-1 cut
# lies on the fillet where the limb flares into the body, aslant where the limb leaves it
# aslant (measured on the articulated creatures: rings up to 60% wider than the limb's,
# their centres up to a radius off its axis, for up to 2 radii). The centre line's
# corners are searched from the first ring within a radius of the border that is a clean
# cross-section (within CROSS_SECTION_EXCESS of the thinnest over the next
# CROSS_SECTION_RADII: a short upper arm's elbow 1.5-2 radii from the border is a corner
# then), else from a radius from the border. (From the border or a radius in, nothing
# between: creature 7's border ring was 14% wider, its ring 0.4 radii in 9%, and its elbow
# 2 radii out had no room for a corner.) (From the first ring within 10% of the thinnest
# ahead, wherever it is: a tapering Fourleg leg started 9.7 radii in and lost its bends, leaves 0.2263
# against 0.2207 on PSB 382.) Alike, the rings within a radius of the border are no
# wider side of a narrowing (between the fillet and the bulge on the outside of a bend,
# rings 15-25% thinner than both made false wrists on creatures 13, 14 and 23).
CROSS_SECTION_EXCESS = 0.1
CROSS_SECTION_RADII = 2.0
# A bend is a joint when it is local: over half the reach the centre line turns at least
# this share of its turn over the whole reach. On a kink between straight pieces of 3-4
# radii the iso-distance rings spread the turn over a radius or two: 0.45-0.65 measured on
# the articulated creatures (with the fixed reach and 0.7, 59 of the 94 joints of those
# without hands were found; with the corners and 0.4, 77); a perfectly
# steady curl gives 0.5, so it is the corners' BEND_DEGREES that keeps a tentacle whole
# (the PSB Octopus leaves 0.051, level 1 0.050).
BEND_LOCALITY = 0.4
# Where the chords turn less than BEND_DEGREES (the rings round an elbow off over a radius,
# so the generator's 30 degrees read 22-25), the angle between the straight pieces fitted a
# radius clear of the corner (as _kink fits them) counts, if each piece is straight: its
# halves' chords turn by under STRAIGHT_DEGREES. A kink is a turn within a radius of the
# corner; a curling tentacle turns all along (the PSB Octopus': 25-35 degrees between
# pieces every 3-5 radii), so its pieces bend too. Measured: 3 -> articulated leaf count
# right on 13 of 30 (12 without; creature 1 right), PSB leaves as before but Ant 84 0.0206
# against 0.0194; 4 -> Octopus 121 and 122 cut once more each (Octopus leaves 0.062 against
# 0.059); 7 -> 13 of 30 too, more joints found (84 of 94 against 81) but Octopus cut more.
STRAIGHT_DEGREES = 3.0
# ... or where the corner holds KINK_SHARE of the whole centre line's turning (the angle
# between its directions TANGENT_RADII before and after each ring, summed from the first
# cross-section to a radius from the tip) within KINK_CLEARANCE radii of it: a limb turns
# at its one to three joints, a tentacle all along.
KINK_SHARE = 0.25
TANGENT_RADII = 0.5
# A tube at least this many radii long from its border to its first narrowing is cut
# halfway first (straight elbows and knees).
LENGTH_RADII = 8.0
# Both pieces of a split limb are at least this many ring radii long (a hand beyond its
# wrist is ~3, a finger's last phalanx ~2; a shorter piece is the limb's rounded tip).
MIN_SEGMENT_RADII = 1.5
# ... but what level 1 left of a head's neck in its part may be shorter: a level-1 part
# may be cut where it widens past a neck at least SHORT_NECK_RADII of its radius there
# long (a neck shorter than it is thick is a collar). Measured (a probe of the widenings
# this allows): articulated creature 12's head 1.28 radii past the border, 0's arm 1.45;
# on PSB the pieces it would cut are 0.91-0.998 radii long (Ant 82-84's waist before the
# abdomen, Bust 301's shoulders, Vase 364's foot), which the human segmentations do not
# cut (PSB leaves 0.1394 with them against 0.1389).
SHORT_NECK_RADII = 1.0
# ... and on a hand's arm (a level-1 part group_hands made of an arm and its fingers) a
# bend may leave a bone of SHORT_NECK_RADII before it too: that part's border is where
# the rings rise into the shoulder (`_arm`), on the upper arm, no fillet, and a bone as
# long as it is thick is a bone. Its centre line's corners are sought up to the first ring
# its fingers leave (`_hand_bin`; beyond, the rings over the palm and the fingers' stubs
# swing to the longest finger), with the finer tolerance of a short limb on that length
# (SHORT_CORNER_SHARE). Measured (session 10): creature 24's first arm (upper arm 1.2
# radii from the generator's shoulder, 0.9 of them in its part; forearm 0.7) had its one
# corner at the palm, 2.3 radii out (0.77 radius off the chord), and was cut through the
# palm; up to its fingers (2.7 radii) its elbow is a corner 1.005 radii out, 0.145 radius
# off the chord (tolerance 0.136), turning 26.4 degrees: cut there (joint error 0.30 ->
# 0.027 of the limb's length). No PSB model has a grouped hand.
# Profile bins are at least BIN_RADII of the part's mean radius wide, and the perimeter is
# smoothed over SMOOTHING_RADII (a Gaussian's sigma): what is left of a 10k-face limb's
# noise is 2-5%, of a regular tube's rows under 1%.
BIN_RADII = 0.2
SMOOTHING_RADII = 0.4
MAX_BINS = 240
# Rings of several loops (fingers beyond a palm, both sides of a handle) are no joints:
# the largest piece on each side of the ring must hold this share of that side's area.
SINGLE_LOOP_SHARE = 0.9
# A node of fewer faces is not refined: its rings are a handful of faces, too coarse to
# show a joint or a part of its own (the PSB limbs have 600-4,000 faces).
MIN_NODE_FACES = 100
# A limb thinner than MIN_JOINT_SCALE of the mesh's size (the radius of a sphere of its
# area; its median ring radius) is not split along its length: no joint is salient at
# that scale (it may still have sub-parts). Measured radii of the limbs split: PSB Ant
# legs 0.068-0.089, Octopus tentacles 0.01-0.07, Fourleg lower legs 0.05-0.08, Human
# arms 0.08-0.10 and legs 0.15-0.18, the articulated creatures' limbs 0.13-0.36. With it
# the PSB leaves score 0.164 against 0.166 (Ant 0.076 against 0.078, Glasses 0.103
# against 0.154, Octopus 0.059 against 0.054: its tentacles' tips become sub-parts).
MIN_JOINT_SCALE = 0.08
# ... unless it is a stubby limb, down to SHORT_LIMB_SCALE of the mesh's size and at most
# SHORT_LIMB_RADII of its radii long (from its border to its tip): a thin limb that long is
# a whip (an insect's leg 16-21 radii, a tentacle 21-30, a horse's lower leg 15-18 on the
# PSB), bending or narrowing along its length where nobody cuts it; a short one bends at
# an elbow (the articulated creatures' small limbs: 0.079-0.080 of the mesh's size, 6-11
# radii long). Measured on the 76 PSB models: no limb between the two scales at most 12
# radii long has a joint candidate (the nearest: Armadillo 283's 0.075 and 12.3 radii).
SHORT_LIMB_SCALE = 0.075
SHORT_LIMB_RADII = 12.0
# A node's refinement runs the pipeline on its faces: about as much work as this many
# Dijkstras over them (Hand1's level-1 parts, 52k faces: 0.41 s, a search 0.02 s), so
# its nodes are refined side by side from about 10k faces (cores.MIN_NODES / this).
PIPELINE_SEARCHES = 20
# Salient sub-parts: at least this share of the node's area ...
MIN_SUBPART_SHARE = 0.02
# ... and of the whole mesh's: a piece under a thousandth of the figure's surface is a
# speck, no limb, finger or segment (the generator's smallest true leaf is about 0.005 of
# its creature). Measured (every sub-part found): on the 30 articulated creatures two
# under it, a sliver of 12 faces (0.00024) between creature 18's palm and a finger level
# 1 found and a 52-face piece of creature 15 (0.00096), the next 0.0024; on the 76 PSB
# models one, 27 faces of Fish 221 (0.00054), the next 0.0035.
MIN_SUBPART_MESH_SHARE = 0.001
# ... and a neck under this share of the node's widest ring: the tip of a plain tube is
# cut off by a whole cross-section (0.8-1), a finger of a palm by a part of it (0.2-0.4).
# (Against the median ring instead, the PSB leaves lose 0.002: Glasses' and Teddy's
# wide-based sub-parts go.)
SUBPART_NECK_RATIO = 0.6
# The body (at depth >= 2) is split only where it is a chain of tubes (an ant's head and
# thorax when level 1 made the abdomen a part): the length L of its longest geodesic path
# must be long for its area A, L^2 / A >= BODY_TUBE_RATIO (a sphere: 0.79; a cylinder of
# radius R: L / (2 pi R)), and a ring of equal geodesic distance from one end of that
# path must be narrower than the body on both sides by BODY_NARROWING (the limbs' joint
# finder and threshold). Measured L^2 / A: PSB Ant 82-84 2.18-2.35, Teddy 161 1.11,
# Human 1 1.47, Hand 181 1.45, the quad cube with four limbs of the Blender tests 1.13
# (with a ratio in ring radii instead, 4 of them, its 180-face body read 6-8 radii long
# and was split). On the PSB development models only Ant 82-84 are split (head from
# thorax; leaves 0.016, 0.079, 0.020 against 0.077, 0.120, 0.057); the PSB hands' palm
# and wrist have no ring even 10% narrower than both sides.
BODY_TUBE_RATIO = 1.8
BODY_NARROWING = 0.15
# A piece beyond a waist is a node only with this share of the body's area (the ants'
# head and thorax: 30-45%; a thin band of a body, traced from one point along itself,
# narrows and bends every few faces: slivers).
BODY_MIN_SHARE = 0.1
# Bends (the centre line's corners) are no body joints: with them a cup's and a table's body
# split and a hand's palm bends at the thumb (PSB development subset of 34: leaves 0.171
# against 0.154; Cup 0.420, Table 0.398, Hand 0.170 against 0.127, 0.128, 0.142).
BODY_KINDS = ("narrowing",)
# The body's pieces hang below it at level 2, not 1: level 1 is what `labels` holds (the
# paper's parts, depth 1 unchanged), and a piece of the body refines the body as a
# segment refines a limb. A waist's pieces are not refined further; a stub limb's node
# (stub_limbs, below) is, as a limb.
BODY_PIECE_LEVEL = 2
# A stub limb (depth >= 2): a maximum of level 1's protrusion field in the body that gave
# no level-1 part (level 1 labels along c1, the first principal component, whose maxima
# must persist PERSISTENCE of its range: the articulated creatures 2 and 10's stubs of two
# segments, 1.5-1.7% of the mesh, persist 0.09 and 0.04 there) is a body sub-part when its
# maximum persists STUB_PERSISTENCE of the protrusion's range (the stubs: 0.094 and
# 0.041), its region (down to where it meets a higher one; cut back to its neck where its
# border is long for its area, as level 1's) touches no level-1 part and sticks out of
# its rim's ring by at least STUB_LENGTH_RADII of the ring's radius (the stubs 3.3 and
# 1.9; a bump or a wide hump is
# lower: on the 76 PSB models every such region that is no hollow reaches 1.37 at most,
# Airplane 61's, then Octopus 123's mantle 1.30), faces outwards (the pipeline's hollow
# test: a cup's inside reaches 1.2-2.2) and is no larger than the largest level-1 part (a
# limb level 1 missed is no larger than those it found: the stubs, PSB Armadillo 281's
# tail and an ear, 284's, Fish 221's fin, Vase 361's knob, Bird 244's head 0.04-0.12 of
# it; Vase 363's bowl, the body's round end, 2.0).
STUB_PERSISTENCE = 0.02
STUB_LENGTH_RADII = 1.5
# Such a region ends where its protrusion meets the body's, aslant (on the creatures
# across the stub's elbow, a third to two thirds of its first segment left in the body);
# the stub reaches on down, as far as the rings of equal geodesic distance from its tip
# stay under STUB_BASE_WIDENING over the limb's median ring (the creatures' stubs end
# where they have widened by 1.1-1.3, rings from the tip tilted at the elbow).
STUB_BASE_WIDENING = 0.25
# A stub limb is short (the creatures' two: 3.0 and 3.9 of their radii past the body) and
# its first segment mostly in the body's fillet, its seam aslant across its rings: the ring
# centres average the elbow's turn away (10's stub: 0.03 radius off its chord, 14 degrees
# between the tip's rings' pieces, against a true 49). Its segments' surfaces say it: a
# tube's normals are square to its axis, so the axis of a piece of tube is the direction
# its faces' normals least point along (the eigenvector of the least eigenvalue of their
# area-weighted n n^T; on the creatures' true segments within 4-8 degrees of the
# generator's axes, 1.5 radii long or more). A stub node no longer than STUB_BEND_RADII
# of its radii, with no joint along its rings, is bent at its elbow when the pieces on
# each side of the ring halfway from its tip are tubes (the least eigenvalue under
# TUBE_NORMAL_SPREAD of the middle one: a ball's 1, a cylinder's 0; 10's pieces 0.24 and
# 0.31) whose axes turn by BEND_DEGREES (10's 36). It is cut where the axes meet, across
# their bisector (as at a kink, _kink).
STUB_BEND_RADII = 5.0
TUBE_NORMAL_SPREAD = 0.5
# Protrusion inside a node with fewer base patches than level 1 (a sub-part only has to
# stand out from its node; 32 keeps mu within 1-3%).
TREE_BASE_PATCHES = 32
# Hands (at depth >= 2): level-1 parts are the fingers of one hand when at least
# HAND_MIN_FINGERS of them (a hand's 3-5, of which level 1 finds as few as two on some
# creatures; two ears on a head on a neck would be grouped alike: head and neck one part,
# the ears below; 3 against 2: creatures' leaf RI 0.060 against 0.042, PSB the same) have the rings
# where they leave the body within FINGER_SPACING ring radii of the next one (fingers of a
# palm: 2.5-8 on the generator's, whose palms are up to twice as wide as the fingers
# need; limbs of a body: 3.3 at the closest the generator makes, mostly 5-20), whose radii
# are within FINGER_RADII_RATIO of each other, and which point within FINGER_SPREAD
# degrees of their mean direction ... (10, not 8: where level 1 left a middle finger in
# the palm, its neighbours are two spacings apart, 8.1 radii on creature 12; limbs closer
# than that are told from fingers by the arm below them, not by their spacing.
# Measured with ARM_MIN_RADII 2: articulated leaf count right on 15 of 30 against 14, PSB
# leaves unchanged, nothing grouped there.)
HAND_MIN_FINGERS = 2
FINGER_SPACING = 10.0
FINGER_SPREAD = 60.0
FINGER_RADII_RATIO = 2.0
# ... and the body around them is an arm: the rings of equal geodesic distance from the
# fingers' roots stay a tube (past the palm, at least ARM_MIN_RADII of its thinnest radius
# long) until they widen by ARM_WIDENING into the body's (a shoulder: 2-6 times an arm's
# perimeter; an elbow's or a palm's bulge after a wrist: under 1.6). The arm is cut where
# its rings start to rise into the shoulder: back from that widening, the last ring that
# is within ARM_WIDENING_START of the thinnest over the ARM_RISE_RADII before it or grows
# by at most ARM_RISE_SLOPE of radius per length along the arm. (The width alone cut
# upper arms that are cones, thickening towards the shoulder at 0.13-0.2 from the elbow
# on, in their middle: creature 3's 5 bins into 23, 15's two; the shoulder's fillet
# rises at 0.2-0.3 at the true joint and steeper beyond. The slope alone cuts the other
# arms 2-5 bins earlier, 12 and 6 a leaf each.) And the arm is at most ARM_MAX_SHARE of
# the body's area. The arm is measured from past the palm's
# first rings to where the rise into the shoulder starts, so it reads short: a stubby
# two-bone arm (creature 24's: upper arm and forearm 1.6 radii each) reads 2.5 radii, a
# forearm alone is 3-4. (3 before: the hands of 12 and 24 were not grouped, their arms
# stayed in the body; with 2, 24 gets every leaf, leaf RI 0.011 against 0.104, and 12
# 11 of 16; PSB leaves unchanged at depth 2 and 4.)
ARM_WIDENING = 1.0
ARM_WIDENING_START = 0.2
ARM_RISE_SLOPE = 0.2
ARM_MIN_RADII = 2.0
ARM_MAX_SHARE = 0.4
ARM_RISE_RADII = 2.0
# The arm's profile is binned at ARM_BIN_RADII of a finger's radius and smoothed over
# ARM_SMOOTHING_RADII of it, out to ARM_MAX_BINS bins.
ARM_BIN_RADII = 0.25
ARM_SMOOTHING_RADII = 1.0
ARM_MAX_BINS = 600
# A hand's palm (after the tree is grown, below the node that a hand's fingers leave): the
# rings of equal geodesic distance from the fingers' roots are at least PALM_WIDENING wider
# than the arm's thinnest ring before they reach the node's border (the generator's
# palms: 1.3-1.7 times the wrist), and narrow into the arm; the palm is cut where they
# have come down to PALM_CUT of the way from the arm's ring to the widest ring at the
# roots (the generator's true wrists: 0.27-0.4 of the way, the rings narrow smoothly
# through them), if the arm beyond is at least PALM_MIN_ARM_RADII of its radius long (else
# the node is the palm already). No PSB model has such a node (PSB leaves unchanged).
PALM_WIDENING = 0.25
PALM_CUT = 0.35
PALM_MIN_ARM_RADII = 1.0
# A finger level 1 left in the palm: a piece of the palm beyond the found fingers' roots
# (seen from the wrist) by MISSED_FINGER_BEYOND finger radii that reaches
# MISSED_FINGER_LENGTH radii beyond them, at least MISSED_FINGER_SHARE of the smallest
# found finger's area; it is cut where the found fingers' roots are (their median).
MISSED_FINGER_BEYOND = 1.0
MISSED_FINGER_LENGTH = 2.0
MISSED_FINGER_SHARE = 0.3
# Digits: at least DIGIT_COUNT level-1 parts that pass the hands' tests (spacing, radii,
# direction) but have no arm below them (a hand's five fingers on a PSB hand, whose palm
# and wrist are the body) are a hand's fingers, and a finger bends at its knuckles without
# being cut there (the bend rule is off inside a digit): of the PSB Hand's 49 human
# segmentations 41 have the fingers whole, 3 cut them at every knuckle. Four alike parts
# are a body's limbs as often (the PSB Humans' arms and legs, the Armadillos', a chair's
# legs pass the hands' tests as four), never five (an ant's six legs and an octopus'
# tentacles pass as digits, thinner than MIN_JOINT_SCALE: they are not cut anyway). A
# grouped hand's fingers (kind finger) are not cut at a bend either (session 10: before
# `_palm` cut the palms off, a bend where a finger's part reached into the palm was the
# palm's edge, and as digits creature 24 lost two of its 15 leaves; since, it cut 24's
# two fingers, whole capsules, 22-25% along, one leaf too many each).
DIGIT_COUNT = 5
# A digit under DIGIT_SHORT of its hand's median digit area was cut short by level 1 (its
# base left in the palm: PSB 183's thumb, 0.43 of the median, 35% of its human segment);
# it is grown back to where its rings widen into the palm, as an arm is cut from the
# body (_arm: cut where the rise starts). The other PSB hands' shortest digits (their
# thumbs or little fingers) are 0.6-0.72 of their median.
DIGIT_SHORT = 0.5
# A piece of the body beyond a waist that carries level-1 parts at its far end is an arm
# whose hand level 1 did not group (creature 18: only its outer fingers found, four
# spacings apart): at least HAND_MIN_FINGERS parts touch it, each meets the body only on
# the piece (ARM_CARRIED_SHARE of its rim) beyond half its length from the waist. The
# piece and the parts become one level-1 part, the parts its fingers (found 28 of 18's 28
# joints, 21 before; leaves 35 of 34, 29 before). The PSB pieces carry none so: an ant's
# thorax carries legs from 0.2-0.3 of its length (82, 83), 84's head an antenna at its
# waist, a bearing's shaft one pin (341, 342): PSB unchanged.
ARM_CARRIED_SHARE = 0.9


@dataclass
class Joint:
    """The ring where a node meets its parent, in input coordinates; normal points into the
    node. ``joint["centre"]`` works as well as ``joint.centre``."""

    node: int
    parent: int
    centre: np.ndarray
    normal: np.ndarray
    radius: float
    # How the node was found: "part" (level 1), "sub-part", "narrowing", "widening",
    # "bend", "length", "finger", "palm" or "waist" (a piece of the body).
    kind: str = "part"

    def __getitem__(self, key):
        return getattr(self, key)

    def as_dict(self):
        return dict(node=self.node, parent=self.parent, centre=self.centre.tolist(),
                    normal=self.normal.tolist(), radius=self.radius, kind=self.kind)


@dataclass
class PartTree:
    leaves: np.ndarray  # (m,) finest node of each face
    parent: np.ndarray  # (n_nodes,) -1 for the body
    level: np.ndarray  # (n_nodes,)
    joints: list  # Joint per node 1..n_nodes-1
    labels: np.ndarray = None  # (m,) level 1 (group_hands may have joined fingers to arms)


class _Surface:
    """What the refinement needs of the mesh, in input coordinates. tick() is a sign of
    life between the long steps over all faces or edges (it may raise to cancel);
    cores (a cores.Cores) runs the long Dijkstras in a worker while the caller reports."""

    def __init__(self, face_a, face_b, edge_mid, edge_length, centroid, area, tick=None,
                 cores=None):
        self.face_a, self.face_b = face_a, face_b
        self.edge_mid, self.edge_length = edge_mid, edge_length
        self.centroid, self.area = centroid, area
        self.scale = float(np.sqrt(area.sum() / (4 * np.pi)))  # a sphere's radius as big
        self.tick = tick or no_tick
        self.cores = cores

    def gather(self, values, idx):
        """values[idx] (in slices, with a tick between and after)."""
        out = by_slices(self.tick, len(idx), lambda rows: values[idx[rows]])
        self.tick()
        return out

    def across(self, flags):
        """Per dual edge, flags[face_a] and flags[face_b] (in slices, with a tick between)."""
        fa, fb = self.face_a, self.face_b
        return (by_slices(self.tick, len(fa), lambda rows: flags[fa[rows]]),
                by_slices(self.tick, len(fb), lambda rows: flags[fb[rows]]))

    def contact(self, own, other):
        """Where the faces `own` touch the faces `other`: (the dual edges between them, the
        `own` face and the `other` face of each), in a fixed order."""
        own_a, own_b = self.across(own)
        other_a, other_b = self.across(other)
        ab, ba = np.flatnonzero(own_a & other_b), np.flatnonzero(own_b & other_a)
        del own_a, own_b, other_a, other_b
        self.tick()
        fa, fb = self.face_a, self.face_b
        return np.r_[ab, ba], np.r_[fa[ab], fb[ba]], np.r_[fb[ab], fa[ba]]

    def border(self, own, blind=None):
        """(m,) the faces of `own` on a dual edge that leaves it, not to a `blind` face."""
        own_a, own_b = self.across(own)
        crossing = own_a != own_b
        del own_a, own_b
        if blind is not None:
            blind_a, blind_b = self.across(blind)
            crossing &= ~blind_a & ~blind_b
            del blind_a, blind_b
        self.tick()
        border = np.zeros(len(own), bool)
        border[self.face_a[crossing]] = True
        border[self.face_b[crossing]] = True
        return border & own

    def restrict(self, idx):
        """matrix[idx][:, idx] for sorted idx (the same arrays), in linear passes over the
        entries with a tick between them: the entries between two faces of idx, in order,
        their columns renumbered."""
        matrix, tick = self.matrix, self.tick
        tick()
        inside = np.zeros(matrix.shape[0], bool)
        inside[idx] = True
        new = np.full(matrix.shape[0], -1, matrix.indices.dtype)
        new[idx] = np.arange(len(idx), dtype=new.dtype)
        keep = entries_within(matrix, inside, tick)
        kept = np.zeros(len(keep) + 1, matrix.indptr.dtype)
        np.cumsum(keep, out=kept[1:])
        tick()
        per_row = kept[matrix.indptr[1:]] - kept[matrix.indptr[:-1]]
        indptr = np.zeros(len(idx) + 1, matrix.indptr.dtype)
        np.cumsum(per_row[idx], out=indptr[1:])
        del per_row, kept
        tick()
        at = flatnonzero(tick, keep)
        del keep
        tick()
        data = by_slices(tick, len(at), lambda rows: matrix.data[at[rows]])
        indices = by_slices(tick, len(at), lambda rows: new[matrix.indices[at[rows]]])
        del at
        tick()
        return sp.csr_matrix((data, indices, indptr), shape=(len(idx), len(idx)))

    def dijkstra(self, graph, **options):
        """csgraph.dijkstra(graph, **options), in a worker when cores are given (it holds
        the GIL: the caller reports meanwhile)."""
        if self.cores is None:
            return csgraph.dijkstra(graph, **options)
        return self.cores.start(csgraph.dijkstra, graph, size=graph.shape[0], **options).result()

    @functools.cached_property
    def step(self):
        """Centroid-to-centroid lengths of the dual edges (only a refinement needs them:
        at depth 1 they are never made)."""
        c, fa, fb = self.centroid, self.face_a, self.face_b
        step = by_slices(self.tick, len(fa),
                         lambda rows: np.linalg.norm(c[fa[rows]] - c[fb[rows]], axis=1))
        return np.maximum(step, 1e-12 * max(float(step.max(initial=0.0)), 1e-300))

    @functools.cached_property
    def matrix(self):
        m = len(self.area)
        fa, fb, step = self.face_a, self.face_b, self.step
        self.tick()
        return quietly(self.tick, lambda: sp.csr_matrix(
            (np.r_[step, step], (np.r_[fa, fb], np.r_[fb, fa])), shape=(m, m)))


def build_tree(labels, face_a, face_b, edge_mid, edge_length, centroid, area, depth,
               salient_parts, fingers=(), digits=(), pieces=None, tick=None, cores=None,
               stubs=()):
    """The tree below the level-1 `labels` (0 = body), down to level `depth`.

    face_a/face_b: dual edges; edge_mid/edge_length: their shared mesh edge's midpoint and
    length; centroid/area: per face, input coordinates. salient_parts(idx) returns the
    labels 0..k of the pipeline run on the faces idx (one connected piece) as a body.
    fingers: face masks of nodes already known below a level-1 part (group_hands): each
    hangs below the node of its part's chain it touches most (as deep as `depth` allows)
    and is refined after that chain. digits: face masks of level-1 parts that are a
    hand's fingers (group_hands): they are not cut at their bends (knuckles). pieces:
    the body's pieces beyond its waists if known (group_hands). stubs: face masks of
    limbs level 1 left in the body (stub_limbs): nodes below the body, refined as limbs
    are. tick() is
    called between the long steps (it may raise to cancel); `cores` (a cores.Cores) runs
    the long Dijkstras in a worker.
    """
    tick = tick or no_tick
    surface = _Surface(face_a, face_b, edge_mid, edge_length, centroid, area, tick, cores)
    leaves = np.asarray(labels, np.int64).copy()
    k = int(leaves.max()) if len(leaves) else 0
    parent = [-1] + [0] * k
    level = [0] + [1] * k
    kinds = ["body"] + ["part"] * k
    premade = []
    not_border = np.zeros(len(leaves), bool)  # the fingers' roots are no node's border
    digit_parts = {int(leaves[mask][0]) for mask in digits if mask.any()}
    hand_parts = {int(leaves[mask][0]) for mask in fingers if mask.any()}
    for mask in fingers:
        premade.append(len(parent))
        parent.append(int(leaves[mask][0]))
        level.append(2)
        kinds.append("finger")
        leaves[mask] = premade[-1]
        not_border |= mask
    stub_nodes = []
    for mask in stubs:
        tick()
        mask = mask | _stub_base(surface, leaves, mask)
        stub_nodes.append(len(parent))
        parent.append(0)
        level.append(BODY_PIECE_LEVEL)
        kinds.append("sub-part")
        leaves[mask & (leaves == 0)] = stub_nodes[-1]

    def blind_and_bends(node):
        top = node
        while top not in premade and level[top] > 1:
            top = parent[top]
        # Inside a finger its own faces make borders again.
        blind = not_border & ~subtree_mask(leaves, parent, top) if top in premade \
            else not_border
        if level[node] == 1:
            # A level-1 part meets its parent, the body, where it leaves it; where it
            # touches another part (three fingers level 1 made one part beside the
            # arm they sit on, an ant's leg on its thorax-and-head part) is no border:
            # a profile from both makes no rings of the limb. Measured: articulated
            # creature 18 29 leaves of 34 against 24 (its arm was not split at all),
            # PSB leaves 0.1450 against 0.1480 at depth 2 (Ant 81 0.017 against 0.052:
            # its head cut where the neck widens; Bust 304 0.119 against 0.191,
            # Bearing 344 0.024 against 0.118, Vase 362 0.123 against 0.143;
            # Armadillo 284 +0.0005).
            blind = blind | ((leaves != 0) & (leaves != node))
        return blind, top not in digit_parts and top not in premade, level[node] == 1, \
            level[node] == 1 and node in hand_parts, node in stub_nodes

    def grow(queue):
        # Generation by generation, as a queue would take them: a node's refinement reads
        # only which faces are its own and which are blind, and its siblings' children
        # leave both as they were, so a generation's nodes may be refined side by side.
        while queue:
            batch = [node for node in queue if level[node] < depth]
            queue = []
            tick()
            found = _refine_each(surface, leaves, batch, salient_parts,
                                 [blind_and_bends(node) for node in batch])
            tick()
            for node, children in zip(batch, found):
                for mask, kind in children:
                    child = len(parent)
                    leaves[mask] = child
                    kinds.append(kind)
                    parent.append(node)
                    level.append(level[node] + 1)
                    queue.append(child)

    grow(list(range(1, k + 1)) + stub_nodes)
    for finger in premade:
        tick()
        _hang_finger(surface, leaves, parent, level, finger, depth, not_border)
    grow([f for f in premade if level[f] < depth])
    if depth >= 2:
        _split_palms(surface, leaves, parent, level, kinds, depth)
        tick()
        for mask in _split_body(surface, leaves, labels) if pieces is None else pieces:
            tick()
            leaves[mask & (leaves == 0)] = len(parent)
            kinds.append("waist")
            parent.append(0)
            level.append(BODY_PIECE_LEVEL)
    # Parents before their children, level by level (already so without fingers).
    order = np.argsort(np.array(level), kind="stable")
    new_id = np.empty(len(order), np.int64)
    new_id[order] = np.arange(len(order))
    parent = np.array([-1 if parent[o] < 0 else new_id[parent[o]] for o in order], np.int64)
    level = np.array(level, np.int64)[order]
    kinds = [kinds[o] for o in order]
    tick()
    leaves = new_id[leaves]
    joints = []
    for n in range(1, len(parent)):
        tick()
        joints.append(_joint(surface, leaves, parent, n, kinds[n]))
    return PartTree(leaves, parent, level, joints, np.asarray(labels, np.int64))


def stub_limbs(labels, protrusion, face_a, face_b, edge_mid, edge_length, centroid, area,
               max_border_ratio=np.inf, tick=None):
    """Face masks of the limbs level 1 left in the body whose protrusion maximum sticks
    out of it (STUB_PERSISTENCE, STUB_LENGTH_RADII; the caller drops hollows), possibly
    none: each becomes a node below the body. A region whose border is long for its area
    (over max_border_ratio, the pipeline's test) is cut back to its neck, as level 1's."""
    tick = tick or no_tick
    tree = labelling.merge_tree(face_a, face_b, protrusion, tick)
    kept = labelling.kept_maxima(tree, protrusion, STUB_PERSISTENCE)
    in_body = labels[tree.basin_peak[kept]] == 0
    if not in_body.any() or labels.max() == 0:
        return []
    largest = float(np.bincount(labels, area)[1:].max())
    tick()
    regions = labelling.merge_level_neighbourhoods(tree, protrusion, kept, tick=tick)
    tick()
    body = labels == 0
    stubs = []
    for region, inside in zip(regions, in_body.tolist()):
        if not inside:
            continue
        ratio = labelling.border_ratio(region, face_a, face_b, edge_length, area)
        if ratio > max_border_ratio:
            region = labelling.neck_cut(region, protrusion, face_a, face_b, edge_length, area,
                                        tick)
        tick()
        rim = region[face_a] != region[face_b]
        if not rim.any() or not (body[face_a[rim]] & body[face_b[rim]]).all():
            continue  # it is (or touches) a level-1 part
        if area[region].sum() > largest:
            continue  # a limb level 1 missed is no larger than those it found
        w = edge_length[rim]
        a = area[region]
        if not (np.isfinite(w.sum()) and w.sum() > 0 and a.sum() > 0):
            continue  # a degenerate mesh
        ring = w @ edge_mid[rim] / w.sum()
        radius = w.sum() / (2 * np.pi)
        outward = a @ centroid[region] / a.sum() - ring
        norm = np.linalg.norm(outward)
        if not norm > 0:
            continue
        height = float(((centroid[region] - ring) @ (outward / norm)).max())
        if height >= STUB_LENGTH_RADII * radius:
            stubs.append(region)
    return stubs


def _stub_base(surface, leaves, stub):
    """(m,) the body's faces below a stub limb's region (stub_limbs' region ends where its
    protrusion meets the body's, aslant: on the articulated creatures across the limb's
    elbow): the rings of equal geodesic distance from its tip (the face farthest from
    its rim) go round the limb down past the rim until they widen into the body, by
    STUB_BASE_WIDENING over the limb's median ring; cut before that ring across their
    centre line, as a hand's arm is (_before_ring)."""
    none = np.zeros(len(leaves), bool)
    s_idx = np.flatnonzero(stub)
    rim = surface.border(stub)
    if not rim.any() or rim[s_idx].all():
        return none
    s_sub = surface.restrict(s_idx)
    from_rim = surface.dijkstra(s_sub, indices=np.flatnonzero(rim[s_idx]), min_only=True)
    tip = int(np.argmax(np.where(np.isfinite(from_rim), from_rim, -1.0)))
    across = surface.dijkstra(s_sub, indices=tip)
    surface.tick()
    idx = np.flatnonzero(leaves == 0)
    own = stub[idx]
    area = surface.area[idx]
    reach = float(across[np.isfinite(across)].max())
    radius = float(area[own].sum()) / (2 * np.pi * max(reach, 1e-300))
    if not (np.isfinite(radius) and radius > 0):
        return none  # a degenerate mesh
    width = ARM_BIN_RADII * radius
    d, near, perimeter, line = _rings_from(surface, surface.restrict(idx), idx,
                                           np.searchsorted(idx, s_idx[tip:tip + 1]), width)
    first = int(np.ceil(radius / width))  # past the tip's cap
    at_rim = d[own & rim[idx]]
    at_rim = at_rim[np.isfinite(at_rim)]
    if not len(at_rim):
        return none  # a degenerate mesh: the rim out of reach
    start = int(at_rim.min() / width)  # where the rim starts
    limb = float(np.median(perimeter[first:max(first + 1, start)]))
    wide = np.flatnonzero(perimeter[start:] >= (1.0 + STUB_BASE_WIDENING) * limb)
    if not len(wide):
        return none
    base = _before_ring(surface, d, near, surface.gather(surface.centroid, idx), line,
                        max(0, start + int(wide[0]) - 1), width, radius)
    if base is not None:
        none[idx[base & ~own]] = True
    return none


def _split_body(surface, leaves, labels):
    """Face masks of the pieces of the body beyond its waists (possibly none): the body
    keeps its largest piece."""
    own = leaves == 0
    idx = np.flatnonzero(own)
    if len(idx) < MIN_NODE_FACES:
        return []
    sub = surface.restrict(idx)
    surface.tick()
    comp = quietly(surface.tick, csgraph.connected_components, sub, directed=False)[1]
    main = comp == np.argmax(np.bincount(comp))
    surface.tick()
    # A body that meets one level-1 part (a bearing's shaft beyond its pin) is profiled
    # from there, as a limb is from its parent, and needs no tube test (a stem is no blob
    # whose rings from a far end narrow anywhere).
    stem = _one_part_border(surface, labels, own)
    if stem is not None:
        border = stem[idx]
    else:
        # One end of the body's longest geodesic path (two sweeps).
        seed = int(np.flatnonzero(main)[0])
        d = surface.dijkstra(sub, indices=seed)
        d[~np.isfinite(d)] = -1
        end = int(np.argmax(d))
        border = np.zeros(len(idx), bool)
        border[end] = True
    surface.tick()
    profile = _profile(surface, sub, idx, border)
    if profile is None:
        return []
    length = len(profile.perimeter) * profile.width
    if stem is None and length ** 2 < BODY_TUBE_RATIO * float(surface.area[idx].sum()):
        return []
    found = [i for i, kind in joint_candidates(profile, narrowing=BODY_NARROWING)
             if kind in BODY_KINDS]
    if not found:
        return []
    c, r, w = profile.centre, profile.radius, profile.width
    n = len(c)
    piece = np.zeros(len(idx), np.int64)
    for i in found:
        a = max(1, int(round(BEND_REACH * r[i] / w)))
        direction = c[min(n - 1, i + a)] - c[max(0, i - a)]
        norm = np.linalg.norm(direction)
        if norm <= 0:
            continue
        level = (i + 0.5) * w
        band = np.abs(profile.distance - level) <= r[i]
        side = (surface.centroid[idx] - c[i]) @ (direction / norm) > 0
        piece += np.where(band, side, profile.distance > level)
        surface.tick()
    piece[~main] = -1
    area = surface.area[idx]
    pieces = []
    for k in range(1, int(piece.max()) + 1):
        inside = piece == k
        if not inside.any():
            continue
        part = _components(sub, inside, surface.tick)
        sizes = np.bincount(part[inside], area[inside])
        keep = inside & (part == int(np.argmax(sizes)))
        pieces.append(keep)
    pieces.append(piece == 0)
    pieces = [q for q in pieces if area[q].sum() >= BODY_MIN_SHARE * area.sum()]
    if len(pieces) < 2:
        return []
    return _all_but_largest(pieces, area, idx, len(leaves))  # the body keeps the largest


def _one_part_border(surface, labels, own):
    """The body's faces (over all faces) where it meets its level-1 part when it meets
    exactly one, else None: such a body is profiled from there like a limb."""
    labels = np.asarray(labels, np.int64)
    la, lb = surface.across(labels)
    # The labels across the body's border only (a sort of every body edge took 0.4 s at 1M).
    body_a, body_b = la == 0, lb == 0
    surface.tick()
    touching = np.unique(np.r_[lb[body_a & ~body_b], la[body_b & ~body_a]])
    if len(touching[touching > 0]) != 1:
        return None
    border = surface.border(own)
    return border if border.any() else None


def _all_but_largest(pieces, area, idx, n_faces):
    """Masks over all n_faces of the pieces (masks over idx) but the one of most area,
    largest first."""
    pieces = sorted(pieces, key=lambda q: -float(area[q].sum()))
    out = []
    for q in pieces[1:]:
        mask = np.zeros(n_faces, bool)
        mask[idx[q]] = True
        out.append(mask)
    return out


def _hang_finger(surface, leaves, parent, level, finger, depth, fingers):
    """Move `finger` below the node of its part's subtree that it shares the longest
    border with (a hand's palm), or that node's nearest ancestor shallow enough."""
    own = leaves == finger
    inside = in_subtree(np.array(parent), parent[finger])[leaves] & ~fingers
    edges, _, other = surface.contact(own, inside)
    across, weight = leaves[other], surface.edge_length[edges]
    if not len(across):
        return
    node = int(np.argmax(np.bincount(across, weight)))
    while level[node] + 1 > depth:
        node = parent[node]
    parent[finger] = node
    level[finger] = level[node] + 1


def group_hands(labels, face_a, face_b, edge_mid, edge_length, centroid, area, tick=None,
                cores=None):
    """Level-1 `labels` with each hand's fingers joined to the arm they sit on, the
    fingers' face masks (nodes below the arm, for build_tree's `fingers`), the face
    masks of the level-1 parts that are a hand's fingers with no arm found below them
    (DIGIT_COUNT of them: build_tree's `digits`) and the body's pieces beyond its waists
    (build_tree's `pieces`; None when not measured). A piece that carries level-1 parts
    at its far end is an arm too (_arms_beyond_waists), those parts its fingers.

    Level 1 makes every finger of a hand a part of its own and leaves the arm in the body
    (the arm does not stick out of the body as far as the fingers stick out of it). At
    depth >= 2 the fingers of one hand (see HAND_MIN_FINGERS) are grouped and the arm is
    cut from the body where its rings widen into the body's (ARM_WIDENING): the arm
    becomes the level-1 part, its joints and fingers the nodes below it. `labels`
    unchanged (and no masks) when nothing is a hand; numbers may have gaps afterwards.
    tick and cores as for build_tree.
    """
    labels = np.asarray(labels, np.int64)
    k = int(labels.max()) if len(labels) else 0
    if k < HAND_MIN_FINGERS:
        return labels, [], [], None
    surface = _Surface(face_a, face_b, edge_mid, edge_length, centroid, area, tick, cores)
    tree_parent = np.zeros(k + 1, np.int64)
    tree_parent[0] = -1
    rings = [_joint(surface, labels, tree_parent, n, "part") for n in range(1, k + 1)]
    surface.tick()
    centre = np.array([j.centre for j in rings])
    radius = np.array([j.radius for j in rings])
    # A finger's direction: from its root's centre to its own (the root ring's normal tips
    # over where level 1 cut it aslant).
    count = np.maximum(np.bincount(labels, surface.area, k + 1), 1e-300)
    inner = np.stack([np.bincount(labels, surface.area * centroid[:, j], k + 1) for j in range(3)],
                     1)[1:] / count[1:, None]
    normal = inner - centre
    normal /= np.maximum(np.linalg.norm(normal, axis=1), 1e-300)[:, None]
    gap = np.linalg.norm(centre[:, None] - centre[None], axis=2)
    small, large = np.minimum(radius[:, None], radius[None]), np.maximum(radius[:, None], radius[None])
    near = (gap <= FINGER_SPACING * small) & (large <= FINGER_RADII_RATIO * small) & (small > 0)
    np.fill_diagonal(near, False)
    _, hand = csgraph.connected_components(sp.csr_matrix(near), directed=False)
    out = labels.copy()
    body = labels == 0
    masks, digits = [], []
    for h in range(int(hand.max()) + 1):
        members = np.flatnonzero(hand == h)
        if len(members) < HAND_MIN_FINGERS:
            continue
        mean = normal[members].sum(0)
        if np.linalg.norm(mean) <= 0:
            continue
        mean /= np.linalg.norm(mean)
        members = members[normal[members] @ mean >= np.cos(np.radians(FINGER_SPREAD))]
        if len(members) < HAND_MIN_FINGERS:
            continue
        parts = members + 1
        surface.tick()
        arm = _arm(surface, labels, body, parts, centre[members], float(np.median(radius[members])))
        surface.tick()
        if arm is None:
            if len(parts) >= DIGIT_COUNT:
                digits += [labels == p for p in parts]
                for p, stump in _short_digits(surface, labels, body, parts, centre[members],
                                              radius[members]):
                    out[stump] = p
                    body &= ~stump
                    digits[-len(parts) + list(parts).index(p)] |= stump
            continue
        k += 1
        masks += [labels == p for p in parts]
        out[arm | np.isin(labels, parts)] = k
        body &= ~arm
    surface.tick()
    out, carried, pieces = _arms_beyond_waists(surface, out)
    # A digit an arm carries is a finger of that arm, no level-1 part.
    digits = [d for d in digits if not any((d & c).any() for c in carried)]
    return out, masks + carried, digits, pieces


def _arms_beyond_waists(surface, labels):
    """(labels, finger masks, body pieces): each piece of the body beyond a waist that is
    an arm (_carried) joined with the level-1 parts at its far end into one level-1 part,
    those parts' face masks (build_tree's `fingers`), and the masks of the other pieces
    (build_tree's `pieces`: the body's waists, measured once). Numbers may have gaps
    afterwards."""
    pieces = _split_body(surface, labels, labels)
    if not pieces or labels.max() < 1:
        return labels, [], pieces
    out, fingers, rest = labels.copy(), [], []
    body_area = float(surface.area[labels == 0].sum())
    k = int(labels.max())
    for piece in pieces:
        parts = _carried(surface, labels, piece)
        if not parts or surface.area[piece].sum() > ARM_MAX_SHARE * body_area:
            rest.append(piece)
            continue
        k += 1
        fingers += [labels == p for p in parts]
        out[piece | np.isin(labels, parts)] = k
    return out, fingers, rest


def _carried(surface, labels, piece):
    """The level-1 parts that a piece of the body beyond a waist carries at its far end
    when it is an arm whose hand was not grouped: at least HAND_MIN_FINGERS parts touch
    it, each meets the body only there (ARM_CARRIED_SHARE of its rim) with its root
    beyond half the piece's length from the waist. Else [] (an ant's thorax carries its
    legs along it, a bearing's shaft one pin)."""
    idx = np.flatnonzero(piece)
    if len(idx) < MIN_NODE_FACES:
        return []
    edges, own, other = surface.contact(piece, labels > 0)
    which = labels[other]
    if len(np.unique(which)) < HAND_MIN_FINGERS:
        return []
    sub = surface.restrict(idx)
    waist = surface.border(piece, labels > 0)[idx]
    if not waist.any():
        return []
    d = surface.dijkstra(sub, directed=True, indices=np.flatnonzero(waist), min_only=True)
    d = np.where(np.isfinite(d), d, 0.0)
    length = float(d.max())
    pos = np.full(len(labels), -1, np.int64)
    pos[idx] = np.arange(len(idx))
    ring = surface.edge_length[edges]
    parts = [int(p) for p in np.unique(which)]
    for p in parts:
        mine = which == p
        rim = float(surface.edge_length[surface.contact(labels == p, labels == 0)[0]].sum())
        if rim <= 0 or ring[mine].sum() < ARM_CARRIED_SHARE * rim \
                or np.average(d[pos[own[mine]]], weights=ring[mine]) < 0.5 * length:
            return []
    return parts


def _short_digits(surface, labels, body, parts, roots, radii):
    """(part, mask of the body's faces that are its base) of each digit of `parts` cut
    short by level 1 (under DIGIT_SHORT of the digits' median area: its base is in the
    palm): the base reaches from its root to where its rings widen into the palm, as a
    hand's arm does into the body (_arm)."""
    area = np.array([surface.area[labels == p].sum() for p in parts])
    out = []
    for j in np.flatnonzero(area < DIGIT_SHORT * np.median(area)):
        stump = _arm(surface, labels, body, parts[j:j + 1], roots[j:j + 1], float(radii[j]))
        if stump is not None:
            out.append((int(parts[j]), stump))
    return out


def _arm(surface, labels, body, parts, roots, finger_radius):
    """(m,) mask of the body's faces that are the arm below the fingers `parts` (whose
    roots' centres are `roots`), or None when the body there is no arm."""
    fingers = np.isin(labels, parts)
    fa, fb = surface.face_a, surface.face_b
    finger_a, finger_b = surface.across(fingers)
    body_a, body_b = surface.across(body)
    source = np.zeros(len(labels), bool)
    source[fb[finger_a & body_b]] = True
    source[fa[finger_b & body_a]] = True
    del finger_a, finger_b, body_a, body_b
    surface.tick()
    idx = np.flatnonzero(body)
    if not source.any() or finger_radius <= 0:
        return None
    pos = np.full(len(labels), -1, np.int64)
    pos[idx] = np.arange(len(idx))
    surface.tick()
    sub = surface.restrict(idx)
    width = ARM_BIN_RADII * finger_radius
    n_bins = ARM_MAX_BINS
    d, near, perimeter, line = _rings_from(surface, sub, idx, pos[source], width)
    x = surface.gather(surface.centroid, idx)
    # Past the palm's first rings (where those round each finger's root have merged).
    spread = float(np.linalg.norm(roots - roots.mean(0), axis=1).max())
    start = min(n_bins - 1, int(np.ceil(spread / width)))
    thinnest = np.minimum.accumulate(np.maximum(perimeter[start:], 1e-300))
    wide = perimeter[start:] >= (1.0 + ARM_WIDENING) * thinnest
    # Wide for an arm's radius on end (not the bulge of an elbow's outer side).
    run = max(1, int(round(thinnest[-1] / (2 * np.pi) / width)))
    hits = np.flatnonzero(np.convolve(wide, np.ones(run), "valid") >= run)
    if not len(hits):
        return None
    i = int(hits[0])
    # Where the rise into the body starts: a ring is in it when it is ARM_WIDENING_START
    # over the thinnest of the ARM_RISE_RADII before it and grows by more than
    # ARM_RISE_SLOPE per length along the arm; the cut is at the last ring that is not.
    span = max(1, int(round(ARM_RISE_RADII * thinnest[i] / (2 * np.pi) / width)))
    p = np.maximum(perimeter[start:start + i + 1], 1e-300)
    floor = np.array([p[max(0, j - span):j + 1].min() for j in range(i + 1)])
    slope = np.gradient(np.maximum(perimeter, 1e-300))[start:start + i + 1] / (2 * np.pi * width)
    low = np.flatnonzero((p <= (1.0 + ARM_WIDENING_START) * floor) | (slope <= ARM_RISE_SLOPE))
    c = start + int(low[-1])
    arm_radius = float(thinnest[c - start]) / (2 * np.pi)
    if (c + 0.5) * width - spread < ARM_MIN_RADII * arm_radius:
        return None
    arm = _before_ring(surface, d, near, x, line, c, width, arm_radius)
    if arm is None:
        return None
    # The piece at the fingers, with whatever it cuts off from the rest of the body.
    comp = _components(sub, arm, surface.tick, surface.cores)
    surface.tick()
    keep = arm & np.isin(comp, np.unique(comp[pos[source][arm[pos[source]]]]))
    rest = ~keep
    surface.tick()
    comp = _components(sub, rest, surface.tick, surface.cores)
    surface.tick()
    sizes = np.bincount(comp[rest], surface.area[idx][rest])
    keep |= rest & (comp != int(np.argmax(sizes)))
    surface.tick()
    body_area = surface.area[idx].sum()
    if not keep.any() or surface.area[idx][keep].sum() > ARM_MAX_SHARE * body_area:
        return None
    out = np.zeros(len(labels), bool)
    out[idx[keep]] = True
    return out


def _rings_from(surface, sub, idx, sources, width):
    """Rings of equal geodesic distance from the faces `sources` (positions in idx) over
    the faces idx (dual graph `sub`), binned `width` wide out to ARM_MAX_BINS bins and
    smoothed over ARM_SMOOTHING_RADII / ARM_BIN_RADII bins: (distance, reached, perimeter,
    centre line). Ticks between the steps over all of idx."""
    n_bins = ARM_MAX_BINS
    surface.tick()
    d = surface.dijkstra(sub, directed=True, indices=sources, min_only=True,
                         limit=n_bins * width)
    surface.tick()
    near = np.isfinite(d)
    b = by_slices(surface.tick, len(idx), lambda rows: np.minimum(
        (np.where(near[rows], d[rows], 0.0) / width).astype(np.int64), n_bins - 1))
    a = by_slices(surface.tick, len(idx), lambda rows: np.where(near[rows],
                                                                 surface.area[idx[rows]], 0.0))
    surface.tick()
    x = surface.gather(surface.centroid, idx)
    sigma = ARM_SMOOTHING_RADII / ARM_BIN_RADII
    bin_area = np.bincount(b, a, n_bins)
    perimeter = _smooth(bin_area / width, sigma)
    weight = np.maximum(_smooth(bin_area, sigma), 1e-300)
    surface.tick()
    line = []
    for j in range(3):
        line.append(_smooth(np.bincount(b, a * x[:, j], n_bins), sigma))
        surface.tick()
    line = np.stack(line, 1) / weight[:, None]
    return d, near, perimeter, line


def _before_ring(surface, d, near, x, line, c, width, radius):
    """Faces (reached) before the ring of bin c of _rings_from, cut within `radius` of
    it across the centre line (a ring of equal distance copies the slant of the roots), or
    None."""
    level = (c + 0.5) * width
    reach = max(1, int(round(radius / width)))
    direction = line[min(len(line) - 1, c + reach)] - line[max(0, c - reach)]
    norm = np.linalg.norm(direction)
    if norm <= 0:
        return None
    direction /= norm
    band = by_slices(surface.tick, len(d), lambda rows: near[rows] & (np.abs(d[rows] - level)
                                                                       <= radius))
    surface.tick()
    # One product over the faces (a BLAS call: on a thread while the caller reports).
    toward = quietly(surface.tick, lambda: (x - line[c]) @ direction < 0)
    surface.tick()
    before = by_slices(surface.tick, len(d), lambda rows: near[rows] & np.where(
        band[rows], toward[rows], d[rows] < level))
    surface.tick()
    return before


def _split_palms(surface, leaves, parent, level, kinds, depth):
    """Cut each hand's palm off the arm it ends (a node of its own below the node it was
    in, the fingers below it as far as `depth` allows). A hand is a node's children of
    kind finger or sub-part, at least HAND_MIN_FINGERS; its palm is in the node their
    roots touch most. Edits leaves, parent, level and kinds in place."""
    fa, fb = surface.face_a, surface.face_b
    for x in range(len(parent)):
        fingers = [f for f in range(len(parent))
                   if parent[f] == x and kinds[f] in ("finger", "sub-part")]
        if len(fingers) < HAND_MIN_FINGERS:
            continue
        tree_parent = np.array(parent)
        finger_faces = np.zeros(len(leaves), bool)
        for f in fingers:
            finger_faces |= in_subtree(tree_parent, f)[leaves]
        inside = in_subtree(tree_parent, x)[leaves] & ~finger_faces
        edges, _, other = surface.contact(finger_faces, inside)
        if not len(edges):
            continue
        across, weight = leaves[other], surface.edge_length[edges]
        hand = int(np.argmax(np.bincount(across, weight)))
        childless = [f for f in fingers if f not in parent]
        palm = _palm(surface, leaves, hand, finger_faces) if level[hand] < depth else None
        holder = x  # the new fingers' parent: their siblings'
        if palm is not None:
            node = len(parent)
            leaves[palm] = node
            parent.append(hand)
            level.append(level[hand] + 1)
            kinds.append("palm")
            if level[node] + 1 <= depth:
                holder = node
                for f in childless:
                    parent[f] = node
                    level[f] = level[node] + 1
            hand = node
        if all(kinds[f] != "finger" for f in fingers):
            # Sub-parts only (level 1 found no fingers there): a head's ears, a teddy's
            # muzzle are no fingers (with these looks PSB Teddy 0.092, Vase 0.260 against
            # 0.089, 0.253).
            continue
        rims = [surface.edge_length[(leaves[fa] == f) != (leaves[fb] == f)].sum()
                for f in fingers]
        finger_radius = float(np.median(rims)) / (2 * np.pi)
        found = [mask for f in childless
                 for mask in _fingers_in_one(surface, leaves, f, finger_faces, finger_radius)]
        for mask in found + _missed_fingers(surface, leaves, hand, finger_faces):
            leaves[mask] = len(parent)
            parent.append(holder)
            level.append(level[holder] + 1)
            kinds.append("finger")


def _fingers_in_one(surface, leaves, node, fingers, radius):
    """Face masks of the fingers beyond the first one in the finger `node` (level 1 made
    two fingers one part): the rings from its root split into pieces that each reach
    MISSED_FINGER_LENGTH finger radii (`radius`: the hand's median) further, each at
    least MISSED_FINGER_SHARE of the smallest finger; the node keeps its root and its
    largest piece."""
    own = leaves == node
    idx = np.flatnonzero(own)
    if len(idx) < MIN_NODE_FACES:
        return []
    border = surface.border(own)[idx]
    if not border.any() or radius <= 0:
        return []
    sub = surface.restrict(idx)
    d = surface.dijkstra(sub, directed=True, indices=np.flatnonzero(border), min_only=True)
    d = np.where(np.isfinite(d), d, 0.0)
    area = surface.area[idx]
    finger_area = np.bincount(leaves[fingers], surface.area[fingers])
    smallest = float(finger_area[finger_area > 0].min())
    for level in np.arange(radius, d.max() - MISSED_FINGER_LENGTH * radius, 0.5 * radius):
        beyond = d > level
        comp = _components(sub, beyond)
        pieces = [beyond & (comp == k) for k in np.unique(comp[beyond])]
        pieces = [q for q in pieces if area[q].sum() >= MISSED_FINGER_SHARE * smallest
                  and d[q].max() >= level + MISSED_FINGER_LENGTH * radius]
        if len(pieces) < 2:
            continue
        return _all_but_largest(pieces, area, idx, len(leaves))
    return []


def _missed_fingers(surface, leaves, node, fingers):
    """Face masks of the fingers level 1 left in the palm `node` (a middle finger between
    two found ones, its part merged into the palm): pieces of the node that stick out past
    the found fingers' roots, seen from the node's border (the wrist)."""
    own = leaves == node
    idx = np.flatnonzero(own)
    if len(idx) < MIN_NODE_FACES:
        return []
    edges, root_face, other = surface.contact(own, fingers)
    if not len(edges):
        return []
    which = leaves[other]
    border = surface.border(own, fingers)[idx]
    if not border.any():
        return []
    sub = surface.restrict(idx)
    d = surface.dijkstra(sub, directed=True, indices=np.flatnonzero(border), min_only=True)
    d = np.where(np.isfinite(d), d, -1.0)
    pos = np.full(len(leaves), -1, np.int64)
    pos[idx] = np.arange(len(idx))
    root_face = pos[root_face]
    _, finger = np.unique(which, return_inverse=True)
    ring = surface.edge_length[edges]
    finger_radius = float(np.median(np.bincount(finger, ring))) / (2 * np.pi)
    root_level = np.bincount(finger, d[root_face]) / np.bincount(finger)
    beyond = d > root_level.max() + MISSED_FINGER_BEYOND * finger_radius
    if not beyond.any():
        return []
    comp = _components(sub, beyond)
    area = surface.area[idx]
    finger_area = np.bincount(leaves[fingers], surface.area[fingers])
    smallest = float(finger_area[finger_area > 0].min())
    base = _components(sub, d > float(np.median(root_level)))
    out = []
    for k in np.unique(comp[beyond]):
        piece = beyond & (comp == k)
        if d[piece].max() < root_level.max() + MISSED_FINGER_LENGTH * finger_radius:
            continue
        grown = base == base[np.flatnonzero(piece)[0]]
        if area[grown].sum() < MISSED_FINGER_SHARE * smallest or \
                area[grown].sum() > 0.5 * area.sum():
            continue
        mask = np.zeros(len(leaves), bool)
        mask[idx[grown]] = True
        out.append(mask)
    return out


def _palm(surface, leaves, node, fingers):
    """(m,) mask of `node`'s faces that are a palm below the faces `fingers` (the arm
    keeps the rest), or None when the rings from the fingers' roots do not narrow into
    an arm."""
    own = leaves == node
    idx = np.flatnonzero(own)
    if len(idx) < MIN_NODE_FACES:
        return None
    edges, root_face, other = surface.contact(own, fingers)
    if not len(edges):
        return None
    which, ring, mid = leaves[other], surface.edge_length[edges], surface.edge_mid[edges]
    _, finger = np.unique(which, return_inverse=True)
    perimeters = np.bincount(finger, ring)
    finger_radius = float(np.median(perimeters)) / (2 * np.pi)
    roots = np.stack([np.bincount(finger, ring * mid[:, j]) for j in range(3)], 1) \
        / np.maximum(perimeters, 1e-300)[:, None]
    source = np.zeros(len(leaves), bool)
    source[root_face] = True
    pos = np.full(len(leaves), -1, np.int64)
    pos[idx] = np.arange(len(idx))
    sub = surface.restrict(idx)
    width = ARM_BIN_RADII * finger_radius
    if width <= 0:
        return None
    d, near, perimeter, line = _rings_from(surface, sub, idx, pos[source], width)
    border = surface.border(own, fingers)[idx]
    if not (border & near).any():
        return None
    far = float(d[near].max())
    spread = float(np.linalg.norm(roots - roots.mean(0), axis=1).max())
    start = int(np.ceil(spread / width))
    # Up to the first ring that reaches the node's border, less the smoothing's reach
    # (beyond, the rings are cut by the border's slant).
    reach = 2 * ARM_SMOOTHING_RADII * finger_radius
    first = float(d[border & near].min())
    end = min(len(perimeter), int((first - reach) / width))
    if end - start < 3:
        # A short node (a forearm whose palm's rings fill it): the smoothing's reach of
        # one radius only, where the border's slant weighs a sixth of a ring.
        end = min(len(perimeter), int((first - reach / 2) / width))
    if end - start < 3:
        # Shorter still (creature 24's first forearm, 0.7 of its radius long beyond its
        # elbow: the rings reach the border at bin 17.7, the fingers' spread ends at
        # 13.8): up to the border's first ring. The palm's rings narrow into the wrist
        # before it (6.65 to 3.93 of the thinnest; cut at bin 13, the true palm to 13.9).
        end = min(len(perimeter), int(first / width))
    if end - start < 3:
        return None
    p = perimeter[:end]
    thinnest = float(p[start:].min())
    widest = float(p[:start + 1].max())
    if widest < (1.0 + PALM_WIDENING) * thinnest:
        return None
    c = int(np.flatnonzero(p <= thinnest + PALM_CUT * (widest - thinnest))[0])
    arm_radius = thinnest / (2 * np.pi)
    if far - (c + 0.5) * width < PALM_MIN_ARM_RADII * arm_radius:
        return None
    palm = _before_ring(surface, d, near, surface.gather(surface.centroid, idx), line, c, width,
                        arm_radius)
    if palm is None:
        return None
    palm = _tidy(sub, palm, border, surface.tick, surface.cores)
    if palm is None:
        return None
    out = np.zeros(len(leaves), bool)
    out[idx[palm]] = True
    return out


def node_names(parent, level=None):
    """'Body', 'Part 2', 'Part 2.1', 'Part 2.1.1', 'Body.1': a node's number among its
    siblings (in node order) appended to its parent's name; the level-1 parts are 'Part N',
    the body's pieces (below the body, deeper than level 1) 'Body.N'."""
    names = ["Body"]
    count = {}
    for n in range(1, len(parent)):
        p = int(parent[n])
        key = (p, p == 0 and level is not None and level[n] > 1)
        count[key] = count.get(key, 0) + 1
        names.append(f"Part {count[key]}" if key == (0, False) else f"{names[p]}.{count[key]}")
    return names


def in_subtree(parent, node):
    """(n_nodes,) True for `node` and all its descendants."""
    parent = np.asarray(parent)
    inside = np.zeros(len(parent), bool)
    inside[node] = True
    for n in range(len(parent)):  # parents come before their children
        if parent[n] >= 0 and inside[parent[n]]:
            inside[n] = True
    return inside


def subtree_mask(leaves, parent, node):
    """(m,) True for the faces of `node` and of all its descendants."""
    return in_subtree(parent, node)[leaves]


# --- refinement of one node ---------------------------------------------------------------

def _refine_each(surface, leaves, nodes, salient_parts, blind_and_bends):
    """_refine of each of `nodes` (with its (blind faces, bends, short neck)), in order: side by side
    in workers when cores are to spare, each worth PIPELINE_SEARCHES searches of its faces."""
    cores = surface.cores
    size = PIPELINE_SEARCHES * int(np.isin(leaves, nodes).sum()) if nodes else 0
    if cores is None or len(nodes) < 2 or not cores.worth(size):
        out = []
        for node, flags in zip(nodes, blind_and_bends):
            out.append(_refine(surface, leaves, node, salient_parts, *flags))
            surface.tick()
        return out
    surface.matrix  # built once, before the workers are forked
    return cores.map(_refine_alone, [(surface, leaves, node, salient_parts, *flags)
                                     for node, flags in zip(nodes, blind_and_bends)],
                     size=size)


def _refine_alone(args):
    """_refine in a worker: no reports (the caller reports while it waits) and no workers
    of its own; salient_parts(idx, quiet=True) likewise."""
    surface, leaves, node, salient_parts, *flags = args
    surface.tick, surface.cores = no_tick, None
    return _refine(surface, leaves, node, functools.partial(salient_parts, quiet=True),
                   *flags)


def _refine(surface, leaves, node, salient_parts, not_border, bends=True, short_neck=False,
            hand_arm=False, stub=False):
    """Face masks of the children of `node` (possibly none). The faces of `not_border`
    (fingers) make no border of the node where it touches them; without `bends` (a
    finger's knuckles) the node is not cut at a bend; with `short_neck` (a level-1 part)
    it may be cut where it widens past a neck shorter than MIN_SEGMENT_RADII; with
    `hand_arm` (a level-1 part that is an arm with its fingers) it is profiled as a limb up
    to its hand (see SHORT_NECK_RADII); a `stub` (stub_limbs) with no joint along its rings
    may be bent where its pieces' axes turn (_bent_stub)."""
    own = leaves == node
    idx = np.flatnonzero(own)
    if len(idx) < MIN_NODE_FACES:
        return []
    border = surface.border(own, not_border)
    sub = surface.restrict(idx)
    surface.tick()
    profile = _profile(surface, sub, idx, border[idx]) if border.any() else None
    surface.tick()
    if profile is not None and hand_arm:
        profile.hand = _hand_bin(surface, own, idx, not_border, profile)
    if profile is not None and _jointed(profile, surface.scale):
        split = _split_at_joint(surface, sub, idx, border[idx], profile, bends, short_neck)
        if split is None and stub and bends:
            split = _bent_stub(surface, sub, idx, border[idx], profile)
        surface.tick()
        if split is not None:
            child, kind = split
            mask = np.zeros(len(leaves), bool)
            mask[idx[child]] = True
            return [(mask, kind)]
    return _salient_children(surface, leaves, sub, idx, border, profile, salient_parts)


def _hand_bin(surface, own, idx, fingers, profile):
    """The bin of the first ring of a hand's arm that its fingers (the faces `fingers`)
    leave, or None."""
    _, root, _ = surface.contact(own, fingers)
    if not len(root):
        return None
    pos = np.full(len(own), -1, np.int64)
    pos[idx] = np.arange(len(idx))
    return int(profile.distance[pos[root]].min() / profile.width)


def _jointed(profile, scale):
    """Whether the node is thick enough for a joint along its length to be salient
    (MIN_JOINT_SCALE, or SHORT_LIMB_SCALE for a stubby limb)."""
    radius = float(np.median(profile.radius))
    if radius >= MIN_JOINT_SCALE * scale:
        return True
    length = len(profile.radius) * profile.width
    return radius >= SHORT_LIMB_SCALE * scale and length <= SHORT_LIMB_RADII * radius


@dataclass
class _Profile:
    distance: np.ndarray  # (n,) from the border, per face of the node
    width: float  # of a bin
    perimeter: np.ndarray  # (B,) smoothed
    centre: np.ndarray  # (B, 3)
    radius: np.ndarray  # (B,)
    graph: sp.csr_matrix  # the node's dual graph
    area: np.ndarray  # (n,)
    tick: object = no_tick  # a sign of life between long steps
    hand: int = None  # on a hand's arm: the bin of the first ring its fingers leave

    def one_loop(self, i):
        """Whether the ring at bin i is one loop: the faces before it and the faces beyond
        it are each (SINGLE_LOOP_SHARE of their area) one connected piece. Beyond the
        palm the fingers are several pieces; a handle's two ends are two pieces before."""
        level = i * self.width
        for side in (self.distance < level, self.distance >= level):
            if not side.any():
                return False
            comp = _components(self.graph, side, self.tick)
            share = np.bincount(comp[side], self.area[side])
            self.tick()
            if share.max() < SINGLE_LOOP_SHARE * share.sum():
                return False
        return True


def _profile(surface, sub, idx, border):
    """Rings of equal geodesic distance from the border, binned."""
    d = surface.dijkstra(sub, directed=True, indices=np.flatnonzero(border), min_only=True)
    surface.tick()
    finite = np.isfinite(d)
    if not finite.any():
        return None
    d = np.where(finite, d, d[finite].max())
    length = float(d.max())
    surface.tick()
    typical_step = float(np.median(sub.data)) if sub.nnz else 0.0
    surface.tick()
    if length <= 0 or typical_step <= 0:
        return None
    area = surface.area[idx]
    x = surface.centroid[idx]
    # Bins a fraction of the limb's radius wide, whatever the triangles' size (smoothing
    # takes care of a coarse mesh's rows).
    spread = float(area.sum() / (2 * np.pi * length))  # the radius of a cylinder as big
    n_bins = int(np.clip(np.ceil(length / (BIN_RADII * spread)), 8, MAX_BINS))
    width = length / n_bins
    b = np.minimum((d / width).astype(np.int64), n_bins - 1)
    bin_area = np.bincount(b, area, n_bins)
    safe = np.where(bin_area > 0, bin_area, 1.0)
    centre = np.stack([np.bincount(b, area * x[:, j], n_bins) for j in range(3)], 1) / safe[:, None]
    surface.tick()
    off = by_slices(surface.tick, len(b),
                    lambda rows: np.linalg.norm(x[rows] - centre[b[rows]], axis=1))
    radius = np.bincount(b, area * off, n_bins) / safe
    surface.tick()
    # Near the tip the rings shrink to a point; joints are measured with radii no smaller
    # than half the typical one.
    radius = np.maximum(radius, 0.5 * float(np.median(radius)))
    sigma = max(1.0, SMOOTHING_RADII * float(np.median(radius)) / width)
    perimeter = _smooth(bin_area / width, sigma)
    # The centre line, smoothed alike (area-weighted, so that thin bins count less).
    weight = _smooth(bin_area, sigma)
    centre = np.stack([_smooth(bin_area * centre[:, j], sigma) for j in range(3)], 1) \
        / np.maximum(weight, 1e-300)[:, None]
    return _Profile(d, width, perimeter, centre, radius, sub, area, surface.tick)


def _smooth(values, sigma):
    """Gaussian smoothing of a 1-D profile, edges reflected."""
    half = int(np.ceil(3 * sigma))
    kernel = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    kernel /= kernel.sum()
    padded = np.pad(values, half, mode="reflect") if len(values) > half else \
        np.pad(values, half, mode="edge")
    return np.convolve(padded, kernel, mode="valid")


def joint_candidates(profile, first=False, narrowing=NARROWING, bends=True, short_neck=False):
    """(bin, kind) of every joint of a profile (or only the first), nearest the border
    first; kind is 'narrowing', 'bend' (only with `bends`) or 'widening'. With
    `short_neck` (a level-1 part, cut from the body by level 1) a widening may leave a
    piece shorter than MIN_SEGMENT_RADII before it (SHORT_NECK_RADII): level 1 cuts a head's part somewhere
    on its neck, and what it leaves of the neck may be a radius long (creature 12: 1.2).
    Below a widening a node starts where its rings widen already, so no deeper node
    gets that (a head cut again in a band next to its neck: creatures 8, 16). On a hand's
    arm (`profile.hand` set) a bend may leave SHORT_NECK_RADII before it too, and corners
    are sought up to its fingers."""
    p, c, r, w = profile.perimeter, profile.centre, profile.radius, profile.width
    n = len(p)
    window = np.maximum(1, np.round(NARROWING_WINDOW * r / w)).astype(np.int64)
    reach = np.maximum(1, np.round(JOINT_REACH * r / w)).astype(np.int64)
    bend_reach = np.maximum(1, np.round(BEND_REACH * r / w)).astype(np.int64)
    t = (np.arange(n) + 0.5) * w
    length = n * w
    corners = _corners(c, p, r, w, t, length, bend_reach, profile.hand) if bends else {}
    kink_share = _kink_share(c, p, r, w, t, length, profile.hand) if corners else None
    start = int(np.searchsorted(t, r[0]))
    found = []
    for i in range(1, n - 1):
        short = t[i] < MIN_SEGMENT_RADII * r[i]
        # (a hand's arm: its upper arm starts on the shoulder's rise, no fillet)
        short_bone = short and not (profile.hand is not None and t[i] >= SHORT_NECK_RADII * r[i])
        if length - t[i] < MIN_SEGMENT_RADII * r[i] or \
                (short and not (short_neck and t[i] >= SHORT_NECK_RADII * r[i])):
            continue
        lo, hi = max(0, i - window[i]), min(n, i + window[i] + 1)
        kind = None
        if short:
            pass
        elif p[i] <= p[lo:hi].min() and p[i] > 0:
            lo, hi = max(start, i - reach[i]), min(n, i + reach[i] + 1)
            if lo < i and min(p[lo:i].max(), p[i + 1:hi].max()) / p[i] - 1.0 >= narrowing:
                kind = "narrowing"
        if kind is None and not short_bone and i in corners:
            # A corner of the centre line that turns enough, as a kink rather than a
            # steady curl.
            a = corners[i]
            turn = _turn(c, i, a)
            if turn >= BEND_DEGREES and _turn(c, i, max(1, a // 2)) >= BEND_LOCALITY * turn:
                kind = "bend"
            elif _straight_turn(c, r, w, i, a, kink_share(i)) >= BEND_DEGREES:
                kind = "bend"
        if kind is None and i >= start:
            # The end of a neck: the limb is as thin as it ever was since the border up to
            # here and widens beyond by WIDENING within JOINT_REACH radii (a head on its
            # neck has no wider ring before it to make a narrowing).
            thinnest = p[start:i + 1].min()
            wide = p[i + 1:min(n, i + reach[i] + 1)] >= (1.0 + WIDENING) * thinnest
            if p[i] <= (1.0 + WIDENING_START) * thinnest < p[i + 1] \
                    and _longest_run(wide) * w >= WIDE_RADII * r[i]:
                kind = "widening"
        if kind is None:
            continue
        # The centre line only means something where the rings are one loop.
        # (Within a radius of the border, the faces before a ring are a ragged strip.)
        a = corners[i] if kind == "bend" else 0
        first_ring = int(np.searchsorted(t, r[i]))
        if all(profile.one_loop(j) for j in {max(first_ring, i - a), i, min(n - 1, i + a)}):
            found.append((i, kind))
            if first:
                break
    return found


def _longest_run(flags):
    """Length of the longest run of True in a 1-D boolean array."""
    if not flags.any():
        return 0
    edges = np.diff(np.r_[0, flags.astype(np.int8), 0])
    return int((np.flatnonzero(edges == -1) - np.flatnonzero(edges == 1)).max())


def _cross_section_start(perimeter, radius, width):
    """The first bin within a radius of the node's border whose ring is a clean
    cross-section of it (within CROSS_SECTION_EXCESS of the thinnest over the next
    CROSS_SECTION_RADII), else the bin a radius from the border (the fillet's rings are no
    cross-sections)."""
    ahead = max(1, int(round(CROSS_SECTION_RADII * radius[0] / width)))
    last = min(len(perimeter) - 1, int(radius[0] / width))
    for j in range(last):
        if perimeter[j] <= (1.0 + CROSS_SECTION_EXCESS) * perimeter[j:j + ahead + 1].min():
            return j
    return last


def _corner_span(perimeter, radius, width, t, length, hand=None):
    """(first, last) bin where the centre line's corners are sought: from its first
    cross-section (_cross_section_start) to a radius from the tip, or on a hand's arm to
    the first ring its fingers leave (`hand`)."""
    last = int(np.searchsorted(t, length - radius[-1])) - 1
    if hand is not None:
        last = min(last, hand)
    return _cross_section_start(perimeter, radius, width), last


def _corners(centre, perimeter, radius, width, t, length, reach, hand=None):
    """{bin: reach} of the corners of the centre line between its first cross-section
    (_cross_section_start) and a radius from the tip: the vertices of its Douglas-Peucker simplification with a
    tolerance of CORNER_TOLERANCE radii. A corner's reach is the distance to its
    neighbouring corners (at most `reach`), so the turn at an elbow is measured along
    the upper arm and the forearm only, however short they are."""
    lo, hi = _corner_span(perimeter, radius, width, t, length, hand)
    if hi - lo < 2:
        return {}
    tolerance = _corner_tolerance(lo, radius, length if hand is None else t[hi])
    kept = {lo, hi}
    stack = [(lo, hi)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        chord = centre[b] - centre[a]
        norm = np.linalg.norm(chord)
        rel = centre[a + 1:b] - centre[a]
        if norm > 0:
            off = rel - np.outer(rel @ chord / norm ** 2, chord)
        else:
            off = rel
        dev = np.linalg.norm(off, axis=1)
        k = int(np.argmax(dev))
        if dev[k] > tolerance:
            m = a + 1 + k
            kept.add(m)
            stack += [(a, m), (m, b)]
    order = sorted(kept)
    corners = {}
    for before, i, after in zip(order, order[1:], order[2:]):
        a = min(i - before, after - i, int(reach[i]))
        if a >= max(1, round(MIN_BEND_REACH * radius[i] / width)):
            corners[i] = a
    return corners


def _corner_tolerance(first, radius, length):
    """How far (in the node's units) the centre line may stray from a chord of its
    simplification: CORNER_TOLERANCE radii, or SHORT_CORNER_SHARE of the node's length
    when that is less and the node's border ring is itself a clean cross-section
    (`first`, the corner span's first bin, is 0). A limb a few radii long bent at its
    elbow strays less than a quarter radius from its chord (creature 28's: 4.4 radii
    long, 0.24 radius off), while a border cut aslant below an elbow (rings 11-16%
    wider) tilts the rings of its end cap, whose false corners a finer tolerance finds
    (creatures 1, 10 and 25)."""
    median = float(np.median(radius))
    tolerance = CORNER_TOLERANCE * median
    if first == 0:
        tolerance = min(tolerance, SHORT_CORNER_SHARE * length)
    return tolerance


def _turn(centre, i, a):
    """Angle (degrees) between the centre line's direction before and after bin i."""
    if i - a < 0 or i + a >= len(centre):
        return 0.0
    before, after = centre[i] - centre[i - a], centre[i + a] - centre[i]
    norm = np.linalg.norm(before) * np.linalg.norm(after)
    if norm <= 0:
        return 0.0
    return float(np.degrees(np.arccos(np.clip(before @ after / norm, -1.0, 1.0))))


def _pieces(c, r, w, i, a):
    """The straight pieces on each side of bin i: lines fitted to the centre line from
    KINK_CLEARANCE radii to `a` bins away, as (mean, axis) each, and each piece's own turn
    (degrees, the angle between its halves' chords); None when a side is too short."""
    n = len(c)
    clear = max(1, int(round(KINK_CLEARANCE * r[i] / w)))
    pieces = [c[max(0, i - a):max(0, i - clear + 1)], c[min(n, i + clear):min(n, i + a + 1)]]
    if min(len(q) for q in pieces) < 2:
        return None
    axes, own = [], []
    for q in pieces:
        mean = q.mean(axis=0)
        _, _, vt = np.linalg.svd(q - mean, full_matrices=False)
        axis = vt[0] if vt[0] @ (q[-1] - q[0]) >= 0 else -vt[0]
        axes.append((mean, axis))
        m = len(q) // 2
        own.append(_turn(q, m, min(m, len(q) - 1 - m)) if len(q) >= 3 else 0.0)
    return axes, own


def _kink_share(centre, perimeter, radius, width, t, length, hand=None):
    """share(i): the part of the centre line's whole turning (between its first
    cross-section and a radius from the tip, as _corners searches) that lies within
    KINK_CLEARANCE radii of bin i. The turning is the angle between the centre line's
    directions over TANGENT_RADII on each side, bin to bin."""
    n = len(centre)
    lo, hi = _corner_span(perimeter, radius, width, t, length, hand)
    h = max(1, int(round(TANGENT_RADII * float(np.median(radius)) / width)))
    j = np.arange(n)
    tangent = centre[np.minimum(j + h, n - 1)] - centre[np.maximum(j - h, 0)]
    tangent /= np.maximum(np.linalg.norm(tangent, axis=1), 1e-300)[:, None]
    turning = np.zeros(n)
    turning[:-1] = np.degrees(np.arccos(np.clip((tangent[:-1] * tangent[1:]).sum(1), -1.0, 1.0)))
    turning[:lo] = 0.0
    turning[max(hi, 0):] = 0.0
    total = float(turning.sum())

    def share(i):
        clear = max(1, int(round(KINK_CLEARANCE * radius[i] / width)))
        return float(turning[max(0, i - clear):i + clear].sum()) / total if total > 0 else 0.0
    return share


def _straight_turn(c, r, w, i, a, share=0.0):
    """Angle (degrees) between the straight pieces on each side of bin i, 0 unless the
    bend is a kink between straight bones, not a steady curl: both pieces straight (their
    own turn under STRAIGHT_DEGREES) or the corner holding KINK_SHARE of the centre
    line's whole turning (`share`, from _kink_share). At a kink the angle between the
    pieces' halves next to the corner counts too: creature 19's forearm tapers and curves
    back, its pieces 22 degrees apart, their near halves 26 (the PSB Octopus' corners
    hold 0.04-0.20 of their tentacle's turning: no kinks)."""
    found = _pieces(c, r, w, i, a)
    if found is None:
        return 0.0
    ((_, u), (_, v)), own = found
    if max(own) >= STRAIGHT_DEGREES and share < KINK_SHARE:
        return 0.0
    turn = float(np.degrees(np.arccos(np.clip(u @ v, -1.0, 1.0))))
    if share >= KINK_SHARE:
        # A kink's forearm may taper and curve back beyond it: the turn is where it leaves
        # the elbow, between the pieces' halves next to the corner.
        n = len(c)
        clear = max(1, int(round(KINK_CLEARANCE * r[i] / w)))
        before = c[max(0, i - a):max(0, i - clear + 1)]
        after = c[min(n, i + clear):min(n, i + a + 1)]
        near = (before[-1] - before[len(before) // 2], after[len(after) // 2] - after[0])
        norm = np.linalg.norm(near[0]) * np.linalg.norm(near[1])
        if norm > 0:
            turn = max(turn, float(np.degrees(np.arccos(np.clip(near[0] @ near[1] / norm, -1.0, 1.0)))))
    return turn


def _split_at_joint(surface, sub, idx, border, profile, bends=True, short_neck=False):
    """Mask (over idx) of the node's part beyond its first joint (a bend only with
    `bends`; a widening past a short neck only with `short_neck`), or None."""
    found = joint_candidates(profile, first=True, bends=bends, short_neck=short_neck)
    if not found:
        return None
    i, kind = found[0]
    c, r, w = profile.centre, profile.radius, profile.width
    n = len(c)
    bend_reach = max(1, int(round(BEND_REACH * r[i] / w)))
    if kind == "narrowing" and _turn(c, i, min(bend_reach, i, n - 1 - i)) < BEND_DEGREES:
        # A straight arm up to its wrist (a leg up to its ankle) is two bones: a long
        # tube before the first narrowing is cut halfway along first (unless the
        # narrowing is a bent elbow's inner side).
        mid = i // 2
        thick = float(np.median(r[:i + 1]))
        if (i + 0.5) * w >= LENGTH_RADII * thick and mid * w >= MIN_SEGMENT_RADII * r[mid] \
                and profile.one_loop(mid):
            i, kind = mid, "length"
    a = max(1, int(round(BEND_REACH * r[i] / w)))
    direction = c[min(n - 1, i + a)] - c[max(0, i - a)]
    norm = np.linalg.norm(direction)
    if norm <= 0:
        return None
    direction /= norm
    point = c[i]
    if kind == "bend":
        point, direction, i = _kink(profile, i, point, direction)
    level = (i + 0.5) * w
    d = profile.distance
    # Across the joint the cut is the plane through the ring's centre, perpendicular to
    # the centre line (an iso-distance ring would copy the slant of the node's border).
    band = np.abs(d - level) <= r[i]
    side = (surface.centroid[idx] - point) @ direction > 0
    child = np.where(band, side, d > level)
    surface.tick()
    child = _tidy(sub, child, border, surface.tick, surface.cores)
    if child is None:
        return None
    return child, kind


def _face_normals(surface, idx):
    """(n, 3) unit normals (up to sign) of the faces idx, from the midpoints of their three
    edges (the triangle they make is parallel to the face); zero where a face has not
    three dual edges (a mesh's open border)."""
    own = np.zeros(len(surface.area), bool)
    own[idx] = True
    edges = np.flatnonzero(own[surface.face_a] | own[surface.face_b])
    faces = np.r_[surface.face_a[edges], surface.face_b[edges]]
    mids = np.r_[surface.edge_mid[edges], surface.edge_mid[edges]]
    keep = own[faces]
    faces, mids = faces[keep], mids[keep]
    order = np.argsort(faces, kind="stable")
    faces, mids = faces[order], mids[order]
    pos = np.searchsorted(idx, faces)
    count = np.bincount(pos, minlength=len(idx))
    normals = np.zeros((len(idx), 3))
    whole = np.flatnonzero(count == 3)
    if len(whole):
        start = np.r_[0, np.cumsum(count)[:-1]][whole]
        m0, m1, m2 = mids[start], mids[start + 1], mids[start + 2]
        n = np.cross(m1 - m0, m2 - m0)
        norm = np.linalg.norm(n, axis=1)
        ok = norm > 0
        normals[whole[ok]] = n[ok] / norm[ok, None]
    return normals


def _tube_axis(normals, area):
    """(axis, spread) of a piece of tube: the direction its faces' normals least point
    along and the least eigenvalue of their area-weighted n n^T over the middle one (a
    cylinder's 0, a ball's 1)."""
    weight = area / max(float(area.sum()), 1e-300)
    values, vectors = np.linalg.eigh((normals * weight[:, None]).T @ normals)
    return vectors[:, 0], float(values[0] / max(values[1], 1e-300))


def _bent_stub(surface, sub, idx, border, profile):
    """(mask over idx of the stub's part beyond its elbow, 'bend') or None: a stub no
    longer than STUB_BEND_RADII whose pieces on each side of the ring halfway from its tip
    are tubes (TUBE_NORMAL_SPREAD) whose axes turn by BEND_DEGREES. Cut where the axes
    (through each piece's centroid) meet, across their bisector."""
    radius = float(np.median(profile.radius))
    if len(profile.radius) * profile.width > STUB_BEND_RADII * radius:
        return None
    tip = int(np.argmax(profile.distance))
    from_tip = surface.dijkstra(sub, indices=tip)
    surface.tick()
    if not np.isfinite(from_tip).all():
        return None
    near = from_tip < 0.5 * float(from_tip.max())
    normals = _face_normals(surface, idx)
    x, area = surface.centroid[idx], surface.area[idx]
    lines = []
    for side in (~near, near):  # the base's piece first, then the tip's
        if not area[side].sum() > 0:
            return None
        axis, spread = _tube_axis(normals[side], area[side])
        if spread > TUBE_NORMAL_SPREAD:
            return None
        centroid = area[side] @ x[side] / area[side].sum()
        lines.append((centroid, axis))
    (p1, u), (p2, v) = lines
    u = u if (p2 - p1) @ u >= 0 else -u  # both towards the tip
    tip_point = x[tip]
    v = v if (tip_point - p2) @ v >= 0 else -v
    if np.degrees(np.arccos(np.clip(u @ v, -1.0, 1.0))) < BEND_DEGREES:
        return None
    cross = 1.0 - (u @ v) ** 2
    w0 = p1 - p2
    s1 = ((u @ v) * (v @ w0) - (u @ w0)) / cross
    s2 = ((v @ w0) - (u @ v) * (u @ w0)) / cross
    elbow = 0.5 * ((p1 + s1 * u) + (p2 + s2 * v))
    bisector = (u + v) / np.linalg.norm(u + v)
    child = (x - elbow) @ bisector > 0
    surface.tick()
    child = _tidy(sub, child, border, surface.tick, surface.cores)
    if child is None or not child[tip]:
        return None
    return child, "bend"


def _kink(profile, i, point, direction):
    """Where the straight pieces on each side of the bend at bin i meet: the centre line
    rounds the corner off and its corner lies a third to half a radius beyond the true
    one (measured on the articulated creatures), so the cut goes through the point
    nearest both pieces' axes (lines fitted to the centre line between the neighbouring
    corners, a radius clear of the bend), across their bisector. (point, direction, bin)."""
    c, r, w = profile.centre, profile.radius, profile.width
    n = len(c)
    t = (np.arange(n) + 0.5) * w
    reach = np.maximum(1, np.round(BEND_REACH * r / w)).astype(np.int64)
    a = _corners(c, profile.perimeter, r, w, t, n * w, reach, profile.hand).get(i, int(reach[i]))
    found = _pieces(c, r, w, i, a)
    if found is None:
        return point, direction, i
    (p1, u), (p2, v) = found[0]
    cross = 1.0 - (u @ v) ** 2
    if cross < 1e-6:
        return point, direction, i
    w0 = p1 - p2
    s1 = ((u @ v) * (v @ w0) - (u @ w0)) / cross
    s2 = ((v @ w0) - (u @ v) * (u @ w0)) / cross
    kink = 0.5 * ((p1 + s1 * u) + (p2 + s2 * v))
    if np.linalg.norm(kink - point) > 2 * r[i]:
        return point, direction, i
    bisector = u + v
    bisector /= np.linalg.norm(bisector)
    j = int(np.argmin(np.linalg.norm(c - kink, axis=1)))
    return kink, bisector, j


def _tidy(sub, child, border, tick=None, cores=None):
    """The largest connected piece of `child`; pieces of the rest cut off from the border
    join the child. None when nothing sensible is left on either side. `cores`: for
    _components (a search of 0.3 s at 2M faces)."""
    if child.sum() < 3 or (~child).sum() < 3:
        return None
    comp = _components(sub, child, tick, cores)
    sizes = np.bincount(comp[child])
    keep = comp == int(np.argmax(sizes))
    keep &= child
    rest = ~keep
    (tick or no_tick)()
    comp = _components(sub, rest, tick, cores)
    anchored = np.zeros(int(comp.max()) + 1, bool)
    anchored[comp[rest & border]] = True
    keep |= rest & ~anchored[comp]
    (tick or no_tick)()
    if keep.all() or keep.sum() < 3 or not (~keep & border).any():
        return None
    return keep


def _components(sub, mask, tick=None, cores=None):
    """Component of every face within the faces of `mask` (faces outside: their own).
    Component numbers depend on the partition alone (numbered by their lowest face), so
    the graph of the entries within the mask, both ways, gives them: in linear passes,
    with a tick between; with `cores`, the search (which holds the GIL) in a worker."""
    tick = tick or no_tick
    keep = entries_within(sub, mask, tick)
    tick()
    ones = np.ones(np.count_nonzero(keep))
    tick()
    g = kept_entries(sub, keep, data=ones, tick=tick)
    del keep
    tick()
    if cores is not None:
        return cores.start(csgraph.connected_components, g, directed=False,
                           size=g.shape[0]).result()[1]
    return csgraph.connected_components(g, directed=False)[1]


def _salient_children(surface, leaves, sub, idx, border, profile, salient_parts):
    """The node's own salient parts, as face masks over all faces."""
    comp = csgraph.connected_components(sub, directed=False)[1]
    main = comp == np.argmax(np.bincount(comp))
    if main.sum() < 20:
        return []
    piece = idx[main]
    surface.tick()
    sub_labels = np.asarray(salient_parts(piece))
    surface.tick()
    k = int(sub_labels.max()) if len(sub_labels) else 0
    if k == 0:
        return []
    node_area = surface.area[idx].sum()
    speck = MIN_SUBPART_MESH_SHARE * 4 * np.pi * surface.scale ** 2  # the mesh's area
    widest = float(profile.perimeter.max()) if profile is not None else np.inf
    in_piece = np.full(len(leaves), -1, np.int64)
    in_piece[piece] = sub_labels
    length = surface.edge_length
    la, lb = surface.across(in_piece)
    children = []
    for j in range(1, k + 1):
        surface.tick()
        mask = in_piece == j
        if (mask & border).any():
            continue  # where the node itself sticks out of its parent
        if surface.area[mask].sum() < max(MIN_SUBPART_SHARE * node_area, speck):
            continue
        neck = length[(la == j) != (lb == j)].sum()
        if neck >= SUBPART_NECK_RATIO * widest:
            continue  # cut off by a whole cross-section: the node's own tip
        children.append(mask)
    # Siblings by decreasing area (ties by face count), as level 1 numbers its parts.
    children.sort(key=lambda mk: (-round(float(surface.area[mk].sum()), 12), -int(mk.sum())))
    return [(mask, "sub-part") for mask in children]


# --- joints ---------------------------------------------------------------------------------

def _joint(surface, leaves, parent, node, kind):
    """The ring between `node`'s subtree and its parent's own faces (or, if they do not
    touch, anything outside the subtree)."""
    inside = subtree_mask(leaves, parent, node)
    outside = leaves == parent[node]
    inside_a, inside_b = surface.across(inside)
    outside_a, outside_b = surface.across(outside)
    ring = (inside_a & outside_b) | (inside_b & outside_a)
    del outside_a, outside_b
    if not ring.any():
        ring = inside_a != inside_b
    del inside_a, inside_b
    surface.tick()
    area = surface.area[inside]
    node_centre = (area @ surface.centroid[inside]) / max(area.sum(), 1e-300)
    if not ring.any():
        return Joint(int(node), int(parent[node]), node_centre, np.zeros(3), 0.0, kind)
    w = surface.edge_length[ring]
    w = w / w.sum() if w.sum() > 0 else np.full(len(w), 1.0 / len(w))
    mid = surface.edge_mid[ring]
    centre = w @ mid
    rel = mid - centre
    radius = float(w @ np.linalg.norm(rel, axis=1))
    _, axes = np.linalg.eigh((rel * w[:, None]).T @ rel)
    normal = axes[:, 0]
    toward = node_centre - centre
    if normal @ toward < 0:
        normal = -normal
    if len(mid) < 3 or not np.isfinite(normal).all():
        norm = np.linalg.norm(toward)
        normal = toward / norm if norm > 0 else np.zeros(3)
    return Joint(int(node), int(parent[node]), centre, normal, radius, kind)
