"""Per-epoch progress hook of the offline training loop."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Protocol


@dataclass(frozen=True)
class EpochStats:
    """What one epoch over the data set produced.

    ``loss`` is the mean Huber TD loss over the epoch's mini-batches, ``mean_q`` the mean of
    Q_online(s, a) over the data set's (s, a) pairs as seen during the epoch (before each step),
    ``n_updates`` SB3's cumulative gradient-step counter after the epoch.
    """

    epoch: int  # 1-based: the number of epochs completed
    epochs: int
    loss: float
    mean_q: float
    n_updates: int
    seconds: float
    transitions: int

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


class EpochCallback(Protocol):
    """Called after every epoch (after the target update and the checkpoint).

    Return ``False`` to stop training after this epoch (as SB3 callbacks do); any other
    return value (including ``None``) continues.
    """

    def __call__(self, stats: EpochStats) -> bool | None: ...
