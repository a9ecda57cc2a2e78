"""Measurements a user runs on their own optimisers (``bench overhead``, ``validate``); those
of the problems (``bench perf``, ``calibrate``) are :mod:`problems.measure`'s. Each returns
figures; the commands print them."""
