"""The random draws of a swarm step, as both kernels of :mod:`.swarm_step` take them.

A step draws, in this order, ``u`` (the leader's random move), then ``r1``
``(n, 2)`` and ``r2`` ``(n, 2)`` (Eq. 5.4), as :func:`swarmpath.swarm.table.table_step`
does. A robot's four numbers are reached by jumping ahead: the one-thread kernel
draws ``r2`` beside ``r1``, robot by robot, from a second stream that starts
``2 * n`` draws later, and each thread of the threaded kernel jumps to its own
robots in both streams.

The kernels' generator ``rs`` is one of two kinds, told apart by its dtype:

* uint64 ``(4,)``: a PCG64 state (:class:`.rng.RngLink`), stepped inline and
  jumped in ``O(log delta)`` (:func:`.rng.pcg_advance`), written back at the end;
* float64 ``(m,)``: the next ``m`` draws of any other generator, drawn before
  the call (``Generator.random(m)`` is the same stream as ``m`` single draws);
  its state in a kernel is ``(draws, index)`` and a jump moves the index. The
  caller puts the generator where the steps run left it (see
  :meth:`swarmpath.swarm.fast.FastSwarm.advance`).

So the kernels never hold a numpy ``Generator``, which lets them compile
without reference counting (see :mod:`.swarm_step`). The functions here are
``@overload``\\ s compiled apart and inlined by LLVM: numba's inlining of an
overload into a kernel (``inline="always"``) runs a dead-code pass over the
whole kernel whose alias analysis depends on the order of the blocks and
misses arrays taken from a copied named tuple; it dropped the stores of an
inlined helper (the leader's move) in the threaded kernel.
"""

from __future__ import annotations

from numba import njit, types
from numba.extending import overload

from .rng import rng_at, rng_draw, rng_load, rng_save, rng_skip, rng_words


def _is_pcg(rs) -> bool:
    return isinstance(rs, types.Array) and rs.dtype == types.uint64


def _is_state(st) -> bool:
    return isinstance(st, types.UniTuple)


def gen_load(rs):  # pragma: no cover - compiled overload below
    """The generator state a kernel carries for ``rs``: a PCG64 state tuple, or ``(draws, 0)``."""
    raise NotImplementedError


def gen_draw(st):  # pragma: no cover
    """``(st, u)``: the next uniform double in [0, 1) and the generator after it."""
    raise NotImplementedError


def gen_skip(st, delta):  # pragma: no cover
    """The generator ``delta`` draws after ``st``."""
    raise NotImplementedError


def gen_words(st):  # pragma: no cover
    """``(hi, lo)`` int64: ``st`` as two words (PCG64: its state; drawn numbers: the index, 0)."""
    raise NotImplementedError


def gen_at(st, hi, lo):  # pragma: no cover
    """The generator of the words ``(hi, lo)`` (of :func:`gen_words`), the stream of ``st``."""
    raise NotImplementedError


def gen_save(st, rs):  # pragma: no cover
    """Write a PCG64 state ``st`` back into ``rs`` (nothing for drawn numbers)."""
    raise NotImplementedError


@overload(gen_load)
def _gen_load(rs):
    if _is_pcg(rs):
        return lambda rs: rng_load(rs)
    return lambda rs: (rs, 0)


@overload(gen_draw)
def _gen_draw(st):
    if _is_state(st):
        return lambda st: rng_draw(st)
    return lambda st: ((st[0], st[1] + 1), st[0][st[1]])


@overload(gen_skip)
def _gen_skip(st, delta):
    if _is_state(st):
        return lambda st, delta: rng_skip(st, delta)
    return lambda st, delta: (st[0], st[1] + delta)


@overload(gen_words)
def _gen_words(st):
    if _is_state(st):
        return lambda st: rng_words(st)
    return lambda st: (st[1], 0)


@overload(gen_at)
def _gen_at(st, hi, lo):
    if _is_state(st):
        return lambda st, hi, lo: rng_at(st, hi, lo)
    return lambda st, hi, lo: (st[0], hi)


@overload(gen_save)
def _gen_save(st, rs):
    if _is_state(st):
        return lambda st, rs: rng_save(st, rs)
    return lambda st, rs: None


@njit(cache=True, nogil=True, inline="always")
def draw_ahead(st, ahead):
    """The step's first draw, ``u`` for the leader, then a jump of ``ahead`` draws.

    Returns ``(st, u, base)``: the generator after the jump, ``u``, and the
    generator after ``u``, where ``r1`` starts (``r2`` starts ``2 * n`` draws
    later, for ``n`` robots).
    """
    st, u = gen_draw(st)
    return gen_skip(st, ahead), u, st


@njit(cache=True, nogil=True, inline="always")
def robot_draws(sa, sb):
    """A robot's ``r1`` ``(a0, a1)``, the next two draws of ``sa``, and ``r2`` ``(b0, b1)``,
    the next two of ``sb``. Returns ``(sa, sb, a0, a1, b0, b1)``."""
    sa, a0 = gen_draw(sa)
    sa, a1 = gen_draw(sa)
    sb, b0 = gen_draw(sb)
    sb, b1 = gen_draw(sb)
    return sa, sb, a0, a1, b0, b1
