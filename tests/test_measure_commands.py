"""`bench validate` and `bench overhead` on the experiments' machinery: their protocols hold."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from pymoo.optimize import minimize

import algorithms
import problems
from benchmark.cli import main
from benchmark.measure.validation import REFERENCE_PROTOCOL, default_algorithms, validate


def test_validate_is_the_reference_protocol_computed_independently() -> None:
    """Raw pymoo seeds 1..N and the hypervolume of the reported front, recomputed here with
    pymoo alone, in one process and with two worker processes."""
    got = validate(["nsga2", "mopso"], ["zdt1"], seeds=2, budget=600, pop_size=20)
    parallel = validate(["nsga2", "mopso"], ["zdt1"], seeds=2, budget=600, pop_size=20, jobs=2)
    assert parallel == got
    from moocore import hypervolume

    for name in ("nsga2", "mopso"):
        expected = []
        for seed in (1, 2):
            res = minimize(
                problems.get_problem("zdt1"),
                algorithms.create(name, pop_size=20),
                ("n_eval", 600),
                seed=seed,
            )
            f = np.atleast_2d(res.F)
            f = f[(f < 1.1).all(axis=1)]
            expected.append(float(hypervolume(f, ref=[1.1, 1.1])) if len(f) else 0.0)
        assert got[(name, "zdt1")] == pytest.approx(expected, abs=1e-12)


def test_validate_command_and_its_defaults(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert "mopso-paper" not in default_algorithms() and "mopso" in default_algorithms()
    assert (REFERENCE_PROTOCOL.budget, REFERENCE_PROTOCOL.seeds) == (25_000, 10)
    table = tmp_path / "v.md"
    argv = ["validate", "--algo", "random", "--problem", "dtlz2", "--seeds", "2", "--budget",
            "200", "--pop", "20", "--markdown", str(table), "--quiet"]  # fmt: skip
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert out.strip() == table.read_text().strip()
    assert re.search(r"\| random \| \d\.\d{4} \(", out)
    assert main(["validate", "--algo", "nope", "--quiet"]) == 2
    assert "unknown algorithm 'nope'" in capsys.readouterr().err
    assert main(["validate", "--markdown", str(tmp_path), "--quiet"]) == 2


def test_validate_normalised_by_the_analytic_front(capsys: pytest.CaptureFixture[str]) -> None:
    """``normalise="front"`` divides by the front's range before the hypervolume: DTLZ1's front
    spans [0, 0.5]^3, so the reported front is doubled; recomputed here with pymoo alone."""
    from moocore import hypervolume

    got = validate(["random"], ["dtlz1"], seeds=1, budget=300, pop_size=30, normalise="front")
    res = minimize(
        problems.get_problem("dtlz1"), algorithms.create("random", pop_size=30), ("n_eval", 300),
        seed=1,
    )  # fmt: skip
    f = np.atleast_2d(res.F) / 0.5
    f = f[(f < 1.1).all(axis=1)]
    expected = float(hypervolume(f, ref=[1.1] * 3)) if len(f) else 0.0
    assert got[("random", "dtlz1")] == pytest.approx([expected], abs=1e-12)
    with pytest.raises(ValueError, match="normalise='sideways' is not one of none, front"):
        validate(["random"], ["dtlz1"], seeds=1, budget=300, normalise="sideways")
    # a problem without an analytic front is refused before anything runs, naming it
    assert main(["validate", "--algo", "random", "--problem", "paper", "--normalise", "front",
                 "--quiet"]) == 2  # fmt: skip
    assert "problem 'paper' has no analytic front" in capsys.readouterr().err
    # the CLI's choices are the study's (kept apart so that the CLI stays light)
    from benchmark.measure.validation import NORMALISATIONS

    with pytest.raises(SystemExit) as exited:
        main(["validate", "--normalise", "sideways"])
    assert exited.value.code == 2
    listed = re.search(r"choose from (.*)\)", capsys.readouterr().err)
    assert listed and tuple(re.findall(r"'(\w+)'", listed.group(1))) == NORMALISATIONS


def test_smpso_validation_rows_carry_jmetalpy_beside_smpso() -> None:
    from benchmark.measure.validation import JMETALPY_SMPSO, markdown_table, published_rows

    assert published_rows(["smpso"], ["zdt4"], "none") == {}
    assert published_rows(["nsga2"], ["zdt4"], "front") == {}
    rows = published_rows(["smpso", "mopso"], ["zdt4", "dtlz2"], "front")
    assert rows == {"jMetalPy 1.10.0 SMPSO": {"zdt4": JMETALPY_SMPSO["zdt4"],
                                              "dtlz2": JMETALPY_SMPSO["dtlz2"]}}  # fmt: skip
    table = markdown_table({("smpso", "zdt4"): [0.5, 0.7, 0.9]}, ["zdt4"], rows)
    lines = table.splitlines()
    assert lines[2].startswith("| smpso | 0.7000 (2.0e-01)")
    med = float(np.median(JMETALPY_SMPSO["zdt4"]))
    assert lines[3].startswith(f"| jMetalPy 1.10.0 SMPSO | {med:.4f} (")


def test_overhead_splits_iterations_into_evaluation_and_own_work(
    capsys: pytest.CaptureFixture[str],
) -> None:
    from studies.cli import main as studies_main

    assert studies_main(["overhead-paper", "--iterations", "2"]) == 0
    out = capsys.readouterr().out
    assert "on paper, 2 iterations" in out
    ms = [float(v) for v in re.findall(r"([\d.]+) ms", out)]
    assert len(ms) >= 6 and all(v > 0 for v in ms[:3])


def test_perf_reports_every_path_and_their_bitwise_agreement(tmp_path: Path, capsys) -> None:
    import json

    from problems.planning import simd
    from studies.cli import main as studies_main

    out = tmp_path / "perf.json"
    args = ["perf", "--steps", "24", "--pop", "37", "--repeats", "1", "--numpy-pop", "10"]
    assert studies_main([*args, "--json", str(out)]) == 0
    report = json.loads(out.read_text())
    names = {4: "avx2x4", 8: "avx512x8"}
    expected = ["scalar", *(names[w] for w in simd.cpu_lane_widths()), "vm"]
    assert [p["path"] for p in report["paths"]] == expected
    assert report["default_path"] == expected[1 if len(expected) > 2 else 0]
    assert all(p["identical_rows"] == 37 and p["per_s"] > 0 for p in report["paths"])
    assert report["numpy_population"] == 10 and report["numpy_per_s"] > 0
    printed = capsys.readouterr().out
    assert printed.count("bit-identical") == len(expected)
    assert re.search(r"default path: \w+", printed)


def test_perf_on_the_panda_says_where_the_time_goes(capsys) -> None:
    args = ["perf", "--problem", "panda", "--steps", "24", "--pop", "16", "--repeats", "1"]
    assert main(args) == 0
    printed = capsys.readouterr().out
    assert "problem panda" in printed
    assert "NumPy: not run" in printed  # bench perf has no NumPy rollout; the studies' perf has
    shares = dict(re.findall(r"(clearance|RNEA and costs|forward kinematics) (\d+)%", printed))
    assert set(shares) == {"clearance", "RNEA and costs", "forward kinematics"}
    assert all(0 < int(v) < 100 for v in shares.values())


def test_perf_suite_measures_one_instance_per_family_beside_the_baseline(tmp_path, capsys):
    import json

    from problems import SuiteMember, register_suite

    members = [
        SuiteMember("paper", {"n_steps": 24}, "paper/short/easy/0"),
        SuiteMember("paper", {"n_steps": 30}, "paper/short/easy/1"),  # same family: left out
        SuiteMember("panda", {"n_steps": 24}, "panda/short/easy/0"),
    ]
    register_suite("test-perf-suite", members, replace=True)
    out = tmp_path / "rates.json"
    args = ["perf", "--suite", "test-perf-suite", "--pop", "9", "--repeats", "1"]
    assert main([*args, "--json", str(out)]) == 0
    rates = json.loads(out.read_text())
    assert [r["label"] for r in rates] == ["paper", "paper/short/easy/0", "panda/short/easy/0"]
    assert all(r["per_s"] > 0 and r["per_s_1thread"] > 0 for r in rates)
    assert rates[1]["signature"] != rates[2]["signature"]  # two arms, two libraries
    printed = capsys.readouterr().out
    assert "| panda/short/easy/0 |" in printed and "vs paper" in printed
    assert main(["perf", "--suite", "zdt"]) == 2  # no robot instances: one line, exit 2
