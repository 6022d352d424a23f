"""Batch rendering: many scenes × views × sizes from job files, on one process or a Ray
cluster, each frame written once and atomically, resumable from its manifest.

`render_many(jobs, out_dir, workers=None, address=None)` is what ``vkrender batch`` runs.
The modules, in the order a batch flows through them: `jobs` (job files → shots with
stable names), `manifest` (what is already done), `pools` (where shots render: in-process
or Ray actors), `worker` (a worker's renderers and prepared scene), `driver` (writing the
files and the manifest).
"""

from __future__ import annotations

from .driver import BatchResult, render_many
from .jobs import Job, JobFileError, Shot
from .pools import BatchError

__all__ = ["BatchError", "BatchResult", "Job", "JobFileError", "Shot", "render_many"]
