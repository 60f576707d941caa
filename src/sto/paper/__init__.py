"""The paper's cases and figures: ``catalog`` (one list of figures), ``published`` (the
printed values), ``cases`` and ``fig15`` (solving them), ``crosscheck`` (collocation
against STO), ``figures`` (one plotting function per figure) and ``report`` (REPORT.md).
Pure functions of tables and records; files are read and written by :mod:`sto.cli`.
"""
