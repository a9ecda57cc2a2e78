"""Project-wide building blocks with no domain knowledge, which ``problems/`` and
``benchmark/`` build on.

They live here because of the layering: ``problems/`` never imports ``benchmark/``, and
``algorithms/`` never imports ``problems/`` (that would drag the robot code in), so the one
package every layer may import is ``algorithms/``. Nothing in this subpackage knows about
optimisers, problems or indicators, and it imports nothing from pymoo; importing it still runs
``algorithms/__init__.py`` (which registers the built-in optimisers), as Python imports a
subpackage's parents first.

* :mod:`algorithms.core.registry`: the name → entry registry type shared by the problems, the
  optimisers and the indicators.
* :mod:`algorithms.core.options`: options declared once on the fields of frozen configuration
  dataclasses (rule, default, help), with the one check that validates them.
"""
