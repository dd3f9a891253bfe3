"""How the engine process schedules its control loop (docs/engine.md): pinning the loop to one
CPU and the other threads to the rest (``--cpu``), SCHED_FIFO priority (``--rt-priority``) and
the busy-wait before each deadline that goes with it (``--spin-us``). Linux only where noted.
"""

from __future__ import annotations

import os
import sys

from server.pacing import RT_SPIN_S, SPIN_S


def loop_cpu(cpu: int | None) -> int | None:
    """The CPU to pin the control loop to (None: no pinning); ValueError when `cpu` is not
    one of this process's CPUs or no CPU would be left for the other threads."""
    if cpu is None:
        return None
    if not hasattr(os, "sched_setaffinity"):
        raise ValueError("--cpu needs Linux CPU affinity (os.sched_setaffinity)")
    cpus = sorted(os.sched_getaffinity(0))
    if len(cpus) < 2:
        raise ValueError(f"--cpu needs at least 2 usable CPUs, this process has {cpus}")
    chosen = cpus[-1] if cpu == -1 else cpu
    if chosen not in cpus:
        raise ValueError(f"--cpu must be -1 or one of {cpus}, got {cpu}")
    return chosen


def pin_threads(cpus: set[int]) -> None:
    """Restrict every thread of this process (the import-time BLAS workers included) to
    `cpus`; threads started afterwards inherit the calling thread's set."""
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setaffinity(int(tid), cpus)
        except ProcessLookupError:  # the thread ended meanwhile
            pass


def pin_loop(cpu: int) -> None:
    """Pin the calling thread only (the control loop) to `cpu`."""
    os.sched_setaffinity(0, {cpu})


def set_fifo(priority: int) -> bool:
    """SCHED_FIFO at `priority` (1-99) for the calling thread only (the control loop); False,
    with a message on stderr, when it is not permitted."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except (PermissionError, OSError) as exc:
        print(
            f"teleimpedance engine: SCHED_FIFO not available ({exc}); normal scheduling",
            file=sys.stderr,
        )
        return False
    return True


def loop_spin(fifo: bool, spin_us: float | None) -> float:
    """Busy-wait before each deadline [s]: `spin_us` if given, else the default of the policy.

    Under SCHED_FIFO the loop must sleep most of each period: a FIFO thread that spins the
    whole period exceeds the kernel's real-time budget (95 % by default) and is throttled.
    """
    default_spin = RT_SPIN_S if fifo else SPIN_S
    return default_spin if spin_us is None else spin_us * 1e-6
