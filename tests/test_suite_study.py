"""The suite study's verdict per instance and per family, on summaries built from values whose
ranking is known by construction."""

import numpy as np
import pandas as pd
import pytest

from benchmark.analysis.statistics import summary_table
from studies.suite_study import family_table, instance_of, instance_verdicts


def _tidy(values: dict[str, dict[str, float]], seeds: int = 8) -> pd.DataFrame:
    """Per problem label and algorithm a centre; seeds spread it by ±0.01."""
    rng = np.random.default_rng(0)
    rows = []
    for problem, centres in values.items():
        for algorithm, centre in centres.items():
            for seed, v in enumerate(centre + rng.uniform(-0.01, 0.01, seeds)):
                rows.append((problem, algorithm, seed, "hv", float(v)))
    return pd.DataFrame(rows, columns=["problem", "algorithm", "seed", "indicator", "value"])


def _label(instance: str) -> str:
    return f'trajectory-v1[instance="{instance}"]'


def test_verdict_holds_only_where_a_generational_moea_leads_and_every_swarm_loses():
    tidy = _tidy(
        {
            _label("paper/pole/hard/0"): {"nsga2": 1.0, "smsemoa": 1.0, "mopso": 0.5, "moead": 0.7},
            _label("paper/pole/hard/1"): {"nsga2": 0.6, "smsemoa": 0.6, "mopso": 0.5, "moead": 0.9},
            _label("paper/pole/easy/0"): {"nsga2": 1.0, "smsemoa": 0.4, "mopso": 1.0, "moead": 0.7},
        }
    )
    summary = summary_table(tidy, {"hv": True})
    v = instance_verdicts(summary).set_index("instance")
    assert v.loc["paper/pole/hard/0", "verdict"] and v.loc["paper/pole/hard/0", "medians"]
    assert v.loc["paper/pole/hard/0", "not_separated"] == "nsga2, smsemoa"
    assert v.loc["paper/pole/hard/1", "best"] == "moead"
    assert not v.loc["paper/pole/hard/1", "verdict"]
    assert not v.loc["paper/pole/easy/0", "verdict"]  # the swarm ties with the best
    assert not v.loc["paper/pole/easy/0", "medians"]  # and beats smsemoa
    assert not v.loc["paper/pole/hard/1", "medians"]
    assert "mopso" in v.loc["paper/pole/easy/0", "not_separated"].split(", ")
    fam = family_table(v.reset_index()).set_index("tier")
    assert fam.loc["hard", "verdict"] == "1/2" and fam.loc["hard", "instances"] == 2
    assert fam.loc["easy", "verdict"] == "0/1"
    assert fam.loc["hard", "medians"] == "1/2"
    assert fam.loc["hard", "top"].startswith(("nsga2 ×1", "smsemoa ×1", "moead ×1"))


def test_bad_input_is_named():
    summary = summary_table(_tidy({"zdt1": {"nsga2": 1.0, "mopso": 0.5}}), {"hv": True})
    with pytest.raises(ValueError, match="alpha=2"):
        instance_verdicts(summary, alpha=2)
    with pytest.raises(ValueError, match="no 'igd_plus' rows"):
        instance_verdicts(summary, indicator="igd_plus")
    v = instance_verdicts(summary)
    assert v.loc[0, "instance"] == "zdt1" and v.loc[0, "arm"] == "" and v.loc[0, "verdict"]
    assert instance_of("zdt1") == "zdt1"
