"""Closed-loop harness: the C simulator of Sec. 6, its scenarios, baselines, metrics, figures.

Entry point: ``python -m harness {sim,figures,run,golden}`` (see :mod:`harness.__main__`).
"""
