"""Real-time set-up of a node's process: scheduling policy and priority, CPU affinity, locked
memory and garbage-collector control. No rclpy.

The same options as ros2_control's controller manager (``thread_priority``, ``cpu_affinity``,
``lock_memory``), as ROS parameters under ``realtime.*`` (:data:`REALTIME_PARAMS`), plus the
collector, which a C++ node does not have: a generation-2 collection of a node's heap takes
milliseconds and would land inside a tick.

- The policy and priority go to every thread of the process (``/proc/self/task``), so the
  middleware's receive threads, created before the parameters are read, get them too; threads
  created later inherit them.
- Each step the system refuses (no CAP_SYS_NICE, no rtprio or memlock limit in
  ``/etc/security/limits.conf``, a container) leaves the process as it was and gives one warning
  that names the option, the errno and what the system must allow; the node goes on.
- ``realtime.gc``: ``default`` leaves Python's collector alone; ``freeze`` collects once after
  start-up and moves every object made so far out of the collector's reach (``gc.freeze``), so
  later collections scan only what the node makes while it runs; ``manual`` also disables
  automatic collection: :class:`GcControl` collects between moves and, during a long move, the
  young generation only, once it passes a budget.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import errno
import gc
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from flexaxis_msgs_py.runtime.parameters import Param

__all__ = [
    "GC_MODES",
    "POLICIES",
    "REALTIME_PARAMS",
    "GcControl",
    "RealtimeOptions",
    "RealtimeReport",
    "RealtimeSetup",
    "apply_realtime",
    "parse_cpu_list",
]

POLICIES = ("other", "fifo", "rr")
GC_MODES = ("default", "freeze", "manual")
_MCL_CURRENT, _MCL_FUTURE = 1, 2

REALTIME_PARAMS = [
    Param("realtime.scheduling_policy", "other",
          "Scheduling policy of every thread of the node: other (SCHED_OTHER), fifo (SCHED_FIFO) or rr (SCHED_RR), "
          "as ros2_control's thread_priority. Needs CAP_SYS_NICE or an rtprio limit.",
          choices=POLICIES, read_only=True),
    Param("realtime.priority", 0,
          "Real-time priority for fifo and rr, 1 (lowest) to 99; 0 with other.", low=0, high=99, read_only=True),
    Param("realtime.cpu_affinity", "",
          "CPUs the node may run on, as taskset -c lists them (for example '1' or '0,2-3'); empty: all CPUs.",
          read_only=True),
    Param("realtime.lock_memory", False,
          "Lock every page of the process in RAM (mlockall), so that no tick waits for a page fault. "
          "Needs CAP_IPC_LOCK or a memlock limit.", read_only=True),
    Param("realtime.gc", "default",
          "Python garbage collector: default; freeze (collect once after start-up, then freeze what exists); "
          "manual (freeze, and collect only between moves or when the young generation passes a budget).",
          choices=GC_MODES, read_only=True),
]


def parse_cpu_list(text: str, available: set[int] | None = None) -> set[int]:
    """CPU numbers of a taskset-style list (``'0,2-3'``); empty text is every available CPU.

    Raises ValueError naming ``realtime.cpu_affinity`` for a malformed list or a CPU not available.
    """
    available = set(os.sched_getaffinity(0)) if available is None else available
    text = text.strip()
    if not text:
        return set(available)
    cpus: set[int] = set()
    for part in text.split(","):
        low, dash, high = part.strip().partition("-")
        try:
            first, last = int(low), int(high) if dash else int(low)
        except ValueError:
            raise ValueError(f"realtime.cpu_affinity must be a CPU list like '0,2-3', got {text[:40]!r}") from None
        if first < 0 or last < first or last - first > 4096:
            raise ValueError(f"realtime.cpu_affinity must be a CPU list like '0,2-3', got {text[:40]!r}")
        cpus.update(range(first, last + 1))
    if not cpus <= available:
        raise ValueError(f"realtime.cpu_affinity must name CPUs in {sorted(available)}, got {sorted(cpus)[:16]}")
    return cpus


@dataclass(frozen=True)
class RealtimeOptions:
    """What a node asks of the system; checked on construction."""

    scheduling_policy: str = "other"
    priority: int = 0
    cpu_affinity: str = ""
    lock_memory: bool = False
    gc: str = "default"

    def __post_init__(self) -> None:
        if self.scheduling_policy not in POLICIES:
            raise ValueError(f"realtime.scheduling_policy must be one of {list(POLICIES)}, "
                             f"got {self.scheduling_policy!r}")
        if self.gc not in GC_MODES:
            raise ValueError(f"realtime.gc must be one of {list(GC_MODES)}, got {self.gc!r}")
        if self.scheduling_policy == "other":
            if self.priority != 0:
                raise ValueError(f"realtime.priority must be 0 with scheduling_policy 'other', got {self.priority}")
        elif not 1 <= self.priority <= 99:
            raise ValueError(f"realtime.priority must be in [1, 99] with scheduling_policy "
                             f"{self.scheduling_policy!r}, got {self.priority}")
        parse_cpu_list(self.cpu_affinity)

    @classmethod
    def from_config(cls, config: Mapping[str, Any]) -> RealtimeOptions:
        """The options of a node's parameter configuration (``realtime.*`` keys)."""
        return cls(
            scheduling_policy=str(config["realtime.scheduling_policy"]),
            priority=int(config["realtime.priority"]),
            cpu_affinity=str(config["realtime.cpu_affinity"]),
            lock_memory=bool(config["realtime.lock_memory"]),
            gc=str(config["realtime.gc"]),
        )

    @property
    def requested(self) -> bool:
        """True if anything beyond the defaults is asked."""
        return self != RealtimeOptions()


