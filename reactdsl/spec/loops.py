"""Loop closures of closed kinematic chains (delta robots, parallel grippers).

``point``: the origins of frames a and b coincide (3 equalities, m).
``frame``: a and b coincide in position and orientation (6 equalities).
Closures hold in every mode.
"""

from __future__ import annotations

from typing import Literal

from .common import Name, Ref, Strict


class Loop(Strict):
    name: Name | None = None
    a: Ref
    b: Ref
    type: Literal["point", "frame"] = "point"
