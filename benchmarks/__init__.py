"""Benchmarks: each ``bench_*.py`` has ``main()``; figures are ratios to an in-run baseline."""
