"""CPU threads: how many a run uses, and results that do not depend on how many.

Three parts of a run use threads, and each gives the same numbers at any thread count:

- the physics batch (``mujoco.batch.Batch(model, nsim, nthread)``): the simulations are
  shared out over the threads, each simulation stepped by one thread, so every simulation is
  bit-identical to a loop over one ``MjData`` (MuJoCo's contract);
- the LL policy's batched inference: the rows are cut into blocks, each run by a one-thread
  onnxruntime session on its own thread (``Locomotion``). A one-thread session computes a row
  the same whatever rows share the call, so the blocks equal the one-thread result; one
  session with several intra-op threads does not (it changed the last bits of some rows);
- torch (PPO updates, behaviour cloning, student training; PPO's rollouts keep torch on one
  thread, :func:`on_torch_threads`): MKL splits a GEMM's inner sum over its threads, which
  changes the last bits, unless its conditional numerical reproducibility is strict. Importing
  ``paint_data`` sets ``MKL_CBWR=AUTO,STRICT`` (unless the variable is already set), before
  MKL's first call in the process, so training is bit-identical at any thread count (tested on
  PPO iterations and a student's distillation; the strict mode costs no measurable time here).

``--threads`` on the command line defaults to :func:`available_cpus`, the CPUs this process
may run on (``os.sched_getaffinity``: ``taskset`` and cpusets are respected), not the
machine's count.
"""

from __future__ import annotations

import contextlib
import functools
import os
from collections.abc import Callable

__all__ = ["available_cpus", "resolve_threads", "reproducible_blas", "set_torch_threads",
           "torch_threads", "on_torch_threads", "onnx_session_options", "MKL_CBWR"]

MKL_CBWR = "AUTO,STRICT"
"""MKL's conditional numerical reproducibility mode: the fastest code path of this CPU, with
results independent of the number of threads."""


def available_cpus() -> int:
    """The CPUs this process may run on (at least 1)."""
    if hasattr(os, "sched_getaffinity"):
        return max(1, len(os.sched_getaffinity(0)))
    return max(1, os.cpu_count() or 1)


def resolve_threads(threads: int | None, name: str = "--threads") -> int:
    """``threads`` checked (a whole number from 1), or :func:`available_cpus` when None."""
    from paint_data.validation import MAX_WORKERS, check_count

    return available_cpus() if threads is None else check_count(threads, name, 1, MAX_WORKERS)


def reproducible_blas() -> None:
    """Make MKL's GEMM results independent of the thread count (``MKL_CBWR``), unless the
    user chose a mode. MKL reads the variable at its first call, so this runs when
    ``paint_data`` is imported."""
    os.environ.setdefault("MKL_CBWR", MKL_CBWR)


def set_torch_threads(threads: int) -> None:
    """torch's intra-op threads (PPO updates, student training) with reproducible GEMMs."""
    import torch

    reproducible_blas()
    torch.set_num_threads(threads)


@contextlib.contextmanager
def torch_threads(threads: int):
    """Run the block with torch on ``threads`` threads, then restore the previous count."""
    import torch

    previous = torch.get_num_threads()
    set_torch_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(previous)


def on_torch_threads(function: Callable, threads: int) -> Callable:
    """``function`` run with torch on ``threads`` threads (PPO's update), torch back on one
    thread around it (the rollouts: their small batched MLP calls gain nothing from threads,
    and OpenMP threads that spin after each call take the cores the physics batch wants)."""
    @functools.wraps(function)
    def run(*args, **kwargs):
        with torch_threads(threads):
            return function(*args, **kwargs)
    return run


def onnx_session_options(threads: int = 1):
    """onnxruntime session options for CPU inference on ``threads`` intra-op threads (more
    than one: the pool's threads sleep between calls instead of spinning; results may then
    differ in the last bits, see the module docstring)."""
    import onnxruntime as ort

    options = ort.SessionOptions()
    options.intra_op_num_threads = threads
    options.inter_op_num_threads = 1
    if threads > 1:
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
    return options
