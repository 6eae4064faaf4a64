"""Is a node someone else started still there? Its heartbeat, its DDS liveliness and its process. No rclpy.

A watched node (planner, monitor) publishes a heartbeat every ``topics.HEARTBEAT_PERIOD_S`` on a
status writer that offers an automatic liveliness lease (``qos.LIVELY_STATUS_QOS``). Fast DDS
keeps that lease alive from its own threads, whatever the node's Python thread is doing, and
reports a lapse once a whole lease passed without an assertion: the process is gone (killed,
exited) or frozen (SIGSTOP, a debugger, a machine so loaded that the DDS threads did not run).
A Python thread starved on a loaded machine only delays the heartbeat.

A killed process and a stopped one look the same on the wire until the stopped one resumes. On
the watcher's host they do not: Fast DDS writes the low 16 bits of its process id into every GUID
(:func:`fastdds_pid16`, checked on the watcher's own GUID first), so the watcher can look at the
process (:func:`process_state`). So a node is declared

- **gone** when its liveliness lapsed, no heartbeat came for ``confirm_s`` (more than one
  heartbeat period: a lease lapse alone could be a scheduling hiccup of the DDS threads), and its
  process is not known to live (exited, a zombie, or on another host: there a lapse is all one has);
- **late** when no heartbeat came for ``late_s`` but it is not gone: its liveliness holds (a
  starved interpreter), or its process lives (stopped, frozen). A late node is waited for, as long
  as the waiter's own time-out allows, and said to be late (:attr:`Liveness.worst_late_s`).

Nothing is judged before the first heartbeat.
"""

from __future__ import annotations

from pathlib import Path

CONFIRM_S = 0.4
"""A lapsed liveliness counts once the heartbeat is this late too (over one period, under the 1 s goal)."""
LATE_S = 1.0
"""No heartbeat for this long (four periods): the node is late."""
FASTDDS_VENDOR = b"\x01\x0f"
"""eProsima's RTPS vendor id, the first two bytes of a Fast DDS GUID (and of rmw_fastrtps's gid)."""


class NodeGone(RuntimeError):
    """A watched node is gone; the text names it and says how it was noticed."""


class Liveness:
    """The verdict on one node from its heartbeats (:meth:`heard`) and liveliness changes (:meth:`liveliness`)."""

    def __init__(self, name: str, confirm_s: float = CONFIRM_S, late_s: float = LATE_S) -> None:
        if not 0 < confirm_s < late_s:
            raise ValueError(f"confirm_s must be in (0, late_s = {late_s}) s, got {confirm_s}")
        self.name = name
        self.confirm_s = confirm_s
        self.late_s = late_s
        self.last_heard: float | None = None  # monotonic seconds of the last status message
        self.lapsed_at: float | None = None  # when the liveliness lapsed (None: alive or never known)
        self.lapses = 0
        self.worst_late_s = 0.0  # the longest silence over late_s that ended with a heartbeat
        self.late_times = 0  # how many such silences
        self.late_total_s = 0.0  # their sum

    def heard(self, now_s: float) -> None:
        silent = self.silent_s(now_s)
        if silent >= self.late_s:
            self.late_times += 1
            self.worst_late_s = max(self.worst_late_s, silent)
            self.late_total_s += silent
        self.last_heard = now_s

    def liveliness(self, alive: bool, now_s: float) -> None:
        """A change of the writer's liveliness (Fast DDS's ``liveliness_changed``: any alive writer left)."""
        if alive:
            self.lapsed_at = None
        elif self.lapsed_at is None:
            self.lapsed_at = now_s
            self.lapses += 1

    def silent_s(self, now_s: float) -> float:
        return 0.0 if self.last_heard is None else now_s - self.last_heard

    def late_so_far_s(self, now_s: float) -> float:
        """Seconds the node was late (silences of late_s or more), the present one included: what a
        waiter adds to its time-out, so that a node that was stopped or starved still gets its time."""
        silent = self.silent_s(now_s)
        return self.late_total_s + (silent if silent >= self.late_s else 0.0)

    def verdict(self, now_s: float, process: str | None = None) -> str | None:
        """None while the node may be alive; else why it is taken for gone.

        ``process``: the state of its process on this host (:func:`process_state`: "running", "stopped",
        "exited"), None if unknown (another host, not a Fast DDS GUID).
        """
        if self.last_heard is None:
            return None
        silent = self.silent_s(now_s)
        if self.lapsed_at is not None and silent >= self.confirm_s and process in (None, "exited"):
            how = "; its process has exited" if process == "exited" else ""
            return (f"node {self.name} is gone: its DDS liveliness lapsed {now_s - self.lapsed_at:.2f} s ago "
                    f"and its last heartbeat is {silent:.2f} s old{how}")
        return None

    def late(self, now_s: float, process: str | None = None) -> str | None:
        """Why the node is late (no heartbeat for late_s, not gone), or None while it is on time."""
        silent = self.silent_s(now_s)
        if self.last_heard is None or silent < self.late_s:
            return None
        if self.lapsed_at is not None:
            why = f"its DDS liveliness lapsed but its process lives ({process})"
        else:
            why = "its DDS liveliness holds (a busy machine starves it)"
        return f"node {self.name} is late: no heartbeat for {silent:.1f} s, {why}"


def fastdds_pid16(gid: bytes, own_gid: bytes, own_pid: int) -> int | None:
    """The low 16 bits of the process id in a Fast DDS endpoint gid from this host, or None.

    A Fast DDS GUID prefix is vendor id (2 bytes), host id (2), process id (2, little endian), ...
    The layout is trusted only if the watcher's own gid (``own_gid``, of process ``own_pid``) shows it,
    and the peer is on this host only if its host id is the watcher's.
    """
    if len(gid) < 6 or len(own_gid) < 6 or gid[:2] != FASTDDS_VENDOR or own_gid[:2] != FASTDDS_VENDOR:
        return None
    if int.from_bytes(own_gid[4:6], "little") != own_pid & 0xFFFF or gid[2:4] != own_gid[2:4]:
        return None
    return int.from_bytes(gid[4:6], "little")


def process_state(pid16: int, own_pid: int | None = None, proc: Path = Path("/proc")) -> str:
    """"running" or "stopped" if a live process (not a zombie) has a pid with these low 16 bits, else "exited".

    Every pid with those bits is looked at (at most pid_max / 65536 of them): a live one of another
    program only makes a dead node look late, never a live one gone.
    """
    try:
        pid_max = int((proc / "sys" / "kernel" / "pid_max").read_text())
    except (OSError, ValueError):
        pid_max = 1 << 22
    states = []
    for pid in range(pid16, pid_max + 1, 1 << 16):
        if pid == own_pid or pid == 0:
            continue
        try:
            stat = (proc / str(pid) / "stat").read_text()
        except OSError:
            continue
        state = stat.rsplit(")", 1)[-1].split()[0]
        if state not in ("Z", "X", "x"):
            states.append("stopped" if state in ("T", "t") else "running")
    if not states:
        return "exited"
    return "stopped" if "stopped" in states else "running"
