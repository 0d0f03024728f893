"""Tasks for the dask tests that kill the worker process running them (imported by the test's workers)."""

from __future__ import annotations

import os

import numpy as np

from symspiral.core.batch import _chunk_job


def _is_victim(chunk, options) -> bool:
    victim = np.asarray(options["victim"])
    return any(p.shape == victim.shape and np.array_equal(p, victim) for p in chunk)


def dies_once(chunk, options):
    """Kills its worker the first time it meets the victim set (a marker file says it has), then solves."""
    options = dict(options)
    marker = options.pop("marker")
    victim = options.pop("victim")
    if _is_victim(chunk, {"victim": victim}) and not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(1)
    return _chunk_job(chunk, options)


def dies_always(chunk, options):
    """Kills its worker whenever its chunk holds the victim set."""
    options = dict(options)
    options.pop("marker", None)
    victim = options.pop("victim")
    if _is_victim(chunk, {"victim": victim}):
        os._exit(1)
    return _chunk_job(chunk, options)
