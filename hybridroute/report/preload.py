"""Imported once by the forkserver of :mod:`hybridroute.report.runner`, so that every worker it forks
starts with these modules loaded (about a second of imports per worker otherwise)."""

from __future__ import annotations

import importlib

import hybridroute.analysis.simulate  # noqa: F401
import hybridroute.checks  # noqa: F401
import hybridroute.report.worker  # noqa: F401

try:  # the optional plot extra; without it the report says so (hybridroute.report.figures)
    matplotlib = importlib.import_module("matplotlib")
    matplotlib.use("Agg")  # before pyplot: a forkserver has no display
    importlib.import_module("matplotlib.pyplot")
    importlib.import_module("hybridroute.plots")
except ImportError:
    pass