@dataclass
class RealtimeReport:
    """What :func:`apply_realtime` did: each step applied, or refused with a warning."""

    applied: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _threads() -> list[int]:
    try:
        return sorted(int(tid) for tid in os.listdir("/proc/self/task"))
    except OSError:
        return [0]


def _refusal(option: str, err: OSError, needs: str) -> str:
    code = errno.errorcode.get(err.errno or 0, str(err.errno))
    return f"{option} refused by the system ({code}: {err.strerror}); {needs}; the node goes on without it"


def _set_scheduler(options: RealtimeOptions, report: RealtimeReport) -> None:
    policy = {"other": os.SCHED_OTHER, "fifo": os.SCHED_FIFO, "rr": os.SCHED_RR}[options.scheduling_policy]
    param = os.sched_param(options.priority)
    done: list[int] = []
    try:
        for tid in _threads():
            try:
                os.sched_setscheduler(tid, policy, param)
            except ProcessLookupError:  # the thread ended meanwhile
                continue
            done.append(tid)
    except OSError as err:
        for tid in done:  # all or nothing: no half real-time process
            try:
                os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
            except OSError:
                pass
        report.warnings.append(_refusal(
            f"realtime.scheduling_policy {options.scheduling_policy!r} priority {options.priority}", err,
            "it needs CAP_SYS_NICE or an rtprio limit (limits.conf: '<user> - rtprio 99')"))
        return
    report.applied.append(f"scheduling {options.scheduling_policy} priority {options.priority} "
                          f"on {len(done)} threads")


def _set_affinity(options: RealtimeOptions, report: RealtimeReport) -> None:
    cpus = parse_cpu_list(options.cpu_affinity)
    try:
        for tid in _threads():
            try:
                os.sched_setaffinity(tid, cpus)
            except ProcessLookupError:
                continue
    except OSError as err:
        report.warnings.append(_refusal(f"realtime.cpu_affinity {options.cpu_affinity!r}", err,
                                        "the CPUs must be in the process's cpuset"))
        return
    report.applied.append(f"CPU affinity {sorted(cpus)}")


def _lock_memory(report: RealtimeReport) -> None:
    libc = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
    if libc.mlockall(_MCL_CURRENT | _MCL_FUTURE) != 0:
        code = ctypes.get_errno()
        report.warnings.append(_refusal("realtime.lock_memory", OSError(code, os.strerror(code)),
                                        "it needs CAP_IPC_LOCK or a memlock limit (limits.conf: "
                                        "'<user> - memlock unlimited')"))
        return
    report.applied.append("memory locked (mlockall current and future)")


def apply_realtime(options: RealtimeOptions) -> RealtimeReport:
    """Apply the process-wide options (policy, affinity, locked memory); never raises for a refusal.

    The collector is :class:`GcControl`'s, started when the node has finished starting up.
    """
    report = RealtimeReport()
    if options.cpu_affinity.strip():
        _set_affinity(options, report)
    if options.scheduling_policy != "other":
        _set_scheduler(options, report)
    if options.lock_memory:
        _lock_memory(report)
    return report


class GcControl:
    """Python's collector kept out of the ticks (``realtime.gc``).

    ``started()`` once start-up is done; ``between_moves()`` when no move is streaming (a full
    collection there costs no tick); ``after_tick()`` at the end of each tick: in ``manual`` mode
    it collects the young generation once more than ``young_budget`` objects were allocated since
    the last collection, so that a long move's garbage stays bounded (2 000 young objects: about
    30 µs a collection; 50 000: 2 ms, a tick's whole budget twice over).
    """

    def __init__(self, mode: str = "default", young_budget: int = 2_000) -> None:
        if mode not in GC_MODES:
            raise ValueError(f"realtime.gc must be one of {list(GC_MODES)}, got {mode!r}")
        if young_budget < 1:
            raise ValueError(f"young_budget must be an integer >= 1, got {young_budget}")
        self.mode = mode
        self.young_budget = young_budget
        self.collections = 0

    def started(self) -> None:
        if self.mode == "default":
            return
        gc.collect()
        gc.freeze()
        if self.mode == "manual":
            gc.disable()

    def between_moves(self) -> None:
        if self.mode == "manual":
            gc.collect()
            self.collections += 1

    def after_tick(self) -> None:
        if self.mode == "manual" and gc.get_count()[0] > self.young_budget:
            gc.collect(0)
            self.collections += 1

    def stop(self) -> None:
        """Give the collector back (at shutdown, or for the next user of the process)."""
        if self.mode != "default":
            gc.unfreeze()
            gc.enable()


class RealtimeSetup:
    """A node's real-time set-up: the options applied at once, the refusals logged once, the collector.

    ``logger`` is the node's (``node.get_logger()``); :meth:`values` are the status key-values
    (``realtime_applied``, ``realtime_warnings``) every status of the node carries.
    """

    def __init__(self, config: Mapping[str, Any], logger: Any) -> None:
        self.options = RealtimeOptions.from_config(config)
        self.report = apply_realtime(self.options)
        self.gc = GcControl(self.options.gc)
        for line in self.report.applied:
            logger.info(f"real-time: {line}")
        for line in self.report.warnings:
            logger.warning(f"real-time: {line}")

    def values(self) -> dict[str, str | int]:
        return {"realtime_applied": "; ".join(self.report.applied),
                "realtime_warnings": "; ".join(self.report.warnings),
                "realtime_refused": len(self.report.warnings)}
