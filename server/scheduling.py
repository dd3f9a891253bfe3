"""How the engine process schedules its control loop (docs/engine.md): pinning the loop to one
CPU and the other threads to the rest (``--cpu``), SCHED_FIFO priority (``--rt-priority``:
``auto`` by default) and the busy-wait before each deadline that goes with it (``--spin-us``).
Linux only where noted.

``--rt-priority auto`` asks for SCHED_FIFO :data:`AUTO_PRIORITY` for the loop thread, as
ros2_control's controller_manager does for its update thread, when the process has at least
:data:`AUTO_MIN_CPUS` CPUs and the kernel permits it (root, ``CAP_SYS_NICE`` or
``RLIMIT_RTPRIO`` >= 50: it is simply tried), and falls back to normal scheduling otherwise;
the choice and its reason are reported (:class:`Scheduling`, ``state.timing.scheduling``).
"""

from __future__ import annotations

import os
import sys
from typing import Any, NamedTuple

from server.pacing import RT_SPIN_S, SPIN_S

#: SCHED_FIFO priority of ``--rt-priority auto`` (ros2_control's controller_manager asks for
#: 50 for its update thread; PREEMPT_RT kernels run threaded interrupt handlers at 50 too): it
#: preempts every normal thread and leaves 51-99 to whatever must preempt the loop.
AUTO_PRIORITY = 50
#: ``auto`` chooses SCHED_FIFO only when the process may use at least this many CPUs: a FIFO
#: loop on the only CPU would take it from every other thread (Zenoh's, the recorder's, the
#: console's, the clients') for up to 95 % of each second.
AUTO_MIN_CPUS = 2
#: The values ``--rt-priority`` accepts, for error messages and help texts.
RT_PRIORITY_VALUES = "'auto' (the default), 0 (normal scheduling) or 1-99 (SCHED_FIFO)"


def parse_rt_priority(text: str) -> int | None:
    """``--rt-priority`` as given: None for ``auto``, else the SCHED_FIFO priority in [0, 99]
    (0: normal scheduling). ValueError naming the flag and the values it accepts."""
    if text.strip().lower() == "auto":
        return None
    try:
        priority = int(text)
    except ValueError:
        raise ValueError(
            f"--rt-priority must be in [0, 99] or 'auto' ({RT_PRIORITY_VALUES}), got {text!r}"
        ) from None
    if not 0 <= priority <= 99:
        raise ValueError(
            f"--rt-priority must be in [0, 99] or 'auto' ({RT_PRIORITY_VALUES}), got {priority}"
        )
    return priority


def usable_cpus() -> int:
    """CPUs this process may run on (its affinity mask; ``os.cpu_count()`` where there is no
    affinity). Call it before :func:`pin_loop`, which narrows the calling thread's mask."""
    if hasattr(os, "sched_getaffinity"):
        return len(os.sched_getaffinity(0))
    return os.cpu_count() or 1


class Scheduling(NamedTuple):
    """How the loop thread is scheduled, and why."""

    priority: int
    """SCHED_FIFO priority in [1, 99]; 0: normal scheduling (SCHED_OTHER)."""
    requested: str
    """``--rt-priority`` as given: ``"auto"`` or the number."""
    reason: str
    """Why this policy, in words (the refusal's text when SCHED_FIFO was not permitted)."""

    @property
    def fifo(self) -> bool:
        return self.priority > 0

    def as_dict(self) -> dict[str, Any]:
        """``{"policy": "normal" | "fifo P", "requested", "reason"}`` (``timing.scheduling``)."""
        policy = f"fifo {self.priority}" if self.fifo else "normal"
        return {"policy": policy, "requested": self.requested, "reason": self.reason}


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


def try_fifo(priority: int) -> str | None:
    """SCHED_FIFO at `priority` (1-99) for the calling thread only (the control loop); None
    when done, else why not (the kernel's refusal).

    With ``SCHED_RESET_ON_FORK``: a thread the loop starts later (the MCAP writer of a
    ``cmd/record``) gets normal scheduling instead of inheriting the loop's FIFO priority,
    which would let its compression and I/O delay the loop.
    """
    if not hasattr(os, "sched_setscheduler"):
        return "os.sched_setscheduler is not available on this platform"
    policy = os.SCHED_FIFO | getattr(os, "SCHED_RESET_ON_FORK", 0)
    try:
        os.sched_setscheduler(0, policy, os.sched_param(priority))
    except OSError as exc:  # PermissionError without the privilege
        return str(exc)
    return None


def schedule_loop(requested: int | None, cpus: int) -> Scheduling:
    """Apply ``--rt-priority`` (`requested`: None for ``auto``) to the calling thread, which
    will run the loop; `cpus` is :func:`usable_cpus` (taken before any pinning).

    ``auto``: SCHED_FIFO :data:`AUTO_PRIORITY` if `cpus` >= :data:`AUTO_MIN_CPUS` and it is
    permitted, else normal scheduling (a note on stderr when it was refused). 0: normal
    scheduling. 1-99: SCHED_FIFO at that priority, or a warning on stderr and normal
    scheduling when it is refused.
    """
    if requested == 0:
        return Scheduling(0, "0", "--rt-priority 0: normal scheduling requested")
    if requested is None:
        if cpus < AUTO_MIN_CPUS:
            return Scheduling(
                0,
                "auto",
                f"auto: {cpus} CPU usable by the engine; SCHED_FIFO needs >= {AUTO_MIN_CPUS} "
                "so that the other threads and processes keep one",
            )
        refused = try_fifo(AUTO_PRIORITY)
        if refused is not None:
            print(
                f"teleimpedance engine: SCHED_FIFO {AUTO_PRIORITY} not permitted ({refused}); "
                "normal scheduling (docs/engine.md: CAP_SYS_NICE or `ulimit -r 50`; "
                "--rt-priority 0 to ask for normal scheduling)",
                file=sys.stderr,
            )
            return Scheduling(0, "auto", f"auto: SCHED_FIFO {AUTO_PRIORITY} refused ({refused})")
        return Scheduling(
            AUTO_PRIORITY, "auto", f"auto: SCHED_FIFO permitted and {cpus} CPUs usable"
        )
    refused = try_fifo(requested)
    if refused is not None:
        print(
            f"teleimpedance engine: SCHED_FIFO not available ({refused}); normal scheduling",
            file=sys.stderr,
        )
        return Scheduling(0, str(requested), f"SCHED_FIFO {requested} refused ({refused})")
    return Scheduling(requested, str(requested), f"--rt-priority {requested}")


def loop_spin(fifo: bool, spin_us: float | None) -> float:
    """Busy-wait before each deadline [s]: `spin_us` if given, else the default of the policy.

    Under SCHED_FIFO the loop must sleep most of each period: a FIFO thread that spins the
    whole period exceeds the kernel's real-time budget (95 % by default) and is throttled.
    """
    default_spin = RT_SPIN_S if fifo else SPIN_S
    return default_spin if spin_us is None else spin_us * 1e-6
