"""What a virtual test finds in the folder a study gives it: a finished run, a checkpoint, or nothing.

Room: experiments, shared by the studies that run each test in a folder of its own (the
oedometer's and the triaxial test's). Reads ``summary.json`` (the finished run's config) and
``checkpoint/state.json``; runs nothing. May touch :mod:`rockfill.config` and :mod:`rockfill.errors`.
"""

from __future__ import annotations

import json
from pathlib import Path

from rockfill.config import ConfigModel, config_changes
from rockfill.errors import InputError

__all__ = ["run_folder_state"]


def run_folder_state(folder, cfg: ConfigModel) -> str:
    """``"reused"`` (``folder`` holds the finished run of ``cfg``), ``"resumed"`` (it holds a
    checkpoint to carry on: the test itself refuses one of another config) or ``"ran"`` (nothing).

    A finished run of another config without a checkpoint is refused, naming the first field
    that differs: results are never overwritten silently. Where and how often files are written
    (the ``output`` section) is not part of the run.
    """
    folder = Path(folder)
    summary = folder / "summary.json"
    changed = []
    if summary.exists():
        changed = config_changes(json.loads(summary.read_text())["config"], cfg, ignore=("output",))
        if not changed:
            return "reused"
    if (folder / "checkpoint" / "state.json").exists():
        return "resumed"
    if changed:
        raise InputError(f"holds a finished run of another config (differs in {', '.join(changed)}) and no "
                         "checkpoint; delete the folder or choose another output folder", source=str(folder),
                         field=changed[0])
    return "ran"
