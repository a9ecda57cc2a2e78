"""Analysis of stored runs: indicators, statistics and the report tables."""
