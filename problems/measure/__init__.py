"""Measurements of the problems themselves: the evaluators' throughput (``bench perf``) and a
scene's calibration figures (``bench calibrate``). They import only the problems."""
