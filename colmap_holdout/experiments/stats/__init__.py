"""Statistics over sweep tables (issue 5): correlation, meta-analysis, power, discrimination.

Each module holds pure functions of numbers; :mod:`.analysis` assembles them into the
``stats`` command's :class:`~colmap_holdout.io.result.Result`. statsmodels is an optional
extra (``colmap-holdout[stats]``) and is imported only where it is needed.
"""
