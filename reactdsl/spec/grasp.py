"""Grasps: a gripper holding an object's handle at a fixed relative pose.

With gripper frame G(q) and handle frame H(q), the grasp constraint is
``G(q)⁻¹ H(q) = T_grasp`` (the inline pose). ``free_axis`` leaves the rotation about that
axis of the handle free (a cylinder or a valve wheel held around its axis).
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from .common import Name, PoseFields, Ref


class Grasp(PoseFields):
    """``gripper`` is 'robot/gripper', ``handle`` is 'object/handle'."""

    name: Name | None = Field(default=None, description="Defaults to 'gripper-handle' names.")
    gripper: str = Field(pattern=r"^[^/]+/[^/]+$", description="'robot/gripper'.")
    handle: str = Field(pattern=r"^[^/]+/[^/]+$", description="'object/handle'.")
    free_axis: Literal["x", "y", "z"] | None = None
    contacts: list[Ref] = Field(default_factory=list, description=(
        "Robot links ('robot/link') touching the object while it is held this way: no "
        "collision rows between them and the object in modes with this grasp."))

    @property
    def object(self) -> str:
        return self.handle.split("/", 1)[0]

    @property
    def label(self) -> str:
        """The grasp's name in modes: ``name`` or ``robot_gripper-object_handle``."""
        if self.name:
            return self.name
        return f"{self.gripper.replace('/', '_')}-{self.handle.replace('/', '_')}"
