"""Collision geometry primitives attached to objects and obstacles.

Each entry is exactly one primitive, placed by its inline pose relative to the body frame:

- ``box: [sx, sy, sz]`` full side lengths (m), centred on the pose;
- ``sphere: r`` radius (m);
- ``cylinder: [r, length]`` radius and full length along the local z axis (m);
- ``capsule: [r, length]`` a cylinder of that radius and length with hemispherical caps;
- ``mesh: {file, scale}`` a mesh file (STL, OBJ, DAE) relative to the task file.
"""

from __future__ import annotations

from typing import Annotated

from pydantic import Field, model_validator

from .common import PoseFields, PositiveFloat, Strict

Positive3 = Annotated[list[PositiveFloat], Field(min_length=3, max_length=3)]
Positive2 = Annotated[list[PositiveFloat], Field(min_length=2, max_length=2)]

PRIMITIVES = ("box", "sphere", "cylinder", "capsule", "mesh")


class Mesh(Strict):
    """A mesh file, relative to the task file, with a per-axis scale."""

    file: str = Field(min_length=1, description="Path of an STL/OBJ/DAE file.")
    scale: Positive3 = Field(default_factory=lambda: [1.0, 1.0, 1.0])


class Geometry(PoseFields):
    """One collision primitive with its pose in the owning body's frame."""

    box: Positive3 | None = Field(default=None, description="Full side lengths (m).")
    sphere: PositiveFloat | None = Field(default=None, description="Radius (m).")
    cylinder: Positive2 | None = Field(default=None, description="[radius, length] (m), along z.")
    capsule: Positive2 | None = Field(default=None, description="[radius, length] (m), along z.")
    mesh: Mesh | None = None

    @model_validator(mode="after")
    def _exactly_one(self) -> Geometry:
        given = [k for k in PRIMITIVES if getattr(self, k) is not None]
        if len(given) != 1:
            what = "none" if not given else ", ".join(given)
            raise ValueError(
                f"a geometry entry needs exactly one of {', '.join(PRIMITIVES)} (got {what})"
            )
        return self

    @property
    def kind(self) -> str:
        return next(k for k in PRIMITIVES if getattr(self, k) is not None)
