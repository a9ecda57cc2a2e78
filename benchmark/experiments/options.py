"""What an experiment can be given, declared once, importable without the optimisers.

This module imports only the standard library, so the ``bench`` command line can show the
options of ``bench run`` (and catch :class:`ConfigError`) without importing the registries,
CasADi or pandas; :mod:`.config` validates against the registries.
"""

from __future__ import annotations


class ConfigError(ValueError):
    """Invalid experiment configuration (the message names the value and the fix)."""
