"""Studies over many runs, as presets of one engine (``engine``) and one tables module.

``sweep``, ``evaluation`` (ablate), ``experiments`` and ``resolution`` make run specs;
``report`` turns sweeps into a report.
"""
