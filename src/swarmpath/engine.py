"""Compiled kernels (numba, cached on disk): the fast swarm engine, the grid search and the fields.

Nothing here decides anything new: every kernel computes exactly what a plain
numpy function elsewhere in swarmpath computes, and a test says so.

* :class:`FastSwarm` steps the swarm as :func:`swarmpath.swarm.step` does,
  bit for bit: the same random draws in the same order (``u`` for the leader,
  then ``r1`` ``(n, 2)``, then ``r2`` ``(n, 2)``), the same floating point
  operations in the same order, the same tie-breaking and the same rounds of
  conflict resolution. A step is one pass over the robots: round 1 of the
  conflict resolution is fused with the velocity update, and each round claims
  target cells in the occupancy grid itself (``i - n - 2`` marks a cell claimed by
  robot ``i`` in this round; it is read as empty, as the round's snapshot
  says), so the lowest index wins a cell and a diagonal winner loses to a
  lower-index winner on the other diagonal of its 2 x 2 block, as in
  :func:`swarmpath.swarm._resolve`.
* Random numbers come from the caller's ``np.random.Generator``. For the
  default bit generator (PCG64) the generator is stepped inline (128-bit LCG,
  XSL-RR output, ``(x >> 11) * 2**-53``: numpy's own ``next_double``), and its
  state is written back; any other bit generator is called through numba's
  Generator support. Either way the stream and the generator's state after a
  run are those of the numpy reference.
* :func:`octile_search` and :func:`weighted_search` are Dijkstra's algorithm
  with a bucket queue of bucket width 1. Every edge costs at least 1, so a
  cell in the lowest non-empty bucket already has its final distance: no cell
  of the same bucket can improve it, and the bucket is settled in any order.
  Unweighted (octile) distances are kept exactly as counts ``(a, b)`` of
  straight and diagonal moves, ``d = a + b * sqrt 2`` rounded once: equal path
  lengths are equal floats, whatever the search order.
* :func:`ring_field` and :func:`geodesic_field` fuse the numpy field formulas
  of :mod:`swarmpath.field` into one pass (same values, bit for bit).

Threads never change a result. Swarms of :data:`PARALLEL_ROBOTS` robots or
more are stepped by :func:`swarm_steps` on one thread per core (at most two):
the robots are split between the threads, every robot's draws and decision are
its own, claims are an atomic minimum of the robot index on the target cell
(so the lowest index wins whatever the threads' order), and what depends on
the robots' order is merged by thread 0; the threads meet at a spin barrier
(:func:`barrier`). Smaller swarms run :func:`swarm_steps_serial`, the same
step fused for one thread. Large elementwise passes over grids are split by
rows between a small pool of Python threads (the kernels release the GIL);
both kinds of threads are plain Python threads, so forking is safe.
"""

from __future__ import annotations

import math
import os
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from contextlib import contextmanager

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic, overload

from .cells import MOVES, SQRT2
from .swarm import MOVE_COST

# --- random numbers: numpy's PCG64, inline ------------------------------------

_PCG_MULT = (2549297995355413924 << 64) + 4865540595714422341
_MASK64 = (1 << 64) - 1


@intrinsic
def _pcg64_next(typingctx, sh, sl, ih, il):
    """One PCG64 step: ``state = state * MULT + inc`` (mod 2**128), then numpy's
    ``next_double`` of the new state; returns ``(state_hi, state_lo, double)``."""
    sig = types.Tuple((types.uint64, types.uint64, types.float64))(types.uint64, types.uint64, types.uint64,
                                                                   types.uint64)

    def codegen(context, builder, signature, args):
        i64, i128 = ir.IntType(64), ir.IntType(128)
        a_sh, a_sl, a_ih, a_il = args
        c64 = ir.Constant(i128, 64)

        def join(h, lo):
            return builder.or_(builder.shl(builder.zext(h, i128), c64), builder.zext(lo, i128))

        state = builder.add(builder.mul(join(a_sh, a_sl), ir.Constant(i128, _PCG_MULT)), join(a_ih, a_il))
        lo = builder.trunc(state, i64)
        hi = builder.trunc(builder.lshr(state, c64), i64)
        x = builder.xor(hi, lo)
        rot = builder.lshr(hi, ir.Constant(i64, 58))
        back = builder.and_(builder.sub(ir.Constant(i64, 0), rot), ir.Constant(i64, 63))
        out = builder.or_(builder.lshr(x, rot), builder.shl(x, back))
        dbl = builder.fmul(builder.uitofp(builder.lshr(out, ir.Constant(i64, 11)), ir.DoubleType()),
                           ir.Constant(ir.DoubleType(), 1.0 / 9007199254740992.0))
        return context.make_tuple(builder, signature.return_type, [hi, lo, dbl])

    return sig, codegen


class RngLink:
    """The caller's generator as the kernels see it, and its state written back.

    ``load()`` gives a ``uint64[4]`` PCG64 state (hi, lo, inc hi, inc lo) when
    the bit generator is exactly ``PCG64``, otherwise the Generator itself;
    ``store(rs)`` writes a PCG64 state back into the generator.
    """

    def __init__(self, rng: np.random.Generator):
        self.rng = rng
        self.pcg = type(rng.bit_generator) is np.random.PCG64

    def load(self):
        if not self.pcg:
            return self.rng
        st = self.rng.bit_generator.state
        s, inc = st["state"]["state"], st["state"]["inc"]
        self._extra = (st["has_uint32"], st["uinteger"])
        return np.array([s >> 64, s & _MASK64, inc >> 64, inc & _MASK64], dtype=np.uint64)

    def store(self, rs) -> None:
        if not self.pcg:
            return
        s = (int(rs[0]) << 64) | int(rs[1])
        inc = (int(rs[2]) << 64) | int(rs[3])
        self.rng.bit_generator.state = {"bit_generator": "PCG64", "state": {"state": s, "inc": inc},
                                        "has_uint32": self._extra[0], "uinteger": self._extra[1]}


@intrinsic
def _mul_add128(typingctx, ah, al, bh, bl, ch, cl):
    """``(a * b + c) mod 2**128`` of 128-bit numbers given as (hi, lo) uint64 halves."""
    sig = types.UniTuple(types.uint64, 2)(*([types.uint64] * 6))

    def codegen(context, builder, signature, args):
        i64, i128 = ir.IntType(64), ir.IntType(128)
        c64 = ir.Constant(i128, 64)

        def join(h, lo):
            return builder.or_(builder.shl(builder.zext(h, i128), c64), builder.zext(lo, i128))

        r = builder.add(builder.mul(join(args[0], args[1]), join(args[2], args[3])), join(args[4], args[5]))
        return context.make_tuple(builder, signature.return_type,
                                  [builder.trunc(builder.lshr(r, c64), i64), builder.trunc(r, i64)])

    return sig, codegen


_MULT_HI = np.uint64(_PCG_MULT >> 64)
_MULT_LO = np.uint64(_PCG_MULT & _MASK64)


@njit(cache=True)
def pcg_advance(sh, sl, ih, il, delta):
    """The PCG64 state ``delta`` (>= 0) steps after ``(sh, sl)`` (increment ``(ih, il)``),
    by the LCG jump-ahead of ``pcg_advance_lcg_128``: ``O(log delta)`` multiplications."""
    z = np.uint64(0)
    o = np.uint64(1)
    amh, aml = z, o  # accumulated multiplier
    aph, apl = z, z  # accumulated increment
    cmh, cml = _MULT_HI, _MULT_LO
    cph, cpl = ih, il
    d = delta
    while d > 0:
        if d & 1:
            amh, aml = _mul_add128(amh, aml, cmh, cml, z, z)
            aph, apl = _mul_add128(aph, apl, cmh, cml, cph, cpl)
        th, tl = _mul_add128(cmh, cml, z, o, z, o)  # cur_mult + 1
        cph, cpl = _mul_add128(th, tl, cph, cpl, z, z)
        cmh, cml = _mul_add128(cmh, cml, cmh, cml, z, z)
        d >>= 1
    return _mul_add128(amh, aml, sh, sl, aph, apl)


def rng_load(rs):  # pragma: no cover - compiled overloads below
    """The generator state a kernel carries: a ``(hi, lo, inc hi, inc lo)`` tuple for a
    PCG64 state array, the Generator itself otherwise."""
    raise NotImplementedError


def rng_draw(st):  # pragma: no cover
    """``(state, u)``: the next uniform double in [0, 1) and the state after it."""
    raise NotImplementedError


def rng_skip(st, delta):  # pragma: no cover
    """A second stream starting ``delta`` draws later (PCG64 only)."""
    raise NotImplementedError


def rng_save(st, rs):  # pragma: no cover
    """Write a carried PCG64 state back into the state array ``rs``."""
    raise NotImplementedError


def rng_can_skip(st):  # pragma: no cover
    """True when :func:`rng_skip` works for ``st``."""
    raise NotImplementedError


@overload(rng_load, inline="always")
def _rng_load(rs):
    if isinstance(rs, types.Array):
        return lambda rs: (rs[0], rs[1], rs[2], rs[3])
    return lambda rs: rs


@overload(rng_draw, inline="always")
def _rng_draw(st):
    if isinstance(st, types.UniTuple):
        def impl(st):
            h, lo, d = _pcg64_next(st[0], st[1], st[2], st[3])
            return (h, lo, st[2], st[3]), d
        return impl
    return lambda st: (st, st.random())


@overload(rng_skip, inline="always")
def _rng_skip(st, delta):
    if isinstance(st, types.UniTuple):
        def impl(st, delta):
            h, lo = pcg_advance(st[0], st[1], st[2], st[3], delta)
            return (h, lo, st[2], st[3])
        return impl
    return lambda st, delta: st


@overload(rng_save, inline="always")
def _rng_save(st, rs):
    if isinstance(st, types.UniTuple):
        def impl(st, rs):
            rs[0] = st[0]
            rs[1] = st[1]
        return impl
    return lambda st, rs: None


def rng_words(st):  # pragma: no cover
    """``(hi, lo)`` of a PCG64 state (zeros for a Generator)."""
    raise NotImplementedError


def rng_at(st, hi, lo):  # pragma: no cover
    """The PCG64 state ``(hi, lo)`` with the increment of ``st`` (a Generator: itself)."""
    raise NotImplementedError


@overload(rng_words, inline="always")
def _rng_words(st):
    if isinstance(st, types.UniTuple):
        return lambda st: (np.int64(st[0]), np.int64(st[1]))
    return lambda st: (np.int64(0), np.int64(0))


@overload(rng_at, inline="always")
def _rng_at(st, hi, lo):
    if isinstance(st, types.UniTuple):
        return lambda st, hi, lo: (np.uint64(hi), np.uint64(lo), st[2], st[3])
    return lambda st, hi, lo: st


@overload(rng_can_skip, inline="always")
def _rng_can_skip(st):
    if isinstance(st, types.UniTuple):
        return lambda st: True
    return lambda st: False


