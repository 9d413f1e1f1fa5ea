"""SB3 ``Logger`` construction: CSV always (with a folder), TensorBoard when installed.

TensorBoard is optional: SB3's ``TensorBoardOutputFormat`` needs the ``tensorboard`` package
(through ``torch.utils.tensorboard``), which is not a dependency of reactdsl.
"""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

from stable_baselines3.common.logger import HumanOutputFormat, KVWriter, Logger, make_output_format


def tensorboard_available() -> bool:
    """Whether the ``tensorboard`` package can be imported."""
    return importlib.util.find_spec("tensorboard") is not None


def make_logger(
    folder: str | os.PathLike[str] | None,
    *,
    tensorboard: bool | None = None,
    stdout: bool = False,
    suffix: str = "",
) -> Logger:
    """An SB3 ``Logger`` writing ``progress{suffix}.csv`` (and TensorBoard events) to ``folder``.

    :param folder: log folder; ``None`` gives a logger without outputs (``record`` is a no-op
        apart from bookkeeping), which still satisfies SB3's need for a logger in ``train()``.
    :param tensorboard: ``None`` = use it if installed; ``True`` raises if it is not installed.
    :param stdout: also print SB3's key/value table at every dump.
    :param suffix: appended to the CSV file name, so that a resumed run does not truncate the
        first run's CSV (SB3 opens it with mode ``"w"``).
    """
    if tensorboard is None:
        tensorboard = tensorboard_available()
    elif tensorboard and not tensorboard_available():
        raise RuntimeError("TensorBoard logging requested but `tensorboard` is not installed")
    formats: list[KVWriter] = []
    if stdout:
        formats.append(HumanOutputFormat(sys.stdout))
    if folder is None:
        return Logger(folder=None, output_formats=formats)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    formats.append(make_output_format("csv", str(folder), suffix))
    if tensorboard:
        formats.append(make_output_format("tensorboard", str(folder)))
    return Logger(folder=str(folder), output_formats=formats)
