"""Deprecated: the studies moved out of the product (``studies/`` in a checkout; the
measurements to :mod:`benchmark.measure`). Only :mod:`.comparison` forwards, for one release."""
