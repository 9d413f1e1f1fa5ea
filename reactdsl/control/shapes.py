"""The controller's model of a body's geometry (``link_shapes="capsule"``, the default).

Meshes (coal BVH models, convex hulls) become conservative fitted capsules (``capsule_fit``);
primitive boxes get a swept-sphere radius of ``BOX_ROUNDING``; other primitives stay as
they are. Every replacement contains the shape it replaces, so a distance between two
models is a lower bound of the true one (m).
"""

from __future__ import annotations

import coal
import pinocchio as pin

from .capsule_fit import capsule_of

BOX_ROUNDING = 0.003
"""m: swept-sphere radius added to every primitive box of the controller's model (with
``link_shapes="capsule"``): conservative like the capsules of meshes (the model contains the
box), and its edges and corners are round, so the witness points and the normal of a
box–box pair move continuously. Measured on dual: a held cube's corner approaching a wall
went 2 mm below the margin, its predicted d̈ 0.43 m/s² against 0.09 realised."""


def capsule_model(geometry: coal.CollisionGeometry, placement: pin.SE3
                  ) -> tuple[coal.CollisionGeometry, pin.SE3]:
    """``(shape, placement)`` of the controller's model of a geometry placed at
    ``placement`` in its joint's frame."""
    if isinstance(geometry, coal.BVHModelBase | coal.ConvexBase):
        shape, local = capsule_of(geometry)
        return shape, placement * local
    if isinstance(geometry, coal.Box) and BOX_ROUNDING > 0:
        box = geometry.clone()
        box.setSweptSphereRadius(BOX_ROUNDING)
        return box, placement
    return geometry, placement