@njit(cache=True)
def draw_doubles(rs, out):
    """Fill ``out`` (1-d float64) with draws from ``rs`` (a PCG64 state array or a
    Generator), in order, as :meth:`numpy.random.Generator.random` does (a test hook)."""
    st = rng_load(rs)
    for i in range(out.shape[0]):
        st, out[i] = rng_draw(st)
    rng_save(st, rs)


@njit(cache=True)
def skip_and_draw(rs, delta, out):
    """Fill ``out`` with the draws that follow ``delta`` skipped ones (PCG64; a test hook)."""
    st = rng_skip(rng_load(rs), delta)
    for i in range(out.shape[0]):
        st, out[i] = rng_draw(st)


# --- threads inside one kernel: atomics and a spin barrier -----------------------


def _item_pointer(context, builder, aryty, ary, idx):
    from numba.core import cgutils

    return cgutils.get_item_pointer(context, builder, aryty, context.make_array(aryty)(context, builder, ary), [idx])


@intrinsic
def _atomic_add(typingctx, arr, idx):
    """``arr[idx] += 1`` (int64 array) as one sequentially consistent atomic; returns the old value."""
    sig = types.int64(arr, types.intp)

    def codegen(context, builder, signature, args):
        ptr = _item_pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.atomic_rmw("add", ptr, ir.Constant(ir.IntType(64), 1), "seq_cst")

    return sig, codegen


@intrinsic
def _atomic_min2(typingctx, arr, y, x, val):
    """``arr[y, x] = min(arr[y, x], val)`` (int32 2-d array) as one atomic."""
    sig = types.void(arr, types.intp, types.intp, types.int32)

    def codegen(context, builder, signature, args):
        from numba.core import cgutils

        aryty = signature.args[0]
        ary = context.make_array(aryty)(context, builder, args[0])
        ptr = cgutils.get_item_pointer(context, builder, aryty, ary, [args[1], args[2]])
        builder.atomic_rmw("min", ptr, args[3], "monotonic")
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _atomic_xchg(typingctx, arr, idx, val):
    """``old = arr[idx]; arr[idx] = val`` (int64 array) as one atomic; returns ``old``."""
    sig = types.int64(arr, types.intp, types.int64)

    def codegen(context, builder, signature, args):
        ptr = _item_pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.atomic_rmw("xchg", ptr, args[2], "monotonic")

    return sig, codegen


@intrinsic
def _atomic_load(typingctx, arr, idx):
    """``arr[idx]`` (int64 array) read with acquire ordering."""
    sig = types.int64(arr, types.intp)

    def codegen(context, builder, signature, args):
        ptr = _item_pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.load_atomic(ptr, "acquire", 8)

    return sig, codegen


@intrinsic
def _atomic_zero(typingctx, arr, idx):
    """``arr[idx] = 0`` (int64 array) with release ordering."""
    sig = types.void(arr, types.intp)

    def codegen(context, builder, signature, args):
        ptr = _item_pointer(context, builder, signature.args[0], args[0], args[1])
        builder.store_atomic(ir.Constant(ir.IntType(64), 0), ptr, "release", 8)
        return context.get_dummy_value()

    return sig, codegen


@intrinsic
def _cycles(typingctx):
    """The CPU's cycle counter (``llvm.readcyclecounter``; 0 where there is none)."""
    sig = types.int64()

    def codegen(context, builder, signature, args):
        fn = builder.module.declare_intrinsic("llvm.readcyclecounter", fnty=ir.FunctionType(ir.IntType(64), []))
        return builder.call(fn, [])

    return sig, codegen


@intrinsic
def _ctz(typingctx, x):
    """The number of trailing zero bits of the uint64 ``x`` (``llvm.cttz``; 64 for 0)."""
    sig = types.int64(types.uint64)

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        fn = builder.module.declare_intrinsic("llvm.cttz", [i64], ir.FunctionType(i64, [i64, ir.IntType(1)]))
        return builder.call(fn, [args[0], ir.Constant(ir.IntType(1), 0)])

    return sig, codegen


@njit(cache=True, nogil=True, inline="always")
def _in_order(ids, count, bitmap):
    """Sort the distinct robot indices ``ids[:count]`` ascending in place, through
    ``bitmap`` (uint64, a bit per robot; zeros, and left zeros): O(count + span / 64)."""
    lo = bitmap.shape[0]
    hi = -1
    for t in range(count):
        j = ids[t]
        wi = j >> 6
        bitmap[wi] |= np.uint64(1) << np.uint64(j & 63)
        if wi < lo:
            lo = wi
        if wi > hi:
            hi = wi
    k = 0
    for wi in range(lo, hi + 1):
        wd = bitmap[wi]
        if wd == 0:
            continue
        bitmap[wi] = 0
        base = wi << 6
        while wd != 0:
            ids[k] = base + _ctz(wd)
            k += 1
            wd &= wd - np.uint64(1)


@intrinsic
def _cpu_pause(typingctx):
    """The x86 ``pause`` hint of a spin loop."""
    sig = types.void()

    def codegen(context, builder, signature, args):
        fn = builder.module.declare_intrinsic("llvm.x86.sse2.pause", fnty=ir.FunctionType(ir.VoidType(), []))
        builder.call(fn, [])
        return context.get_dummy_value()

    return sig, codegen


_sched_yield = types.ExternalFunction("sched_yield", types.int32())
#: Spins of a waiting thread before it starts giving its core away (``sched_yield``).
_SPINS = 4096


@njit(cache=True, nogil=True, inline="always")
def barrier(bar, nt):
    """Wait until all ``nt`` threads calling with the same ``bar`` (int64, >= 16; zeros
    at first) got here. Sense-reversing: ``bar[0]`` counts arrivals, ``bar[8]`` (another
    cache line) is the generation. Writes before the barrier are seen after it."""
    if nt <= 1:
        return
    gen = _atomic_load(bar, 8)
    if _atomic_add(bar, 0) == nt - 1:
        _atomic_zero(bar, 0)
        _atomic_add(bar, 8)
        return
    spins = 0
    while _atomic_load(bar, 8) == gen:
        if spins < _SPINS:
            spins += 1
            _cpu_pause()
        else:
            _sched_yield()


# --- a few row-parallel helpers -------------------------------------------------

_POOL: ThreadPoolExecutor | None = None
_POOL_PID = -1
#: Elementwise passes over at least this many cells are split between threads.
PARALLEL_CELLS = 1 << 20


def _threads() -> int:
    return max(1, min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1))


def _pool() -> ThreadPoolExecutor:
    global _POOL, _POOL_PID
    if _POOL is None or _POOL_PID != os.getpid():  # a forked child gets its own pool
        _POOL = ThreadPoolExecutor(max_workers=_threads(), thread_name_prefix="swarmpath")
        _POOL_PID = os.getpid()
    return _POOL


def by_rows(kernel, h: int, cells: int, *args) -> None:
    """Run ``kernel(y0, y1, *args)`` over row ranges covering ``0..h``, in threads
    when ``cells`` is large (each row is written by exactly one call)."""
    t = _threads()
    if cells < PARALLEL_CELLS or t == 1 or h < 2 * t:
        kernel(0, h, *args)
        return
    cuts = np.linspace(0, h, t + 1).round().astype(int)
    futures = [_pool().submit(kernel, int(cuts[i]), int(cuts[i + 1]), *args) for i in range(t)]
    for f in futures:
        f.result()


# --- fields ---------------------------------------------------------------------

@njit(cache=True, nogil=True)
def _ring_rows(y0, y1, matrix, gx, gy, spacing, table, out):
    # the power of ring k, p0 / (k spacing)**2, is table[k] (the same floats), and
    # d / 1.0 is d: a square root and a floor per free cell (branch-free measured slower)
    w = matrix.shape[1]
    top = table.shape[0] - 1
    unit = spacing == 1.0
    for y in range(y0, y1):
        dy = (float(y) - gy) ** 2
        for x in range(w):
            m = matrix[y, x]
            if m == 0:
                d = math.sqrt(dy + (float(x) - gx) ** 2)
                k = math.floor(d) if unit else math.floor(d / spacing)
                out[y, x] = m + table[min(k, top)]
            else:
                out[y, x] = m


@njit(cache=True)
def _ring_table(kmax, p0, spacing):
    """``table[k]``: the ring power of :func:`swarmpath.field.ring_power` for ring ``k``
    (``p0`` for ring 0, else ``p0 / (k * spacing)**2``), ``k <= kmax``."""
    table = np.empty(kmax + 1, dtype=np.float64)
    table[0] = p0
    for k in range(1, kmax + 1):
        r = k * spacing
        table[k] = p0 / (r * r)
    return table


def ring_field(matrix: np.ndarray, goal_cell: tuple[int, int], source_power: float, spacing: float) -> np.ndarray:
    """The ``ring`` power matrix ``(H, W)`` of :func:`swarmpath.field.ring_field` in one pass.

    ``matrix`` is the obstacle matrix, ``goal_cell`` ``(x, y)``, ``spacing`` in cells.
    """
    matrix = np.ascontiguousarray(matrix, dtype=np.float64)
    h, w = matrix.shape
    gx, gy = float(goal_cell[0]), float(goal_cell[1])
    far = math.sqrt(max(gx, w - 1 - gx) ** 2 + max(gy, h - 1 - gy) ** 2)
    table = _ring_table(int(far / float(spacing)) + 2, float(source_power), float(spacing))
    out = np.empty((h, w), dtype=np.float64)
    by_rows(_ring_rows, h, h * w, matrix, gx, gy, float(spacing), table, out)
    return out


@njit(cache=True, nogil=True)
def _geodesic_rows(y0, y1, dist, goal, blocked, p0, goal_value, obstacle_value, out):
    w = dist.shape[1]
    for y in range(y0, y1):
        for x in range(w):
            if blocked[y, x]:
                out[y, x] = obstacle_value
            elif goal[y, x]:
                out[y, x] = goal_value
            else:
                g = dist[y, x]
                if math.isfinite(g):
                    out[y, x] = p0 / (1.0 + g) ** 2
                else:
                    out[y, x] = 0.0


def geodesic_field(dist: np.ndarray, goal: np.ndarray, blocked: np.ndarray, source_power: float,
                   goal_value: float, obstacle_value: float) -> np.ndarray:
    """The ``geodesic`` power matrix ``(H, W)`` of :func:`swarmpath.field.geodesic_field` from
    the distances ``dist`` (cells) in one pass: ``P0 / (1 + g)**2``, 0 where unreachable,
    ``goal_value`` on ``goal`` cells, ``obstacle_value`` on ``blocked`` cells."""
    h, w = dist.shape
    out = np.empty((h, w), dtype=np.float64)
    by_rows(_geodesic_rows, h, h * w, np.ascontiguousarray(dist, dtype=np.float64),
            np.ascontiguousarray(goal, dtype=bool), np.ascontiguousarray(blocked, dtype=bool),
            float(source_power), float(goal_value), float(obstacle_value), out)
    return out


# --- grid search ------------------------------------------------------------------

QUEUED, SETTLED, WALL = 1, 2, 3
#: ``dist`` value of a wall cell in :func:`octile_search` (settled cells hold <= -1).
WALL_MARK = -0.5
_LOW32 = (1 << 32) - 1


