"""Scripted verification suites (core: no Drake): a YAML suite in, rows and a JSON and HTML report out.

- :func:`~.spec.load_suite` -> :class:`~.spec.SuiteSpec` with its runs expanded (each with its
  own seed), every value, input file and run's work checked (:mod:`~.checks`);
- :class:`~.runner.SuiteSession` (or :func:`~.runner.run_suite`): local worker processes or a Dask
  cluster (:mod:`~.executors`), ``results.jsonl`` as runs finish, resumable, in a folder the
  suite owns (:mod:`~.folder`);
- :func:`~.media.make_media`: the worst runs repeated with media on, on the same workers;
- :func:`~.report.build_report`: ``report.json`` and ``report.html``.

The run itself (plan, planar check) is :func:`drakegrasp.sim.suite_run.run_one`.
"""
