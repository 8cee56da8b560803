"""Benchmarks of bundledna against LaPy 1.7 (``python -m experiments.bench``, ``make bench``).

Every timed run is a fresh subprocess (:mod:`experiments.bench.worker`) with
``OPENBLAS_NUM_THREADS=1``; its whole-process wall time and peak RSS come from ``os.wait4``
and the worker's own VmHWM, the same way for both tools. Results: ``bench/results.json``,
``bench/results.md`` and PNG plots in ``bench/``.
"""