@njit(cache=True, nogil=True)
def _pad_rows(y0, y1, mask, out):
    w = mask.shape[1]
    for y in range(y0, y1):
        for x in range(w):
            out[y + 1, x + 1] = 1 if mask[y, x] else 0


def padded(mask: np.ndarray) -> np.ndarray:
    """``uint8`` ``(H + 2, W + 2)``: 1 on ``mask`` cells, a border of 0 around it."""
    mask = np.ascontiguousarray(mask, dtype=bool)
    h, w = mask.shape
    out = np.zeros((h + 2, w + 2), dtype=np.uint8)
    by_rows(_pad_rows, h, h * w, mask, out)
    return out


@njit(cache=True, nogil=True)
def _legal_rows(y0, y1, free, out):
    # free: padded (H + 2, W + 2), 1 on free cells; out[y, x] bit m: MOVES[m] legal
    w = out.shape[1]
    for y in range(y0, y1):
        for x in range(w):
            if free[y + 1, x + 1] == 0:
                out[y, x] = 0
                continue
            bits = 1
            for m in range(1, 9):
                dx = _DX[m]
                dy = _DY[m]
                if free[y + 1 + dy, x + 1 + dx] != 0 and (
                        dx == 0 or dy == 0 or (free[y + 1, x + 1 + dx] != 0 and free[y + 1 + dy, x + 1] != 0)):
                    bits |= 1 << m
            out[y, x] = bits


def legal_bits(blocked: np.ndarray) -> np.ndarray:
    """:func:`swarmpath.motion.legal_move_bits_reference` in one compiled pass (the same bits)."""
    blocked = np.asarray(blocked, dtype=bool)
    h, w = blocked.shape
    free = padded(~blocked)
    out = np.empty((h, w), dtype=np.uint16)
    by_rows(_legal_rows, h, h * w, free, out)
    return out


@njit(cache=True, nogil=True)
def _grow(buckets, row, cnt):
    nb, cap = buckets.shape
    if cnt < cap:
        return buckets
    bigger = np.empty((nb, 2 * cap), dtype=buckets.dtype)
    bigger[:, :cap] = buckets
    return bigger


@njit(cache=True, nogil=True)
def _init_rows(y0, y1, mask, w2, dist):
    w = mask.shape[1]
    if y0 == 0:
        for x in range(w2):
            dist[x] = WALL_MARK
    if y1 == mask.shape[0]:
        for x in range(w2):
            dist[(y1 + 1) * w2 + x] = WALL_MARK
    for y in range(y0, y1):
        base = (y + 1) * w2
        dist[base] = WALL_MARK
        dist[base + w2 - 1] = WALL_MARK
        for x in range(w):
            dist[base + x + 1] = np.inf if mask[y, x] else WALL_MARK


def search_grid(passable: np.ndarray) -> np.ndarray:
    """float64 ``((H + 2) * (W + 2),)``: the flattened padded grid :func:`octile_search`
    starts from: ``inf`` on passable cells, ``WALL_MARK`` elsewhere and on the border."""
    passable = np.ascontiguousarray(passable, dtype=bool)
    h, w = passable.shape
    dist = np.empty((h + 2) * (w + 2), dtype=np.float64)
    by_rows(_init_rows, h, h * w, passable, w + 2, dist)
    return dist


@njit(cache=True, nogil=True)
def octile_search(dist, corners, w2, src, target, min_count, diag, cap):
    """Bucket-queue Dijkstra over a padded grid, move costs 1 and sqrt 2, exact.

    Cells are flat indices ``y * w2 + x`` of the grid padded by one cell of
    wall. A cell of distance ``d`` sits in bucket ``floor(d)``; a straight move
    from bucket ``k`` lands in bucket ``k + 1``, a diagonal one in ``k + 1`` or
    ``k + 2``, so three rotating buckets of ``cap`` cells each suffice.

    Parameters
    ----------
    dist : float64 (N,)
        ``inf`` on passable cells, ``WALL_MARK`` (< 0) elsewhere (see
        :func:`search_grid`). On return a settled cell holds ``-(d + 1)`` (<= -1),
        a reached but unsettled one its tentative ``d``.
    corners : uint8 (N,)
        1 where a diagonal move may pass beside the cell (no corner cutting).
    w2 : int
        Padded width ``W + 2``.
    src, target : int
        Flat cells; the search stops once ``target`` is settled (-1: never).
    min_count : int
        Stop at the end of a bucket once this many cells are settled (0: never):
        then every cell nearer than the next bucket is settled.
    diag : int32 (N,)
        On return the number ``b`` of diagonal moves of every settled cell; with
        ``a = round(d - b * sqrt 2)`` straight moves its distance is exactly
        ``a + b * sqrt 2``, rounded once.
    cap : int
        Capacity of a bucket.

    Returns
    -------
    int
        Number of settled cells, or -1 when a bucket overflowed (search again
        with a larger ``cap``).
    """
    W = np.uint64(w2)
    inc = np.uint64(1)
    buf = np.empty(3 * cap, dtype=np.uint64)
    o0 = np.uint64(0)
    o1 = np.uint64(cap)
    o2 = np.uint64(2 * cap)
    lim = np.uint64(cap - 8)
    s = np.uint64(src)
    tgt = np.uint64(src if target < 0 else target)
    has_target = target >= 0
    dist[s] = 0.0
    diag[s] = 0
    buf[o0] = s
    c0 = np.uint64(1)
    c1 = np.uint64(0)
    c2 = np.uint64(0)
    settled = 0
    k = 0
    while c0 + c1 > 0:
        i = np.uint64(0)
        while i < c0:
            u = buf[o0 + i]
            i += inc
            du = dist[u]
            if du < 0:  # settled already: a stale entry
                continue
            dist[u] = -(du + 1.0)
            settled += 1
            if has_target and u == tgt:
                return settled
            bs = diag[u]
            bd = bs + 1
            a = int(du - bs * SQRT2 + 0.5)
            ds = float(a + 1) + float(bs) * SQRT2
            dd = float(a) + float(bd) * SQRT2
            un = u - W
            us = u + W
            cn = corners[un] != 0
            ce = corners[u + inc] != 0
            cs = corners[us] != 0
            cw = corners[u - inc] != 0
            # straight moves: bucket k + 1
            v = un
            if ds < dist[v]:
                dist[v] = ds
                diag[v] = bs
                buf[o1 + c1] = v
                c1 += inc
            v = u + inc
            if ds < dist[v]:
                dist[v] = ds
                diag[v] = bs
                buf[o1 + c1] = v
                c1 += inc
            v = us
            if ds < dist[v]:
                dist[v] = ds
                diag[v] = bs
                buf[o1 + c1] = v
                c1 += inc
            v = u - inc
            if ds < dist[v]:
                dist[v] = ds
                diag[v] = bs
                buf[o1 + c1] = v
                c1 += inc
            # diagonal moves: bucket k + 1 or k + 2, both orthogonal cells free
            near = int(dd) == k + 1
            od = o1 if near else o2
            cd = c1 if near else c2
            if cn and ce:
                v = un + inc
                if dd < dist[v]:
                    dist[v] = dd
                    diag[v] = bd
                    buf[od + cd] = v
                    cd += inc
            if cs and ce:
                v = us + inc
                if dd < dist[v]:
                    dist[v] = dd
                    diag[v] = bd
                    buf[od + cd] = v
                    cd += inc
            if cs and cw:
                v = us - inc
                if dd < dist[v]:
                    dist[v] = dd
                    diag[v] = bd
                    buf[od + cd] = v
                    cd += inc
            if cn and cw:
                v = un - inc
                if dd < dist[v]:
                    dist[v] = dd
                    diag[v] = bd
                    buf[od + cd] = v
                    cd += inc
            if near:
                c1 = cd
            else:
                c2 = cd
            if c1 >= lim or c2 >= lim:
                return -1
        if min_count > 0 and settled >= min_count:
            break
        o0, o1, o2 = o1, o2, o0
        c0 = c1
        c1 = c2
        c2 = np.uint64(0)
        k += 1
    return settled


@njit(cache=True, inline="always")
def settled_moves(dist, diag, j):
    """``(a, b)``: straight and diagonal moves of the settled cell ``j``."""
    b = diag[j]
    return int(-dist[j] - 1.0 - b * SQRT2 + 0.5), b


@njit(cache=True)
def settled_distances(dist, diag, cells):
    """The distances of the settled flat cells ``cells`` of an :func:`octile_search`
    (what :func:`octile_distances` gives them)."""
    out = np.empty(cells.shape[0], dtype=np.float64)
    for q in range(cells.shape[0]):
        a, b = settled_moves(dist, diag, cells[q])
        out[q] = float(a) + float(b) * SQRT2
    return out


@njit(cache=True, nogil=True)
def _octile_rows(y0, y1, dist, diag, w2):
    """Settled cells of rows ``y0..y1`` to their distance, every other cell to inf, in place."""
    for y in range(y0 + 1, y1 + 1):
        for j in range(y * w2 + 1, y * w2 + w2 - 1):
            if dist[j] <= -1.0:
                a, b = settled_moves(dist, diag, j)
                dist[j] = float(a) + float(b) * SQRT2
            else:
                dist[j] = np.inf


@njit(cache=True, nogil=True)
def _heap_push(hd, hv, n, d, v):
    i = n
    hd[i] = d
    hv[i] = v
    while i > 0:
        p = (i - 1) >> 1
        if hd[p] <= hd[i]:
            break
        hd[p], hd[i] = hd[i], hd[p]
        hv[p], hv[i] = hv[i], hv[p]
        i = p
    return n + 1


@njit(cache=True, nogil=True)
def _heap_pop(hd, hv, n):
    v = hv[0]
    n -= 1
    hd[0] = hd[n]
    hv[0] = hv[n]
    i = 0
    while True:
        c = 2 * i + 1
        if c >= n:
            break
        if c + 1 < n and hd[c + 1] < hd[c]:
            c += 1
        if hd[i] <= hd[c]:
            break
        hd[c], hd[i] = hd[i], hd[c]
        hv[c], hv[i] = hv[i], hv[c]
        i = c
    return v, n


