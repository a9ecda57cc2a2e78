"""Measurements a user runs on their own problems and optimisers (``bench perf``,
``calibrate``, ``overhead``, ``validate``): each returns figures; the commands print them."""
