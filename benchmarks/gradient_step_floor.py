"""How fast can one QMIX gradient step be on this machine? Its matrix products, timed alone.

    python benchmarks/gradient_step_floor.py [--threads 2] [--repeats 7] [--battle] [--no-retain-memory]

For each gradient step of ``benchmarks/train_throughput.py`` (ours and the epymarl-structured
reference on 128 full episodes x 51 indices x 2 agents; with ``--battle`` also ours on one
Battle-3m batch) this records every matrix product the step runs (``aten::mm``, ``addmm``,
``bmm`` with their shapes, from one profiled call), counts their FLOPs, and times each distinct
shape on its own, on preallocated contiguous tensors, best of ``--repeats`` timed batches. The
sum over the step's calls is its **GEMM floor**: what the step would cost if it did nothing but
its matrix products, each at its best isolated speed on this machine. A step can only beat it by
doing fewer FLOPs. The machine's best rate on a large square product is printed next to it.

The step's own time (median of ``--repeats`` calls) is measured in the same run.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from collections import Counter

import torch
import train_throughput as tt
from torch.profiler import ProfilerActivity, profile

from baselines.common.memory import retain_freed_memory

_GEMMS = ("aten::mm", "aten::addmm", "aten::bmm")


def matrix_products(step) -> Counter:
    """``Counter`` of ``(kind, (b, m, k, n))`` over the matrix products of one call of ``step``."""
    with profile(activities=[ProfilerActivity.CPU], record_shapes=True) as prof:
        step()
    calls: Counter = Counter()
    for event in prof.events():
        if event.name not in _GEMMS:
            continue
        shapes = event.input_shapes
        a, b = (shapes[1], shapes[2]) if event.name == "aten::addmm" else (shapes[0], shapes[1])
        if event.name == "aten::bmm":
            calls[("bmm", (a[0], a[1], a[2], b[2]))] += 1
        else:
            calls[("mm", (1, a[0], a[1], b[1]))] += 1
    return calls


def best_time(kind: str, dims: tuple[int, int, int, int], repeats: int) -> float:
    """Best seconds per product of one shape, on contiguous float32 tensors written in place."""
    batch, m, k, n = dims
    if kind == "bmm":
        a, b, out = torch.randn(batch, m, k), torch.randn(batch, k, n), torch.empty(batch, m, n)

        def run() -> None:
            torch.bmm(a, b, out=out)
    else:
        a, b, out = torch.randn(m, k), torch.randn(k, n), torch.empty(m, n)

        def run() -> None:
            torch.mm(a, b, out=out)

    calls = max(3, int(2e8 / (2 * batch * m * k * n)))  # about 0.2 GFLOP per timed batch
    for _ in range(calls):
        run()
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            run()
        best = min(best, (time.perf_counter() - t0) / calls)
    return best


def step_time(step, repeats: int) -> float:
    for _ in range(3):
        step()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        step()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def floor_report(name: str, step, repeats: int) -> dict:
    step()
    calls = matrix_products(step)
    flops = gemm_s = 0.0
    for (kind, dims), count in calls.items():
        batch, m, k, n = dims
        flops += count * 2 * batch * m * k * n
        gemm_s += count * best_time(kind, dims, repeats)
    measured = step_time(step, repeats)
    return {
        "step": name,
        "matrix_products": sum(calls.values()),
        "distinct_shapes": len(calls),
        "gflop": round(flops / 1e9, 3),
        "gemm_floor_ms": round(1000 * gemm_s, 1),
        "gemm_floor_gflop_per_s": round(flops / gemm_s / 1e9, 1),
        "step_ms_median": round(1000 * measured, 1),
        "step_over_floor": round(measured / gemm_s, 2),
    }


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--battle", action="store_true", help="also ours on one Battle-3m batch")
    parser.add_argument("--no-retain-memory", action="store_true", help="glibc's default malloc (as depp train --no-retain-memory)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    retained = False if args.no_retain_memory else retain_freed_memory()
    load_before = os.getloadavg()[0]
    ours, _ = tt.our_gradient_step()
    steps = {"ours, 128 x 51 x 2": ours, "reference, 128 x 51 x 2": tt.reference_gradient_step()}
    if args.battle:
        steps["ours, Battle-3m batch"] = tt.fixed_batch_step("depp/Battle-3m-v0")[0]
    out = {
        "machine": f"{platform.processor() or platform.machine()}, {torch.get_num_threads()} torch thread(s), torch {torch.__version__}",
        "retain_freed_memory": retained,
        "square_2048_gflop_per_s": round(2 * 2048**3 / best_time("mm", (1, 2048, 2048, 2048), args.repeats) / 1e9, 1),
        "steps": [floor_report(name, step, args.repeats) for name, step in steps.items()],
        "load_average_1min": {"start": load_before, "end": os.getloadavg()[0], "cpus": os.cpu_count()},
    }
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
