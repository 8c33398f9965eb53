"""Threads inside one kernel: atomics, a spin barrier, and bit tricks.

LLVM intrinsics through numba's ``intrinsic``: sequentially consistent or
relaxed atomic read-modify-writes on int arrays, a sense-reversing spin
barrier (:func:`barrier`), the CPU cycle counter, count-trailing-zeros, and an
in-place sort of distinct robot indices through a bitmap (:func:`in_order`).

Platform guards: the spin loop's ``pause`` hint is the x86 instruction on
x86-64 and nothing elsewhere; a waiting thread gives its core away with POSIX
``sched_yield`` where the C library has it, and keeps spinning (with the hint)
where it has not. numba has no atomics or barrier of its own for code that runs
on plain Python threads (its ``prange`` threading layer cannot keep a swarm's
threads alive across the steps of a block), hence this module.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import platform

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.extending import intrinsic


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
def _atomic_fetch_add(typingctx, arr, idx, val):
    """``old = arr[idx]; arr[idx] = old + val`` (int64 array) as one atomic; returns ``old``."""
    sig = types.int64(arr, types.intp, types.int64)

    def codegen(context, builder, signature, args):
        ptr = _item_pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.atomic_rmw("add", ptr, args[2], "monotonic")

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
def _atomic_min(typingctx, arr, idx, val):
    """``old = arr[idx]; arr[idx] = min(old, val)`` (int64 array) as one atomic; returns ``old``.
    On the int64 view of non-negative float64 it is the float minimum (their bit patterns
    order as the numbers do)."""
    sig = types.int64(arr, types.intp, types.int64)

    def codegen(context, builder, signature, args):
        ptr = _item_pointer(context, builder, signature.args[0], args[0], args[1])
        return builder.atomic_rmw("min", ptr, args[2], "monotonic")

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
def in_order(ids, count, bitmap):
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


#: The spin loop's hint: x86's ``pause`` on x86-64, nothing on other machines.
_PAUSE = platform.machine().lower() in ("x86_64", "amd64", "i386", "i686", "x86")


@intrinsic
def _cpu_pause(typingctx):
    """The ``pause`` hint of a spin loop (x86); no instruction elsewhere."""
    sig = types.void()

    def codegen(context, builder, signature, args):
        if _PAUSE:
            fn = builder.module.declare_intrinsic("llvm.x86.sse2.pause", fnty=ir.FunctionType(ir.VoidType(), []))
            builder.call(fn, [])
        return context.get_dummy_value()

    return sig, codegen


def _has_sched_yield() -> bool:
    """Whether the C library this process runs on has POSIX ``sched_yield``."""
    try:
        lib = ctypes.CDLL(ctypes.util.find_library("c") or None)
        return hasattr(lib, "sched_yield")
    except OSError:  # pragma: no cover - no C library to load
        return False


#: A waiting thread gives its core away with ``sched_yield`` where there is one.
_YIELD = _has_sched_yield()
if _YIELD:
    _sched_yield = types.ExternalFunction("sched_yield", types.int32())
else:  # pragma: no cover - not POSIX: spin with the hint instead
    @njit(cache=True, nogil=True, inline="always")
    def _sched_yield():
        _cpu_pause()
        return 0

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
