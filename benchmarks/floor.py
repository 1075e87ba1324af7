"""The FLOP floor every speed target is a ratio to: an operation's FLOPs over this machine's matmul rate.

These machines are shared and their speed changes 2-4x from day to day, so a time alone says little.
`matmul_gflops()` times a single-thread fp32 512 x 512 matmul in the same run; `flops(fn)` counts an
operation's FLOPs with torch's `FlopCounterMode`; `floor_ms = flops / rate` is the time the operation
would take at matmul speed, and `time / floor_ms` is the ratio the benchmarks report (1.0 = at the floor).
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import torch
from torch.utils.flop_counter import FlopCounterMode


def matmul_gflops(size: int = 512, repeats: int = 200) -> float:
    """Single-thread fp32 GFLOP/s of a `size` x `size` matmul (median of `repeats`), on this machine now."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    a, b = torch.randn(size, size), torch.randn(size, size)
    for _ in range(10):
        a @ b
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        a @ b
        times.append(time.perf_counter() - start)
    torch.set_num_threads(threads)
    return 2 * size**3 / float(np.median(times)) / 1e9


def flops(fn: Callable[[], object]) -> int:
    """FLOPs torch counts for one call of `fn` (matmuls, convolutions, attention; elementwise ops are free).

    Counted with torch's fused transformer fast path off: the counter does not see inside the fused
    kernel (it would count a transformer encoder layer as free), so the layer is counted decomposed.
    """
    fastpath = torch.backends.mha.get_fastpath_enabled()
    torch.backends.mha.set_fastpath_enabled(False)
    try:
        with FlopCounterMode(display=False) as counter:
            fn()
    finally:
        torch.backends.mha.set_fastpath_enabled(fastpath)
    return int(counter.get_total_flops())


def floor_ms(count: int, gflops: float) -> float:
    """Milliseconds `count` FLOPs take at `gflops`."""
    return count / (gflops * 1e9) * 1e3
