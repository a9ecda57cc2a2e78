"""The ``bench`` command line answers at once: its parser and help import none of the stack.

Speed is measured and reported (see the report), not asserted; what is asserted is the cause
of slowness, an import of the heavy libraries before the arguments are parsed.
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: the libraries that make an import slow (seconds together): none is needed to parse arguments
HEAVY = ("casadi", "matplotlib", "dask", "distributed", "pandas", "pymoo", "numpy")

_PARSE = """
import json, sys
from benchmark.cli import app
argv = json.loads(sys.argv[1])
try:
    app.main(argv)
except SystemExit:
    pass
heavy = json.loads(sys.argv[2])
print(json.dumps(sorted({h for h in heavy for m in sys.modules if m == h or m.startswith(h + ".")})))
"""


def _heavy_imports(argv: list[str], heavy: tuple[str, ...] = HEAVY) -> list[str]:
    """The modules of ``heavy`` (packages with their submodules) that ``bench ARGV`` imports
    in a fresh interpreter."""
    out = subprocess.run(
        [sys.executable, "-c", _PARSE, json.dumps(argv), json.dumps(heavy)],
        capture_output=True,
        text=True,
        check=True,
        timeout=300,
    )
    return list(json.loads(out.stdout.strip().splitlines()[-1]))


@pytest.mark.parametrize(
    "argv",
    [
        ["--help"],
        [],
        ["run", "--help"],
        ["calibrate", "--help"],
        ["report", "--help"],
        ["plot", "--help"],
        ["run", "--seeds", "x"],  # an argument error
        ["nonsense"],
    ],
    ids=" ".join,
)
def test_help_and_argument_errors_import_none_of_the_stack(argv: list[str]) -> None:
    assert _heavy_imports(argv) == []


#: what listing the registries does not need: registering an entry reads its factory's
#: signature and declarations, and the libraries load when an entry is built. (numpy and
#: pymoo.core still load: the registries' modules import pymoo's base classes.)
NOT_FOR_LISTING = (
    "casadi",
    "yourdfpy",
    "trimesh",
    "networkx",
    "numba",
    "scipy.optimize",
    "scipy.spatial",
    "pymoo.algorithms",
    "pymoo.problems",
    "matplotlib",
    "pandas",
    "dask",
    "distributed",
)


@pytest.mark.parametrize("argv", [["list"], ["list", "-v"]], ids=" ".join)
def test_list_imports_no_library_an_entry_needs_only_when_built(argv: list[str]) -> None:
    assert _heavy_imports(argv, NOT_FOR_LISTING) == []


def _printed(code: str) -> list[str]:
    """The words ``code`` prints in a fresh interpreter."""
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True, timeout=300
    )
    return out.stdout.split()


def test_an_entry_imports_its_libraries_when_built() -> None:
    code = (
        "import sys, algorithms, problems\n"
        "before = any(m in sys.modules for m in ('pymoo.algorithms.moo.nsga2', 'algorithms.native.nsga2', 'pymoo.problems'))\n"
        "alg, prob = algorithms.create('nsga2', pop_size=10), problems.get_problem('zdt1')\n"
        "from algorithms import MOPSO\n"
        "print(before, type(alg).__module__, type(prob).__module__, MOPSO.__module__)"
    )
    assert _printed(code) == [
        "False",
        "algorithms.native.nsga2",
        "problems._suite_problems",
        "algorithms.mopso.algorithm",
    ]


def test_import_benchmark_is_light_and_its_public_names_load_on_use() -> None:
    code = (
        "import sys, benchmark\n"
        "light = 'pandas' not in sys.modules and 'pymoo' not in sys.modules\n"
        "from benchmark import ConfigError, Experiment, open_results\n"
        "print(light, ConfigError.__module__, Experiment.__name__, callable(open_results),\n"
        "      sorted(benchmark.__all__) == sorted(set(dir(benchmark)) & set(benchmark.__all__)))"
    )
    assert _printed(code) == [
        "True",
        "benchmark.experiments.options",
        "Experiment",
        "True",
        "True",
    ]


def test_unknown_public_name_is_an_attribute_error() -> None:
    import benchmark

    with pytest.raises(AttributeError, match="no attribute 'Experimnt'"):
        benchmark.Experimnt  # noqa: B018


def test_input_errors_are_one_line_and_bugs_keep_their_traceback(capsys) -> None:
    from benchmark.cli import main
    from benchmark.cli._common import is_input_error
    from benchmark.experiments.options import ConfigError
    from benchmark.plugins import PluginError
    from benchmark.store import StoreError

    for error in (ConfigError("x"), PluginError("x"), StoreError("x")):
        assert is_input_error(error)
    assert not is_input_error(RuntimeError("a bug"))
    assert main(["run", "--budget", "0", "--seeds", "1"]) == 2
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("bench: error: budget=0 is out of range")


def test_every_command_has_its_arguments_in_the_full_parser(capsys) -> None:
    """``build_parser()`` without ``only`` (for documentation tools) adds every command's
    arguments; ``main`` adds only those of the command it runs."""
    from benchmark.cli.app import build_parser

    for command, flag in (("run", "--budget"), ("validate", "--normalise"), ("list", "--verbose")):
        with pytest.raises(SystemExit):
            build_parser().parse_args([command, "--help"])
        assert flag in capsys.readouterr().out
    with pytest.raises(SystemExit):
        build_parser(only="list").parse_args(["run", "--budget", "3"])
    assert "unrecognized arguments: --budget 3" in capsys.readouterr().err


@pytest.mark.parametrize("argv", [["run", "--budget", "0"], ["run", "--pop", "1"]], ids=" ".join)
def test_a_flag_that_breaks_its_declared_rule_is_refused_before_the_stack_loads(
    argv: list[str],
) -> None:
    # the rule is checked from the declaration (algorithms.core: pymoo's base classes load),
    # before the registries' problems, the evaluators or the campaign engine
    assert _heavy_imports(argv, NOT_FOR_LISTING) == []
    done = subprocess.run(
        [sys.executable, "-m", "benchmark.cli", *argv], capture_output=True, text=True, timeout=300
    )
    assert done.returncode == 2
    assert done.stderr.startswith(f"bench: error: {argv[1][2:]}=")
    assert "out of range; it must be an integer in [" in done.stderr