@njit(cache=True, nogil=True)
def weighted_search(state, vic, w2, src, vcost, dist):
    """Dijkstra with vicinity costs over a padded grid (``state`` as in :func:`octile_search`,
    corners = passable cells). A move costs ``base + vcost * (v_u + v_v) / 2``
    (``base`` 1 or sqrt 2, ``v`` 1 on vicinity cells), summed in path order.

    A bucket queue of width 1 when the largest move cost is small, a binary
    heap otherwise; ``dist`` (float64 (N,)) holds the distances on return.
    """
    offs = np.array([-w2, -w2 + 1, 1, w2 + 1, w2, w2 - 1, -1, -w2 - 1], dtype=np.int64)
    nbk = int(SQRT2 + vcost) + 2
    dist[src] = 0.0
    state[src] = QUEUED
    use_heap = nbk > 16
    if use_heap:
        hd = np.empty(1024, dtype=np.float64)
        hv = np.empty(1024, dtype=np.int64)
        hn = _heap_push(hd, hv, 0, 0.0, src)
        buckets = np.empty((1, 1), dtype=np.int64)
        cnt = np.zeros(1, dtype=np.int64)
    else:
        buckets = np.empty((nbk, 1024), dtype=np.int64)
        cnt = np.zeros(nbk, dtype=np.int64)
        buckets[0, 0] = src
        cnt[0] = 1
        hd = np.empty(1, dtype=np.float64)
        hv = np.empty(1, dtype=np.int64)
        hn = 0
    live = 1
    k = 0
    while live > 0:
        b = k % nbk
        i = 0
        while True:
            if use_heap:
                if hn == 0:
                    break
                u, hn = _heap_pop(hd, hv, hn)
                live -= 1
            else:
                if i >= cnt[b]:
                    break
                u = buckets[b, i]
                i += 1
            if state[u] == SETTLED:
                continue
            state[u] = SETTLED
            du = dist[u]
            vu = float(vic[u])
            pn = state[u - w2] != WALL
            pe = state[u + 1] != WALL
            ps = state[u + w2] != WALL
            pw = state[u - 1] != WALL
            for m in range(8):
                v = u + offs[m]
                sv = state[v]
                if sv >= SETTLED:
                    continue
                if m & 1:
                    if m == 1:
                        ok = pn and pe
                    elif m == 3:
                        ok = ps and pe
                    elif m == 5:
                        ok = ps and pw
                    else:
                        ok = pn and pw
                    if not ok:
                        continue
                    c = SQRT2
                else:
                    c = 1.0
                c = c + vcost * (vu + float(vic[v])) / 2
                nd = du + c
                if sv == QUEUED and not nd < dist[v]:
                    continue
                dist[v] = nd
                state[v] = QUEUED
                if use_heap:
                    if hn == hd.shape[0]:
                        hd2 = np.empty(2 * hn, dtype=np.float64)
                        hv2 = np.empty(2 * hn, dtype=np.int64)
                        hd2[:hn] = hd
                        hv2[:hn] = hv
                        hd, hv = hd2, hv2
                    hn = _heap_push(hd, hv, hn, nd, v)
                else:
                    nb = int(nd) % nbk
                    if cnt[nb] == buckets.shape[1]:
                        buckets = _grow(buckets, nb, cnt[nb])
                    buckets[nb, cnt[nb]] = v
                    cnt[nb] += 1
                live += 1
        if use_heap:
            break
        live -= cnt[b]
        cnt[b] = 0
        k += 1


@njit(cache=True, nogil=True)
def _weighted_rows(y0, y1, state, dist, w2, out):
    w = out.shape[1]
    for y in range(y0, y1):
        base = (y + 1) * w2 + 1
        for x in range(w):
            j = base + x
            out[y, x] = dist[j] if state[j] == SETTLED else np.inf


@njit(cache=True, nogil=True)
def octile_walk_back(dist, corners, diag, w2, src, dst):
    """The cells (flat padded indices, ``src`` first) of a shortest path found by
    :func:`octile_search` from ``src`` to the settled ``dst``: from each cell the
    first neighbour (clockwise from north) that is settled exactly one move nearer."""
    offs = np.array([-w2, -w2 + 1, 1, w2 + 1, w2, w2 - 1, -1, -w2 - 1], dtype=np.int64)
    a, b = settled_moves(dist, diag, dst)
    out = np.empty(a + b + 1, dtype=np.int64)
    n = 0
    u = dst
    out[n] = u
    n += 1
    while u != src:
        au, bu = settled_moves(dist, diag, u)
        nxt = -1
        for m in range(8):
            v = u + offs[m]
            if not dist[v] <= -1.0:
                continue
            av, bv = settled_moves(dist, diag, v)
            if m & 1:
                if corners[u + offs[(m + 7) % 8]] == 0 or corners[u + offs[(m + 1) % 8]] == 0:
                    continue
                if av != au or bv + 1 != bu:
                    continue
            elif av + 1 != au or bv != bu:
                continue
            nxt = v
            break
        u = nxt
        out[n] = u
        n += 1
    return out[:n][::-1].copy()


