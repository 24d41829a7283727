"""Scripted verification suites (core: no Drake): a YAML suite in, rows and a JSON and HTML report out.

- :func:`~.spec.load_suite` -> :class:`~.spec.SuiteSpec` with its runs expanded (each with its
  own seed);
- :func:`~.runner.run_suite`: local worker processes or a Dask cluster, ``results.jsonl`` as runs
  finish, resumable;
- :func:`~.report.build_report`: ``report.json`` and ``report.html``.

The run itself (plan, planar check) is :func:`drakegrasp.sim.suite_run.run_one`.
"""
