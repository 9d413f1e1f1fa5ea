"""The controller's revision: which controller produced a data set.

A data set of offline transitions is only as good as the controllers that made it: the same
task, seeds and actions give other transitions when a controller's q̈ changes (session 7's
fixed-row fix turned a braking box into one set down). ``CONTROLLER_REVISION`` is part of a
data set's identity (``learn/data/generate.identity``), so a data set made by an older
controller is refused on resume instead of being extended or trained on silently.

Bump it with every intended change of the controllers' results, Python and C core alike —
the changes that re-record ``tests/control/data/controller_reference.npz`` and those that do
not move it (``tests/control/test_revision.py`` holds the reference's digest per revision, so
a re-recorded reference without a bump fails).

Revisions:

1. The controller of commit c7eb7fc: braking spell after a failed main QP, hard position
   inequalities fixed by the equality rows left free. Data sets made before it have no
   ``controller`` entry.
2. Configuration targets reach unbounded angles (continuous joints, a free base yaw) the
   short way round, modulo 2π (``targets.config_error``); the reference did not move.
3. The equality governor (``blocks/equality_governor.py``): rows that slow the motion
   whose velocity products σ's equalities must cancel; the reference did not move (no
   reference step needs them).
4. Each collision pair is the pair it names in a world joined from several robot URDFs
   (``collision.CollisionRows`` clears the pairs pinocchio's appendModel leaves): before,
   one pair id stood for up to 69 geometry pairs, and on dual the two arms were never
   checked against each other. Worlds of one robot URDF (lever, delta, pr2) check the same
   pairs as in revision 3, so their results did not move; the reference did not move.
"""

from __future__ import annotations

CONTROLLER_REVISION = 4
