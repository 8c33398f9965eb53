"""The path operators of a grid's dimension, chosen when a kernel compiles.

The GA's and SA's loops (:mod:`swarmpath.kernels.ga`, :mod:`swarmpath.kernels.sa`) are
written once over :func:`goal_length`, :func:`reroute` and :func:`crossover`; each
resolves, by the type of the scratch it is given, to the operator of
:mod:`swarmpath.kernels.path_moves` (a grid's :class:`~swarmpath.kernels.path_moves.Scratch`,
paths ``(k, 2)``) or of :mod:`swarmpath.kernels.flat_path_moves` (a volume's
:class:`~swarmpath.kernels.flat_path_moves.FlatScratch`, paths of flat padded cells). The choice
is made at compile time (``numba.extending.overload``): a loop compiles once a dimension
and calls the operator directly.
"""

from __future__ import annotations

from numba.extending import overload

from . import path_moves as _grid
from . import flat_path_moves as _flat


def _module(scr):
    """The operators' module of a scratch (a value, or its numba type)."""
    cls = getattr(scr, "instance_class", type(scr))
    return _flat if cls is _flat.FlatScratch else _grid


def goal_length(scr, path):
    """The length of ``path`` up to the goal (the dimension's ``goal_length``)."""
    return _module(scr).goal_length(scr, path)


def reroute(scr, rs, path, window, log_spans, margin, margin_per_step, noise, tidy_window, tries):
    """``path`` with one segment re-routed (the dimension's ``reroute``)."""
    return _module(scr).reroute(scr, rs, path, window, log_spans, margin, margin_per_step, noise, tidy_window, tries)


def crossover(scr, rs, a, b, tidy_window):
    """A child of paths ``a`` and ``b`` (the dimension's ``crossover``)."""
    return _module(scr).crossover(scr, rs, a, b, tidy_window)


@overload(goal_length, jit_options={"cache": True, "nogil": True})
def _goal_length(scr, path):
    f = _module(scr).goal_length
    return lambda scr, path: f(scr, path)


@overload(reroute, jit_options={"cache": True, "nogil": True})
def _reroute(scr, rs, path, window, log_spans, margin, margin_per_step, noise, tidy_window, tries):
    f = _module(scr).reroute

    def impl(scr, rs, path, window, log_spans, margin, margin_per_step, noise, tidy_window, tries):
        return f(scr, rs, path, window, log_spans, margin, margin_per_step, noise, tidy_window, tries)
    return impl


@overload(crossover, jit_options={"cache": True, "nogil": True})
def _crossover(scr, rs, a, b, tidy_window):
    f = _module(scr).crossover
    return lambda scr, rs, a, b, tidy_window: f(scr, rs, a, b, tidy_window)
