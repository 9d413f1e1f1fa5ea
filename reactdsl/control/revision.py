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
5. A held object and the supports of its placements are checked with a contact allowance
   (``CollisionPlan.touch``, ``collision.CONTACT_ALLOWANCE``) instead of not at all: before,
   a carried part could pass through a table on its way (dual: the cube 23–43 mm into the
   right table, in successful episodes too). Reaches the worlds with such pairs (dual,
   delta); lever and pr2 have none.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

CONTROLLER_REVISION = 5


def _joined_urdfs(world: Any) -> bool:
    """Revision 4's reach: the assembled geometry holds collision pairs (appendModel's)."""
    return len(world.geometry.collisionPairs) > 0


def _touch_pairs(world: Any) -> bool:
    """Revision 5's reach: some mode holds an object that has a placement with supports."""
    from ..graph.collision_pairs import collision_plan
    from ..graph.modes import expand
    plan = collision_plan(world)
    return any(plan.touch(world, m) for m in expand(world.task).modes)


_REACH: dict[int, Callable[[Any], bool]] = {4: _joined_urdfs, 5: _touch_pairs}
"""Revisions whose change touches only the worlds their predicate is true of (the others:
every world)."""


def same_results(revision: object, world: Any) -> bool:
    """Whether results made at controller ``revision`` are what this revision gives on
    ``world`` (an assembled ``World``): the same revision, or an older one where each
    change since then has a reach that leaves this world out. A missing or unknown
    revision is never the same."""
    if not isinstance(revision, int) or isinstance(revision, bool) \
            or not 1 <= revision <= CONTROLLER_REVISION:
        return False
    return all(r in _REACH and not _REACH[r](world)
               for r in range(revision + 1, CONTROLLER_REVISION + 1))
