"""Our MOPSO against known results (slow: ``pytest -m slow``).

Protocol of docs/reference-values.md: 25,000 evaluations, population/archive 100,
seeds 1..10, hypervolume of the final front at reference point (1.1, ...) in the objectives'
own scale. Bars from the issue: ZDT1 median >= 0.869 (pymoo NSGA-II 0.8697, jMetalPy SMPSO
0.8718, best 100-point set 0.8721); DTLZ2 median >= 0.74 (pymoo MOEA/D 0.7442).
"""

from __future__ import annotations

import numpy as np
import pytest

from benchmark.measure.validation import validate


@pytest.mark.slow
@pytest.mark.parametrize(
    ("algorithm", "problem", "bar"),
    [("mopso", "zdt1", 0.869), ("mopso-hv", "zdt1", 0.869), ("mopso-hv", "dtlz2", 0.74)],
)
def test_mopso_reaches_the_reference_hypervolume(algorithm: str, problem: str, bar: float) -> None:
    hv = validate([algorithm], [problem], seeds=10, budget=25_000, pop_size=100)[
        (algorithm, problem)
    ]
    assert np.median(hv) >= bar, hv


@pytest.mark.slow
def test_grid_repository_falls_short_on_dtlz2_for_the_documented_reason() -> None:
    """The grid-based repository (docs/spec.md §7) stalls on three objectives: one member per cube,
    so no pressure towards the front. Kept as a measured fact, not a bar."""
    hv = validate(["mopso"], ["dtlz2"], seeds=3, budget=25_000, pop_size=100)[("mopso", "dtlz2")]
    assert 0.5 < np.median(hv) < 0.65, hv
