"""Anytime curves of stored runs: the hypervolume and the best objective values of each run's
archive at every checkpoint, as one long table (what the anytime figures draw)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..indicators import normalised_hypervolume, normalize
from ..store import StoredRun
from .report import algorithm_label, problem_label


def anytime_frames(runs: list[StoredRun], ideal: np.ndarray, nadir: np.ndarray) -> pd.DataFrame:
    """One row per (run, checkpoint): problem, algorithm, seed, n_eval, hv (of the feasible
    archive, normalised by ``ideal`` and ``nadir``, each (m,), as in the report) and the
    minimum of each objective in the archive, ``min_f0..`` (NaN while nothing is feasible)."""
    rows = []
    for run in runs:
        ck = run.checkpoints
        fcols = [c for c in ck.columns if c.startswith("f")]
        for (_, n_eval), block in ck.groupby(["checkpoint", "n_eval"], sort=True):
            f = block[fcols].to_numpy(dtype=float)
            f = f[~np.isnan(f).any(axis=1)]
            hv = normalised_hypervolume(normalize(f, ideal, nadir))
            mins = f.min(axis=0) if len(f) else np.full(len(fcols), np.nan)
            rows.append(
                {
                    "problem": problem_label(run),
                    "algorithm": algorithm_label(run),
                    "seed": run.config.seed_index,
                    "n_eval": int(n_eval),
                    "hv": hv,
                    **{f"min_{c}": v for c, v in zip(fcols, mins, strict=True)},
                }
            )
    return pd.DataFrame(rows)