def run_octile_search(passable: np.ndarray, src: int, target: int = -1, min_count: int = 0,
                      corners: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`octile_search` from flat padded cell ``src`` over ``passable`` ``(H, W)``;
    returns ``(dist, diag, corners)`` (flat padded), growing the buckets until they fit."""
    h, w = passable.shape
    cor = padded(passable if corners is None else corners).reshape(-1)
    cap = 8 * (h + w) + 4096
    while True:
        dist = search_grid(passable)
        diag = np.empty(dist.shape, dtype=np.int32)
        if octile_search(dist, cor, w + 2, src, target, min_count, diag, cap) >= 0:
            return dist, diag, cor
        cap *= 4


def octile_distances(dist: np.ndarray, diag: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """The distances ``(H, W)`` of the settled cells of an :func:`octile_search`, inf
    elsewhere: converted in place, returned as a view into the padded ``dist``."""
    h, w = shape
    by_rows(_octile_rows, h, h * w, dist, diag, w + 2)
    return dist.reshape(h + 2, w + 2)[1:-1, 1:-1]


def weighted_distances(state: np.ndarray, dist: np.ndarray, shape: tuple[int, int]) -> np.ndarray:
    """``(H, W)`` float distances of the settled cells of a :func:`weighted_search`, inf elsewhere."""
    h, w = shape
    out = np.empty((h, w), dtype=np.float64)
    by_rows(_weighted_rows, h, h * w, state, dist, w + 2, out)
    return out


# --- the swarm ----------------------------------------------------------------------

_DX = np.ascontiguousarray(MOVES[:, 0])
_DY = np.ascontiguousarray(MOVES[:, 1])
#: ``_OPP[m]``: the move back from ``MOVES[m]`` (N <-> S, NE <-> SW, ...).
_OPP = np.array([0, 5, 6, 7, 8, 1, 2, 3, 4], dtype=np.int64)

# status codes of swarm_steps
RAN, GOAL, ASK_GOAL, FRAMES_FULL = 0, 1, 2, 3
# fields of the int64 ``ivars`` array
(I_GX, I_GY, I_LEADER, I_USED, I_STEP, I_STAMP, I_ROUND_STAMP, I_ROUNDS, I_CHECK_GOAL, I_VISITED, I_FRAMES,
 I_GUIDED, I_SIZE) = range(13)
#: ``_COST[m]``: the length of move ``MOVES[m]`` (swarm.MOVE_COST)
_COST = np.ascontiguousarray(MOVE_COST)


@njit(cache=True, inline="always")
def _choose(px, py, wx, wy, bits, rmap, occ, moved, src, stamp):
    """The decision of the robot on ``(px, py)`` aiming at ``(wx, wy)``: returns
    ``(choice, better)``. ``better``: the legal moves (of ``bits``) whose cell is
    nearer the aim than staying; ``choice``: of those, the nearest to the aim
    (ties: the lowest move index) whose cell holds no robot (``rmap``) and whose
    diagonal does not cross a robot that moved this step (``moved``, ``src``);
    0 to stay.

    The nine squared distances are the sums of three squares across and three
    down, each formed as ``ex * ex + ey * ey`` like the reference; a robot
    hemmed in (the usual case in a crowd) is decided without a branch per move.
    """
    ddx = float(px) - wx
    ddy = float(py) - wy
    exm = float(px - 1) - wx
    exp = float(px + 1) - wx
    eym = float(py - 1) - wy
    eyp = float(py + 1) - wy
    am = exm * exm
    a0 = ddx * ddx
    ap = exp * exp
    bm = eym * eym
    b0 = ddy * ddy
    bp = eyp * eyp
    s0 = a0 + b0
    s1 = a0 + bm  # MOVES[1] = (0, -1), clockwise from north
    s2 = ap + bm
    s3 = ap + b0
    s4 = ap + bp
    s5 = a0 + bp
    s6 = am + bp
    s7 = am + b0
    s8 = am + bm
    better = 0
    if s1 < s0:
        better |= 2
    if s2 < s0:
        better |= 4
    if s3 < s0:
        better |= 8
    if s4 < s0:
        better |= 16
    if s5 < s0:
        better |= 32
    if s6 < s0:
        better |= 64
    if s7 < s0:
        better |= 128
    if s8 < s0:
        better |= 256
    better &= bits
    # rmap is padded by one cell: the robot's 3 x 3 block is rmap[py:py + 3, px:px + 3]
    held = ((np.int64(rmap[py, px + 1]) << 1) | (np.int64(rmap[py, px + 2]) << 2)
            | (np.int64(rmap[py + 1, px + 2]) << 3) | (np.int64(rmap[py + 2, px + 2]) << 4)
            | (np.int64(rmap[py + 2, px + 1]) << 5) | (np.int64(rmap[py + 2, px]) << 6)
            | (np.int64(rmap[py + 1, px]) << 7) | (np.int64(rmap[py, px]) << 8))
    cand = better & ~held
    while cand != 0:
        best = s0
        choice = 0
        if (cand & 2) != 0 and s1 < best:
            best = s1
            choice = 1
        if (cand & 4) != 0 and s2 < best:
            best = s2
            choice = 2
        if (cand & 8) != 0 and s3 < best:
            best = s3
            choice = 3
        if (cand & 16) != 0 and s4 < best:
            best = s4
            choice = 4
        if (cand & 32) != 0 and s5 < best:
            best = s5
            choice = 5
        if (cand & 64) != 0 and s6 < best:
            best = s6
            choice = 6
        if (cand & 128) != 0 and s7 < best:
            best = s7
            choice = 7
        if (cand & 256) != 0 and s8 < best:
            choice = 8
        if (choice & 1) == 1:
            return choice, better
        # a diagonal: not across a robot that moved this step along the other one
        cx = px + _DX[choice]
        cy = py + _DY[choice]
        j = occ[py, cx]
        if not (j >= 0 and moved[j] == stamp and src[j, 0] == px and src[j, 1] == cy):
            j = occ[cy, px]
            if not (j >= 0 and moved[j] == stamp and src[j, 0] == cx and src[j, 1] == py):
                return choice, better
        cand &= ~(1 << choice)
    return 0, better


@njit(cache=True, inline="always")
def _stake(i, n, nt, px, py, choice, occ, rwin, tgt, rstamp):
    """Robot ``i`` claims the target of move ``choice`` for this round: the cell keeps
    the least claim ``i - n - 2`` (the lowest index; claims are below -2, read as
    empty), written atomically when threads share the grid."""
    tx = px + _DX[choice]
    ty = py + _DY[choice]
    tgt[i, 0] = tx
    tgt[i, 1] = ty
    rwin[i] = rstamp
    code = np.int32(i - n - 2)
    if nt == 1:
        if code < occ[ty, tx]:
            occ[ty, tx] = code
    else:
        _atomic_min2(occ, ty, tx, code)


@njit(cache=True, inline="always")
def _decided(i, n, nt, ncl, px, py, c, occ, rwin, tgt, rstamp, choice, claims):
    """Robot ``i`` chose move ``c``: it stakes its claim, resolved when all have;
    returns the thread's new count of claims (listed in ``claims``)."""
    choice[i] = c
    _stake(i, n, nt, px, py, c, occ, rwin, tgt, rstamp)
    claims[ncl] = i
    return ncl + 1


@njit(cache=True, inline="always")
def _crosses(i, n, px, py, tx, ty, choice, occ, rwin, tgt, rstamp):
    """Whether robot ``i``'s move ``choice`` from ``(px, py)`` to ``(tx, ty)`` is a
    diagonal that crosses a lower-index robot that won the other diagonal of the
    same 2 x 2 block this round (``rwin``; its claim ``j - n - 2`` still in its cell).

    Computed without branches, every load made (an orthogonal move's side cells
    are its own cell and its target, which never match): about 40% of claims
    lose, and a mispredicted branch on a claim's outcome threw away the loads of
    the claims after it (the threads' resolution took 0.75 of the time without
    branches, the one-thread step 0.9)."""
    j1 = occ[py, tx]  # a robot on (tx, py) that won (px, ty)
    j2 = occ[ty, px]  # a robot on (px, ty) that won (tx, py)
    k1 = max(j1, 0)
    k2 = max(j2, 0)
    c1 = ((j1 >= 0) & (j1 < i) & (rwin[k1] == rstamp) & (tgt[k1, 0] == px) & (tgt[k1, 1] == ty)
          & (j2 == j1 - n - 2))
    c2 = ((j2 >= 0) & (j2 < i) & (rwin[k2] == rstamp) & (tgt[k2, 0] == tx) & (tgt[k2, 1] == py)
          & (j1 == j2 - n - 2))
    return ((choice & 1) == 0) & (c1 | c2)


@njit(cache=True, inline="always")
def _resolve(i, n, px, py, choice, occ, rwin, tgt, rstamp):
    """After every claim of the round: 0 robot ``i`` lost its cell (a lower index
    claimed it), 1 won, 2 won but crosses a lower-index winner on the other
    diagonal of its 2 x 2 block (so it does not move; the cell stays its).
    Without a branch on the outcome (:func:`_crosses`)."""
    tx = tgt[i, 0]
    ty = tgt[i, 1]
    won = occ[ty, tx] == i - n - 2
    return np.int64(won) * (1 + np.int64(_crosses(i, n, px, py, tx, ty, choice, occ, rwin, tgt, rstamp)))


@njit(cache=True, inline="always")
def _leader_move(lx, ly, u, legal, power, occ, free, guided, has_extra, gdist, gextra):
    """The leader's move from ``(lx, ly)`` (5.3 STEP 1-6: to the free neighbour of
    highest power, else a random free one by ``u``; ``guided``: of the better
    neighbours the least move length plus ``gdist`` (and ``gextra``), the shortest
    climb of :func:`swarmpath.swarm.leader_move`); 0 to stay. ``free``: (8,) scratch."""
    bits = np.int64(legal[ly, lx])
    own = power[ly, lx]
    pmax = 0.0
    best = 0
    nfree = 0
    cmin = np.inf
    for m in range(1, 9):
        if (bits >> m) & 1 == 0:
            continue
        cx = lx + _DX[m]
        cy = ly + _DY[m]
        if occ[cy, cx] >= 0:
            continue
        free[nfree] = m
        nfree += 1
        p = power[cy, cx]
        if guided:
            if p > own:
                c = _COST[m]
                if has_extra:
                    c = c + gextra[ly, lx] + gextra[cy, cx]
                c = c + gdist[cy, cx]
                if c < cmin:
                    cmin = c
                    pmax = p
                    best = m
        elif p > pmax:
            pmax = p
            best = m
    if not (best != 0 and pmax > own):
        if nfree == 0:
            best = 0
        else:
            j = int(u * nfree)
            if j > nfree - 1:
                j = nfree - 1
            best = free[j]
    return best


@njit(cache=True, inline="always")
def _move_robot(i, px, py, tx, ty, occ, wgrid, rmap, pos, src, moved, stamp):
    """Robot ``i`` moves from ``(px, py)`` to ``(tx, ty)`` this step: the occupancy,
    its wait entry (cleared with the cell it leaves) and the robot map follow."""
    occ[py, px] = -1
    wgrid[py, px] = 0
    occ[ty, tx] = i
    rmap[py + 1, px + 1] = 0
    rmap[ty + 1, tx + 1] = 1
    pos[i, 0] = tx
    pos[i, 1] = ty
    src[i, 0] = px
    src[i, 1] = py
    moved[i] = stamp


@njit(cache=True, inline="always")
def _waiter(x, y, m, w, h, wgrid, occ, skey):
    """The robot on the neighbour ``MOVES[m]`` of the vacated cell ``(x, y)`` when it
    waits this step (``skey``) for a move onto ``(x, y)`` it rated better than
    staying (its entry in ``wgrid``); else -1."""
    qx = x + _DX[m]
    qy = y + _DY[m]
    if qx < 0 or qy < 0 or qx >= w or qy >= h:
        return -1
    e = wgrid[qy, qx]
    if (e & ~0xFF) != skey or (e >> (_OPP[m] - 1)) & 1 == 0:
        return -1
    return occ[qy, qx]


# rows of the ``lists`` scratch array (each (n,) robot indices): the one-thread kernel's
# deciders and next deciders; each thread's deciders, winners and claims of a round
L_ACT, L_LOSE = range(2)
T_ACT, T_WIN, T_CLAIM = range(3)
# rows of ``counts`` (per thread) and slots of ``shared`` (int64, written by thread 0)
C_ACT, C_BEST, C_TIME = range(3)
S_LEADER, S_GBX, S_GBY, S_LX, S_LY, S_STOP, S_RNG_HI, S_RNG_LO = range(8)
SHARED_SIZE = 16


@njit(cache=True, nogil=True, inline="always")
def _span(t, nt, m):
    """The part ``[lo, hi)`` of ``range(m)`` that thread ``t`` of ``nt`` takes."""
    return t * m // nt, (t + 1) * m // nt


@njit(cache=True, nogil=True, inline="always")
def _better_leader(p, i, q, j, pos, gx, gy):
    """True if robot ``i`` (power ``p``) beats robot ``j`` (power ``q``) as leader, ``j < i``:
    higher power, then nearer the goal (squared distance), then the lower index."""
    if p != q:
        return p > q
    ex = pos[i, 0] - gx
    ey = pos[i, 1] - gy
    fx = pos[j, 0] - gx
    fy = pos[j, 1] - gy
    return ex * ex + ey * ey < fx * fx + fy * fy


@njit(cache=True, nogil=True)
def swarm_steps(tid, nt, bar, shared, counts, cuts, lists, bitmap, rs, power, legal, goal_status, visited, occ, rmap,
                pos, vel, pbest, pbp, pnow, src, moved, rwin, tgt, clash, wgrid, taken, choice, r0, ivars,
                fpar, trail, leaders, frames, frame_every, max_steps, gdist, gextra):
    """Up to ``max_steps`` steps of the swarm, in place; returns ``(steps, status)``.

    Run by ``nt`` threads at once, thread ``tid`` of them (``0 <= tid < nt``),
    all with the same arrays (:class:`FastSwarm` starts them); ``bar`` (int64
    (16,), zeros), ``shared`` (int64 (SHARED_SIZE,)), ``counts`` (int64 (8, nt)),
    ``cuts`` (int64 (nt + 1,): the threads' robots in round 1), ``lists``
    (int64 (nt, 3, n)) and ``bitmap`` (uint64 (nt, n // 64 + 1), zeros) are
    theirs. More than one thread needs a PCG64 ``rs``. The result does not
    depend on ``nt`` or ``cuts``: every robot's draws and decision are its own
    and read only what the round started with, a cell keeps the least claim
    whatever the order of the claims, a robot decides at most once a round
    (``taken``, claimed atomically), and the leader is merged in index order
    by thread 0.

    Each step is :func:`swarmpath.swarm.step`, bit for bit:

    1. draws ``u``, then ``r1`` ``(n, 2)``, then ``r2`` ``(n, 2)`` (with PCG64 each
       thread jumps to its robots' draws in both streams; else thread 0 draws
       them all into ``r0`` first);
    2. thread 0 moves the leader (:func:`_leader_move`);
    3. round 1: every robot's personal best, velocity (Eq. 5.4, clipped) and
       decision (:func:`_choose`, its robots split between the threads, each
       reading the same snapshot), each claim staked at once (:func:`_stake`);
       then each thread resolves and applies its own claims (:func:`_resolve`);
    4. later rounds re-decide only the robots whose decision can change: those
       that lost a claim, and the waiting robots beside a cell vacated in the
       round before that they rated better than staying (``wgrid``); each
       thread lists its own losers and the robots it woke (in index order, for
       the memory's sake), and the threads split the lists evenly: no merge,
       four barriers a round;
    5. the power at the new cells and the next leader (highest power; ties: the
       nearest the goal, then the lowest index), each thread over its robots.

    ``status`` is ``RAN`` (all steps done), ``GOAL`` (the leader reached a cell
    with ``goal_status`` 1), ``ASK_GOAL`` (the leader is on a cell of unknown
    status, -1: the caller decides) or ``FRAMES_FULL``. Step ``s`` of the call
    writes the leader's cell to ``trail[s]`` and its index to ``leaders[s]``;
    every ``frame_every``-th step (0: none) the positions go to ``frames``.
    ``pnow`` holds the power at the positions, ``ivars[I_LEADER]`` the leader
    of the next step; the per-robot and per-round stamps live in ``ivars``.
    """
    n = pos.shape[0]
    h, w = occ.shape
    gx = ivars[I_GX]
    gy = ivars[I_GY]
    rounds = ivars[I_ROUNDS]
    check_goal = ivars[I_CHECK_GOAL] != 0
    guided = ivars[I_GUIDED] != 0
    has_extra = gextra.shape[0] == occ.shape[0] and gextra.shape[1] == occ.shape[1]
    track = ivars[I_VISITED] != 0
    inertia, c1, c2, vmax = fpar[0], fpar[1], fpar[2], fpar[3]
    lead = ivars[I_LEADER]
    k = ivars[I_STEP]
    stamp = ivars[I_STAMP]
    rstamp = ivars[I_ROUND_STAMP]
    nf = ivars[I_FRAMES]
    free = np.empty(8, dtype=np.int64)
    st = rng_load(rs)
    skips = rng_can_skip(st)
    status = RAN
    done = 0
    pnow_l = 0.0
    for _ in range(max_steps):
        k += 1
        stamp += 1
        skey = np.int32((stamp & 0x7FFFFF) << 8)  # a waiting robot's cell: skey | its better moves >> 1
        if tid == 0:
            L = lead
            lx = pos[L, 0]
            ly = pos[L, 1]
            # the draws: u for the leader, then r1 (n, 2), then r2 (n, 2)
            st, u = rng_draw(st)
            shared[S_RNG_HI], shared[S_RNG_LO] = rng_words(st)
            if skips:
                st = rng_skip(st, 4 * n)
            else:
                for c in range(2):
                    for i in range(n):
                        st, r0[i, 2 * c] = rng_draw(st)
                        st, r0[i, 2 * c + 1] = rng_draw(st)
            # the leader (5.3 STEP 1-6)
            best = _leader_move(lx, ly, u, legal, power, occ, free, guided, has_extra, gdist, gextra)
            gbx = lx
            gby = ly
            if best != 0:
                gbx = lx + _DX[best]
                gby = ly + _DY[best]
                _move_robot(L, lx, ly, gbx, gby, occ, wgrid, rmap, pos, src, moved, stamp)
                pnow_l = power[gby, gbx]
                if track:
                    visited[gby, gbx] = True
            else:
                pnow_l = pnow[L]
            shared[S_LEADER] = L
            shared[S_LX] = lx
            shared[S_LY] = ly
            shared[S_GBX] = gbx
            shared[S_GBY] = gby
        barrier(bar, nt)
        L = shared[S_LEADER]
        lo_i = cuts[tid]  # this thread's robots in round 1
        hi_i = cuts[tid + 1]
        lx = shared[S_LX]
        ly = shared[S_LY]
        gbx = shared[S_GBX]
        gby = shared[S_GBY]
        # round 1, fused with personal bests and velocities (5.4 Steps 2, 4, 5)
        rstamp += 1
        base = rng_at(st, shared[S_RNG_HI], shared[S_RNG_LO])
        sa = rng_skip(base, 2 * lo_i)
        sb = rng_skip(base, 2 * n + 2 * lo_i)
        mine = lists[tid]  # this thread's deciders, winners and claims of a round
        ncl = 0
        t_dec = _cycles()
        for i in range(lo_i, hi_i):
            if skips:
                sa, a0 = rng_draw(sa)
                sa, a1 = rng_draw(sa)
                sb, b0 = rng_draw(sb)
                sb, b1 = rng_draw(sb)
            else:
                a0 = r0[i, 0]
                a1 = r0[i, 1]
                b0 = r0[i, 2]
                b1 = r0[i, 3]
            if i == L:
                if pnow[i] > pbp[i]:
                    pbp[i] = pnow[i]
                    pbest[i, 0] = lx
                    pbest[i, 1] = ly
                vel[i, 0] = float(gbx - lx)
                vel[i, 1] = float(gby - ly)
                continue
            px = pos[i, 0]
            py = pos[i, 1]
            if pnow[i] > pbp[i]:  # (inline: as an inlined function this step ran 2.6 times slower)
                pbp[i] = pnow[i]
                pbest[i, 0] = px
                pbest[i, 1] = py
            vx = inertia * vel[i, 0] + c1 * a0 * (pbest[i, 0] - px) + c2 * b0 * (gbx - px)
            vy = inertia * vel[i, 1] + c1 * a1 * (pbest[i, 1] - py) + c2 * b1 * (gby - py)
            sp = math.sqrt(vx * vx + vy * vy)
            if sp > vmax:
                f = vmax / sp
                vx = vx * f
                vy = vy * f
            vel[i, 0] = vx
            vel[i, 1] = vy
            c, mask = _choose(px, py, px + vx, py + vy, np.int64(legal[py, px]), rmap, occ, moved, src, stamp)
            if c == 0:
                if mask != 0:  # waiting for a better cell
                    wgrid[py, px] = skey | (mask >> 1)
                continue
            ncl = _decided(i, n, nt, ncl, px, py, c, occ, rwin, tgt, rstamp, choice, mine[T_CLAIM])
        counts[C_TIME, tid] = _cycles() - t_dec
        barrier(bar, nt)
        if tid == 0:
            pnow[L] = pnow_l
        r = 1
        while True:
            # each thread resolves its claims, then applies its winners (distinct cells);
            # its losers are the first of its deciders of the next round
            qstamp = rstamp + 1
            nwin = 0
            nact = 0
            for q in range(ncl):
                i = mine[T_CLAIM, q]
                res = _resolve(i, n, pos[i, 0], pos[i, 1], choice[i], occ, rwin, tgt, rstamp)
                mine[T_WIN, nwin] = i  # kept when res != 0
                mine[T_ACT, nact] = i  # kept when res != 1
                clash[i] = res == 2
                nwin += res != 0
                keep = res != 1
                taken[i] = qstamp if keep else taken[i]  # (seen by the other threads' wake-ups, after the barrier)
                nact += keep
            barrier(bar, nt)
            for t in range(nwin):
                i = mine[T_WIN, t]
                tx = tgt[i, 0]
                ty = tgt[i, 1]
                if clash[i]:
                    occ[ty, tx] = -1
                    continue
                _move_robot(i, pos[i, 0], pos[i, 1], tx, ty, occ, wgrid, rmap, pos, src, moved, stamp)
                pnow[i] = power[ty, tx]
                if track:
                    visited[ty, tx] = True
            if r >= rounds:
                break
            barrier(bar, nt)
            # the waiting robots beside a cell this thread's winners vacated, that they
            # rated better than staying; each taken once, by the first thread to see it
            for t in range(nwin):
                i = mine[T_WIN, t]
                if clash[i]:
                    continue
                vx0 = src[i, 0]
                vy0 = src[i, 1]
                for m in range(1, 9):
                    j = _waiter(vx0, vy0, m, w, h, wgrid, occ, skey)
                    if j >= 0 and taken[j] != qstamp and _atomic_xchg(taken, j, qstamp) != qstamp:
                        mine[T_ACT, nact] = j
                        nact += 1
            _in_order(mine[T_ACT], nact, bitmap[tid])
            counts[C_ACT, tid] = nact
            barrier(bar, nt)
            # the threads' lists, one after another, split evenly between them (the
            # crowd's front, where robots move and lose, is often one thread's)
            total = 0
            for t in range(nt):
                total += counts[C_ACT, t]
            if total == 0:
                break
            r += 1
            rstamp += 1
            ncl = 0
            q0, q1 = _span(tid, nt, total)
            before = 0  # the deciders listed by the threads before thread t
            for t in range(nt):
                cnt = counts[C_ACT, t]
                for q in range(max(q0 - before, 0), min(q1 - before, cnt)):
                    i = lists[t, T_ACT, q]
                    px = pos[i, 0]
                    py = pos[i, 1]
                    c, mask = _choose(px, py, px + vel[i, 0], py + vel[i, 1], np.int64(legal[py, px]), rmap, occ,
                                      moved, src, stamp)
                    if c == 0:
                        if mask != 0:
                            wgrid[py, px] = skey | (mask >> 1)
                        continue
                    ncl = _decided(i, n, nt, ncl, px, py, c, occ, rwin, tgt, rstamp, choice, mine[T_CLAIM])
                before += cnt
            barrier(bar, nt)
        barrier(bar, nt)
        # the next leader: highest power; ties: nearest the goal, then lowest index
        bi = lo_i
        for i in range(lo_i + 1, hi_i):
            if _better_leader(pnow[i], i, pnow[bi], bi, pos, gx, gy):
                bi = i
        counts[C_BEST, tid] = bi
        barrier(bar, nt)
        if tid == 0:
            lead = counts[C_BEST, 0]
            for t in range(1, nt):
                j = counts[C_BEST, t]
                if j < n and _better_leader(pnow[j], j, pnow[lead], lead, pos, gx, gy):
                    lead = j
            tx = pos[lead, 0]
            ty = pos[lead, 1]
            trail[done, 0] = tx
            trail[done, 1] = ty
            leaders[done] = lead
            if frame_every > 0 and k % frame_every == 0:
                for i in range(n):
                    frames[nf, i, 0] = pos[i, 0]
                    frames[nf, i, 1] = pos[i, 1]
                nf += 1
            ivars[I_USED] = L
            stop = RAN
            if check_goal:
                g = goal_status[ty, tx]
                if g == 1:
                    stop = GOAL
                elif g < 0:
                    stop = ASK_GOAL
            if stop == RAN and frame_every > 0 and nf == frames.shape[0]:
                stop = FRAMES_FULL
            shared[S_STOP] = stop
            if nt > 1:
                _rebalance(nt, n, cuts, counts)
        done += 1
        barrier(bar, nt)
        if shared[S_STOP] != RAN:
            status = shared[S_STOP]
            break
    if tid == 0:
        rng_save(st, rs)
        ivars[I_LEADER] = lead
        ivars[I_STEP] = k
        ivars[I_STAMP] = stamp
        ivars[I_ROUND_STAMP] = rstamp
        ivars[I_FRAMES] = nf
    return done, status


@njit(cache=True, inline="always")
def _claim(i, n, px, py, choice, occ, rwin, tgt, rstamp):
    """Claim the target of robot ``i`` for this round (``i - n - 2``, as
    :func:`_stake`); returns 0 lost the cell (a lower index claimed it), 1 won, 2
    won but crosses a lower-index winner on the other diagonal of its 2 x 2 block
    (so it does not move).

    Without a branch on the outcome (:func:`_crosses`; a store that changes
    nothing writes the old value; ``tgt`` is read only where ``rwin`` says the
    robot won)."""
    tx = px + _DX[choice]
    ty = py + _DY[choice]
    old = occ[ty, tx]
    free = old == -1
    occ[ty, tx] = np.int32(i - n - 2) if free else old
    rwin[i] = rstamp if free else rwin[i]
    tgt[i, 0] = tx
    tgt[i, 1] = ty
    return np.int64(free) * (1 + np.int64(_crosses(i, n, px, py, tx, ty, choice, occ, rwin, tgt, rstamp)))


@njit(cache=True)
def swarm_steps_serial(rs, power, legal, goal_status, visited, occ, rmap, pos, vel, pbest, pbp, pnow, src, moved, rwin, tgt,
                clash, wgrid, taken, bitmap, act, nxt, winners, r0, ivars, fpar, trail, leaders, frames,
                frame_every, max_steps, gdist, gextra):
    """Up to ``max_steps`` steps of the swarm on one thread, in place; returns
    ``(steps, status)``: :func:`swarm_steps` for one thread, fused (each claim made
    and decided at once, in index order; cells claimed ``i - n - 2``), which is the
    faster one thread.

    Each step is :func:`swarmpath.swarm.step`, bit for bit:

    1. draws ``u``, then ``r1`` ``(n, 2)``, then ``r2`` ``(n, 2)`` (with PCG64 the
       ``r2`` stream is jumped to and drawn beside ``r1``, robot by robot);
    2. the leader scans its neighbours and moves (5.3 STEP 1-6; with
       ``ivars[I_GUIDED]`` the shortest climb of :func:`swarmpath.swarm.leader_move`,
       ``gdist`` and ``gextra`` being the guide's ``distance`` and ``extra``);
    3. one pass over the robots: personal best, velocity (Eq. 5.4, clipped) and
       the round 1 decision, claiming target cells in ascending index order
       (see :func:`_claim`);
    4. later rounds re-decide only the robots that lost a claim and the waiting
       robots beside a cell vacated in the round before, and only through a
       move they rated better than staying: a cell that became held or crossed
       only adds to what blocks a waiting robot, and a crossing lasts the step;
    5. the power at the new cells and the next leader (highest power; ties: the
       nearest the goal, then the lowest index).

    ``status`` is ``RAN`` (all steps done), ``GOAL`` (the leader reached a cell
    with ``goal_status`` 1), ``ASK_GOAL`` (the leader is on a cell of unknown
    status, -1: the caller decides) or ``FRAMES_FULL``. Step ``s`` of the call
    writes the leader's cell to ``trail[s]`` and its index to ``leaders[s]``;
    every ``frame_every``-th step (0: none) the positions go to ``frames``.
    ``pnow`` holds the power at the positions, ``ivars[I_LEADER]`` the leader
    of the next step; the per-robot and per-round stamps live in ``ivars``.
    """
    n = pos.shape[0]
    h, w = occ.shape
    gx = ivars[I_GX]
    gy = ivars[I_GY]
    rounds = ivars[I_ROUNDS]
    check_goal = ivars[I_CHECK_GOAL] != 0
    guided = ivars[I_GUIDED] != 0
    has_extra = gextra.shape[0] == occ.shape[0] and gextra.shape[1] == occ.shape[1]
    track = ivars[I_VISITED] != 0
    inertia, c1, c2, vmax = fpar[0], fpar[1], fpar[2], fpar[3]
    lead = ivars[I_LEADER]
    k = ivars[I_STEP]
    stamp = ivars[I_STAMP]
    rstamp = ivars[I_ROUND_STAMP]
    nf = ivars[I_FRAMES]
    free = np.empty(8, dtype=np.int64)
    st = rng_load(rs)
    skips = rng_can_skip(st)
    status = RAN
    done = 0
    for _ in range(max_steps):
        k += 1
        stamp += 1
        skey = np.int32((stamp & 0x7FFFFF) << 8)  # a waiting robot's cell: skey | its better moves >> 1
        L = lead
        lx = pos[L, 0]
        ly = pos[L, 1]
        # the draws: u for the leader, then r1 (n, 2), then r2 (n, 2)
        st, u = rng_draw(st)
        sa = st
        if skips:
            st = rng_skip(st, 2 * n)
        else:
            for i in range(n):
                st, r0[i, 0] = rng_draw(st)
                st, r0[i, 1] = rng_draw(st)
        # the leader (5.3 STEP 1-6)
        best = _leader_move(lx, ly, u, legal, power, occ, free, guided, has_extra, gdist, gextra)
        gbx = lx
        gby = ly
        if best != 0:
            gbx = lx + _DX[best]
            gby = ly + _DY[best]
            _move_robot(L, lx, ly, gbx, gby, occ, wgrid, rmap, pos, src, moved, stamp)
            pnow_l = power[gby, gbx]
            if track:
                visited[gby, gbx] = True
        else:
            pnow_l = pnow[L]
        # round 1, fused with personal bests and velocities (5.4 Steps 2, 4, 5)
        rstamp += 1
        na = 0
        nw = 0
        for i in range(n):
            if skips:
                sa, a0 = rng_draw(sa)
                sa, a1 = rng_draw(sa)
            else:
                a0 = r0[i, 0]
                a1 = r0[i, 1]
            st, b0 = rng_draw(st)
            st, b1 = rng_draw(st)
            if i == L:
                if pnow[i] > pbp[i]:
                    pbp[i] = pnow[i]
                    pbest[i, 0] = lx
                    pbest[i, 1] = ly
                vel[i, 0] = float(gbx - lx)
                vel[i, 1] = float(gby - ly)
                continue
            px = pos[i, 0]
            py = pos[i, 1]
            if pnow[i] > pbp[i]:  # (inline: as an inlined function this step ran 2.6 times slower)
                pbp[i] = pnow[i]
                pbest[i, 0] = px
                pbest[i, 1] = py
            vx = inertia * vel[i, 0] + c1 * a0 * (pbest[i, 0] - px) + c2 * b0 * (gbx - px)
            vy = inertia * vel[i, 1] + c1 * a1 * (pbest[i, 1] - py) + c2 * b1 * (gby - py)
            sp = math.sqrt(vx * vx + vy * vy)
            if sp > vmax:
                f = vmax / sp
                vx = vx * f
                vy = vy * f
            vel[i, 0] = vx
            vel[i, 1] = vy
            choice, mask = _choose(px, py, px + vx, py + vy, np.int64(legal[py, px]), rmap, occ, moved, src, stamp)
            if choice == 0:
                if mask != 0:  # waiting for a better cell
                    wgrid[py, px] = skey | (mask >> 1)
                continue
            res = _claim(i, n, px, py, choice, occ, rwin, tgt, rstamp)
            winners[nw] = i  # kept when res != 0
            nw += res != 0
            clash[i] = res == 2
            nxt[na] = i  # kept when res != 1: taken (the next round's stamp), not also woken
            lose = res != 1
            taken[i] = rstamp + 1 if lose else taken[i]
            na += lose
        pnow[L] = pnow_l
        # apply each round's winners; later rounds
        r = 1
        while True:
            for t in range(nw):
                i = winners[t]
                tx = tgt[i, 0]
                ty = tgt[i, 1]
                if clash[i]:
                    occ[ty, tx] = -1
                    continue
                _move_robot(i, pos[i, 0], pos[i, 1], tx, ty, occ, wgrid, rmap, pos, src, moved, stamp)
                pnow[i] = power[ty, tx]
                if track:
                    visited[ty, tx] = True
            if r >= rounds:
                break
            # the waiting robots beside a vacated cell that they rated better than staying
            qstamp = rstamp + 1
            for t in range(nw):
                i = winners[t]
                if clash[i]:
                    continue
                vx0 = src[i, 0]
                vy0 = src[i, 1]
                for m in range(1, 9):
                    j = _waiter(vx0, vy0, m, w, h, wgrid, occ, skey)
                    if j >= 0 and taken[j] != qstamp:
                        taken[j] = qstamp
                        nxt[na] = j
                        na += 1
            if na == 0:
                break
            _in_order(nxt, na, bitmap)  # (each once: the losers and the woken are taken)
            r += 1
            rstamp += 1
            act, nxt = nxt, act
            count = na
            na = 0
            nw = 0
            for t in range(count):
                i = act[t]
                px = pos[i, 0]
                py = pos[i, 1]
                choice, mask = _choose(px, py, px + vel[i, 0], py + vel[i, 1], np.int64(legal[py, px]), rmap, occ,
                                       moved, src, stamp)
                if choice == 0:
                    if mask != 0:
                        wgrid[py, px] = skey | (mask >> 1)
                    continue
                res = _claim(i, n, px, py, choice, occ, rwin, tgt, rstamp)
                winners[nw] = i
                nw += res != 0
                clash[i] = res == 2
                nxt[na] = i
                lose = res != 1
                taken[i] = rstamp + 1 if lose else taken[i]
                na += lose
        # the next leader: highest power; ties: nearest the goal, then lowest index
        bestp = pnow[0]
        lead = 0
        bd = -1
        for i in range(1, n):
            p = pnow[i]
            if p > bestp:
                bestp = p
                lead = i
                bd = -1
            elif p == bestp:
                if bd < 0:
                    ex = pos[lead, 0] - gx
                    ey = pos[lead, 1] - gy
                    bd = ex * ex + ey * ey
                ex = pos[i, 0] - gx
                ey = pos[i, 1] - gy
                d2 = ex * ex + ey * ey
                if d2 < bd:
                    lead = i
                    bd = d2
        tx = pos[lead, 0]
        ty = pos[lead, 1]
        trail[done, 0] = tx
        trail[done, 1] = ty
        leaders[done] = lead
        done += 1
        if frame_every > 0 and k % frame_every == 0:
            for i in range(n):
                frames[nf, i, 0] = pos[i, 0]
                frames[nf, i, 1] = pos[i, 1]
            nf += 1
        ivars[I_USED] = L
        if check_goal:
            g = goal_status[ty, tx]
            if g == 1:
                status = GOAL
                break
            if g < 0:
                status = ASK_GOAL
                break
        if frame_every > 0 and nf == frames.shape[0]:
            status = FRAMES_FULL
            break
    rng_save(st, rs)
    ivars[I_LEADER] = lead
    ivars[I_STEP] = k
    ivars[I_STAMP] = stamp
    ivars[I_ROUND_STAMP] = rstamp
    ivars[I_FRAMES] = nf
    return done, status



@njit(cache=True, nogil=True)
def _rebalance(nt, n, cuts, counts):
    """Thread 0: move the cuts between the threads' robots of round 1 so that each
    would have taken the same time in the last step (cost per robot taken constant
    over each thread's part; half way there, against jitter). Only the work's split
    changes, never a result."""
    total = 0.0
    for t in range(nt):
        if counts[C_TIME, t] <= 0 or cuts[t + 1] <= cuts[t]:
            return
        total += counts[C_TIME, t]
    new = np.empty(nt + 1, dtype=np.int64)
    t = 0
    acc = 0.0  # time of the parts before part t
    for c in range(1, nt):
        goal = total * c / nt
        while acc + counts[C_TIME, t] < goal:
            acc += counts[C_TIME, t]
            t += 1
        rate = counts[C_TIME, t] / (cuts[t + 1] - cuts[t])
        new[c] = cuts[t] + int((goal - acc) / rate)
    for c in range(1, nt):
        cut = (cuts[c] + new[c]) // 2
        cuts[c] = min(max(cut, cuts[c - 1]), n)


def leader_index(power_at: np.ndarray, positions: np.ndarray, goal_cell: tuple[int, int]) -> int:
    """:func:`swarmpath.swarm.leader_of` (the same rule, the kernel's loop)."""
    from .swarm import leader_of

    return leader_of(power_at, positions, goal_cell)


class FastSwarm:
    """The swarm's arrays for the compiled step; advances in place.

    Parameters
    ----------
    world : Arena2D
        Power, legal move bits, goal cell.
    state : SwarmState
        The start state (copied, never changed).
    params : SwarmParams
        PSO parameters.
    occupancy : int32 (H, W) or None
        Robot index per cell (-1 empty), matching ``state.positions``; used and
        updated in place when given.
    threads : int or None
        Threads that step the swarm together (None: :func:`swarm_threads`); the
        results are the same for any count. Other bit generators than PCG64 use one.
    """

    def __init__(self, world, state, params, occupancy: np.ndarray | None = None, threads: int | None = None):
        self.threads = threads
        self.world = world
        self.params = params
        self.power = np.ascontiguousarray(world.power, dtype=np.float64)
        self.legal = np.ascontiguousarray(world.legal, dtype=np.uint16)
        pos = np.array(state.positions, dtype=np.int64, order="C", copy=True)
        n = len(pos)
        h, w = self.power.shape
        if occupancy is None:
            occupancy = np.full((h, w), -1, dtype=np.int32)
            occupancy[pos[:, 1], pos[:, 0]] = np.arange(n, dtype=np.int32)
        self.occupancy = occupancy
        # 1 where a robot is, padded by one cell: rmap[y + 1, x + 1] for (x, y)
        self.rmap = np.zeros((h + 2, w + 2), dtype=np.uint8)
        self.rmap[pos[:, 1] + 1, pos[:, 0] + 1] = 1
        self.pos = pos
        self.vel = np.array(state.velocities, dtype=np.float64, order="C", copy=True)
        self.pbest = np.array(state.pbest, dtype=np.int64, order="C", copy=True)
        self.pbp = np.array(state.pbest_power, dtype=np.float64, order="C", copy=True)
        self.pnow = self.power[pos[:, 1], pos[:, 0]].copy()
        self.src = np.zeros((n, 2), dtype=np.int64)
        self.moved = np.zeros(n, dtype=np.int64)
        self.rwin = np.zeros(n, dtype=np.int64)
        self.tgt = np.zeros((n, 2), dtype=np.int64)
        self.clash = np.zeros(n, dtype=np.bool_)
        # per cell: (step stamp mod 2**23) << 8 | better moves >> 1 of the robot waiting there
        self.wgrid = np.zeros((h, w), dtype=np.int32)
        # per robot: the round stamp it was last listed to decide in (both kernels)
        self.taken = np.zeros(n, dtype=np.int64)
        self.bitmap = np.zeros((1, n // 64 + 1), dtype=np.uint64)  # a bit per robot, to list robots in order
        self.choice = np.zeros(n, dtype=np.int64)
        self.lists = np.zeros((1, 3, n), dtype=np.int64)  # per thread: T_ACT, T_WIN, T_CLAIM (L_ACT, L_LOSE)
        self.winners = np.zeros(n, dtype=np.int64)
        self.r0 = np.zeros((n, 4), dtype=np.float64)
        self.shared = np.zeros(SHARED_SIZE, dtype=np.int64)
        self.cuts = np.array([0, n], dtype=np.int64)  # the threads' robots in round 1
        self._probe: dict[int, float] | None = None  # seconds per step by thread count, once measured
        self._since_probe = 0
        self.ivars = np.zeros(I_SIZE, dtype=np.int64)
        self.ivars[I_GX], self.ivars[I_GY] = world.goal_cell
        self.ivars[I_LEADER] = leader_index(self.pnow, pos, world.goal_cell)
        self.ivars[I_USED] = state.leader
        self.step0 = int(state.step)
        self.ivars[I_ROUNDS] = params.rounds
        self.fpar = np.array([params.inertia, params.c1, params.c2, params.v_max], dtype=np.float64)
        guide = getattr(world, "guide", None)
        self.ivars[I_GUIDED] = guide is not None
        if guide is None:
            self.gdist = self.gextra = np.zeros((1, 1), dtype=np.float64)
        else:
            self.gdist = np.ascontiguousarray(guide.distance, dtype=np.float64)
            self.gextra = (np.zeros((1, 1), dtype=np.float64) if guide.extra is None
                           else np.ascontiguousarray(guide.extra, dtype=np.float64))
        self._none2 = np.zeros((1, 1), dtype=np.bool_)
        self._none_goal = np.zeros((1, 1), dtype=np.int8)
        self._no_frames = np.zeros((1, n, 2), dtype=np.int32)

    @property
    def steps(self) -> int:
        """Steps run so far by this engine."""
        return int(self.ivars[I_STEP])

    @property
    def leader(self) -> int:
        """The leader of the next step (the robot of highest power now)."""
        return int(self.ivars[I_LEADER])

    def advance(self, rng: np.random.Generator, max_steps: int, *, trail: np.ndarray, leaders: np.ndarray,
                goal_status: np.ndarray | None = None, visited: np.ndarray | None = None,
                frames: np.ndarray | None = None, frame_every: int = 0) -> tuple[int, int, int]:
        """Run up to ``max_steps`` steps; returns ``(steps, status, frames written)``.

        ``trail`` ``(>= max_steps, 2)`` and ``leaders`` receive the leader after
        each step; ``goal_status`` int8 ``(H, W)`` (1 goal, 0 not, -1 unknown) stops
        the run; ``visited`` bool ``(H, W)`` is marked with every cell entered;
        ``frames`` int32 ``(F, n, 2)`` receives the positions every
        ``frame_every``-th step.
        """
        iv = self.ivars
        iv[I_CHECK_GOAL] = goal_status is not None
        iv[I_VISITED] = visited is not None
        iv[I_FRAMES] = 0
        link = RngLink(rng)
        rs = link.load()
        goal = self._none_goal if goal_status is None else goal_status
        seen = self._none2 if visited is None else visited
        fbuf = self._no_frames if frames is None else frames
        every = frame_every if frames is not None else 0
        nt = 1 if not link.pcg else (swarm_threads(len(self.pos)) if self.threads is None else int(self.threads))
        done, status = 0, RAN
        while done < max_steps and status == RAN:
            # both kernels leave the same state after every step, so a call may
            # switch between them at a step boundary: threads when they pay here
            use, block = self._plan_threads(nt, max_steps - done)
            t = time.perf_counter()
            steps, status = self._run(use, rs, goal, seen, fbuf, every, block, trail[done:], leaders[done:])
            self._timed(use, steps, time.perf_counter() - t)
            done += steps
        link.store(rs)
        return int(done), int(status), int(iv[I_FRAMES])

    #: Steps each way when the threads are (re)measured, steps between measurements,
    #: and steps before the first (short runs trust the threads and never pay a probe).
    PROBE_STEPS, PROBE_EVERY, PROBE_FIRST = 16, 1024, 256
    #: One thread is taken instead only when the threads are this much slower (a busy
    #: machine makes them several times slower; short probes are noisy).
    PROBE_MARGIN = 1.3

    def _plan_threads(self, nt: int, left: int) -> tuple[int, int]:
        """``(threads, steps)`` for the next block: with ``nt > 1`` the threads are
        compared with one thread now and then on a few steps each (a shared or busy
        machine can make the threads' barriers cost more than they save)."""
        if nt == 1 or self.threads is not None or left < 4 * self.PROBE_STEPS:
            return nt, left
        if self._probe is None:  # not measured yet: the threads, up to the first measurement
            if self._since_probe < self.PROBE_FIRST:
                return nt, min(left, self.PROBE_FIRST - self._since_probe)
            self._since_probe = self.PROBE_EVERY
        if self._since_probe >= self.PROBE_EVERY:
            self._probe = {}
            self._since_probe = 0
        for mode in (nt, 1):
            if mode not in self._probe:
                return mode, self.PROBE_STEPS
        best = 1 if self._probe[nt] > self.PROBE_MARGIN * self._probe[1] else nt
        return best, min(left, self.PROBE_EVERY - self._since_probe)

    def _timed(self, use: int, steps: int, seconds: float) -> None:
        self._since_probe += steps
        if steps and self._probe is not None and use not in self._probe:
            self._probe[use] = seconds / steps

    def _run(self, nt, rs, goal, seen, fbuf, every, max_steps, trail, leaders):
        iv = self.ivars
        n = len(self.pos)
        if self.lists.shape[0] < nt:  # per-thread scratch; the one-thread kernel takes row 0
            self.lists = np.zeros((nt, 3, n), dtype=np.int64)
            self.bitmap = np.zeros((nt, n // 64 + 1), dtype=np.uint64)
        if nt == 1:
            return swarm_steps_serial(
                rs, self.power, self.legal, goal, seen, self.occupancy, self.rmap, self.pos, self.vel, self.pbest,
                self.pbp, self.pnow, self.src, self.moved, self.rwin, self.tgt, self.clash, self.wgrid, self.taken,
                self.bitmap[0], self.lists[0, L_ACT], self.lists[0, L_LOSE], self.winners, self.r0, iv, self.fpar,
                trail, leaders, fbuf, every, max_steps, self.gdist, self.gextra)
        if len(self.cuts) != nt + 1:
            self.cuts = (np.arange(nt + 1, dtype=np.int64) * n) // nt
        args = (self.lists, self.bitmap, rs, self.power, self.legal, goal, seen, self.occupancy, self.rmap, self.pos,
                self.vel, self.pbest, self.pbp, self.pnow, self.src, self.moved, self.rwin, self.tgt, self.clash,
                self.wgrid, self.taken, self.choice, self.r0, iv, self.fpar, trail, leaders, fbuf, every, max_steps,
                self.gdist, self.gextra)
        bar = np.zeros(16, dtype=np.int64)
        counts = np.zeros((8, nt), dtype=np.int64)
        helpers = [threading.Thread(target=swarm_steps, args=(t, nt, bar, self.shared, counts, self.cuts, *args),
                                    daemon=True, name=f"swarmpath-step-{t}")
                   for t in range(1, nt)]
        for t in helpers:
            t.start()
        try:
            return swarm_steps(0, nt, bar, self.shared, counts, self.cuts, *args)
        finally:
            for t in helpers:
                t.join()

    def state(self):
        """The current :class:`~swarmpath.swarm.SwarmState` (copies), as
        :func:`swarmpath.swarm.step` returns it: ``leader`` is the leader of the last step."""
        from .swarm import SwarmState

        return SwarmState(self.pos.copy(), self.vel.copy(), self.pbest.copy(), self.pbp.copy(),
                          int(self.ivars[I_USED]), self.step0 + int(self.ivars[I_STEP]))


#: Swarms of at least this many robots are stepped by more than one thread.
PARALLEL_ROBOTS = 4096


_LIMIT = threading.local()


@contextmanager
def one_thread_per_run():
    """In this block, this thread's swarms step on one thread (runs that already
    share the cores, such as bench workers, must not also spin on each other's)."""
    old = getattr(_LIMIT, "one", False)
    _LIMIT.one = True
    try:
        yield
    finally:
        _LIMIT.one = old


def swarm_threads(n: int) -> int:
    """Threads :class:`FastSwarm` steps ``n`` robots with: 1 below :data:`PARALLEL_ROBOTS`
    or inside :func:`one_thread_per_run`, else one per core (at most 2; the results
    are the same whatever the count). ``SWARMPATH_THREADS`` overrides the count
    (1 turns the threads off)."""
    env = os.environ.get("SWARMPATH_THREADS", "").strip()
    if env.isdigit() and int(env) >= 1:
        return min(int(env), 8)
    if n < PARALLEL_ROBOTS or getattr(_LIMIT, "one", False):
        return 1
    return min(2, _threads())


def fast_step(state, world, params, rng: np.random.Generator, occupancy: np.ndarray | None = None,
              threads: int | None = None):
    """One step with the compiled engine; the drop-in twin of :func:`swarmpath.swarm.step`
    (same arguments, same result bit for bit, ``occupancy`` updated in place)."""
    own = occupancy is None or occupancy.dtype != np.int32 or not occupancy.flags.c_contiguous
    occ = None if occupancy is None else (np.ascontiguousarray(occupancy, dtype=np.int32) if own else occupancy)
    eng = FastSwarm(world, state, params, occ, threads)
    trail = np.zeros((1, 2), dtype=np.int64)
    leaders = np.zeros(1, dtype=np.int64)
    eng.advance(rng, 1, trail=trail, leaders=leaders)
    if occupancy is not None and own:
        occupancy[...] = eng.occupancy
    return eng.state()
