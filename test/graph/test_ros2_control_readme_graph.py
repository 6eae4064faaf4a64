"""The README's "flexaxis between a trajectory source and ros2_control" example, run as written.

The section's parameter file is written from its YAML block and each of its two commands is run from its shell
block as it stands (a real planner process in this test's ROS domain; `ros2 run` resolved, where ros2cli is not
installed, to the package's console script of that name, as ros2 run finds lib/<package>/<executable>). This test is
the trajectory source and the controllers: it publishes where the example remaps the source, and subscribes where a
joint_trajectory_controller and a forward_position_controller take their commands (ros2_control's topics, named
here from the controllers' contract, not from the planner's code).

- (a) a timed path (cubic: positions and velocities, the last point at rest) on the source's remapped topic: one
  JointTrajectory reaches ``joint_trajectory_controller/joint_trajectory``, from where the robot holds (the file's
  ``initial_position``) to the path's end at rest, within the limits, ending the ZVD's duration after the path
  (the duration from the textbook ZVD, not from the planner), and at each of its points equal to the given path
  (Hermite cubics, scipy) convolved with the textbook ZVD; its move_started event adds that duration; a trajectory
  whose times decrease is then refused with its rule, and nothing more reaches the controller.
- (b) a 200 Hz ramp-and-stop stream on ``/teleop/commands``: the shaped forward commands (read by their publication
  sequence number, one per servo tick) rest on the start and the last command exactly and keep the limits. As
  written (ZVD), and with the README's real-time options appended to the command for ZV, ZVD and EI (on a loaded
  machine the planner's ticks otherwise run late and take the commands in bursts), the lag between the commands and
  the output is measured at mid-cruise and printed, with the wall clock's from publish to arrival; it is judged
  against the filter's mean delay (Σ A_i t_i of the shaper's impulses) plus the hold's one command period less a
  tick, within one servo period and three standard errors of the two lines, where no command was superseded and no
  tick was 5 ms late during the measurement (else the stream shaped is not the one sent).
"""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile
from readme_blocks import code_blocks, readme_section
from scipy.interpolate import CubicHermiteSpline
from std_msgs.msg import Float64MultiArray
from test_command_stream_graph import ACCELERATION, END, PERIOD_S, SPEED, START, commands
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.moves import move_start_from_report
from flexaxis_msgs_py.convert import reports_from_msg
from flexaxis_planner.filters.shapers import make_shaper
from flexaxis_sim.graph.client import GraphClient

pytestmark = pytest.mark.graph

SECTION = "flexaxis between a trajectory source and ros2_control"
JTC_TOPIC = "/joint_trajectory_controller/joint_trajectory"  # joint_trajectory_controller's command topic
FORWARD_TOPIC = "/forward_position_controller/commands"  # forward_command_controller's
# reliable and volatile, as the controllers subscribe; a history as deep as the planner's servo writer's (1 s), so
# that this test's reader, spun between its checks, loses no command: each message is then one tick
CONTROLLER_QOS = QoSProfile(depth=1000)
DT = 1e-3  # the planner's servo period (servo_rate_hz's default)
FREQUENCY_HZ, DAMPING = 9.8, 0.0132  # the example's mode
V_MAX, A_MAX = 2.0, 4.0  # the example's limits
EXACT = 1e-12  # a rest value is Σ taps · c: the taps sum to 1 within a few ulps
# a cubic path (positions and velocities) from rest at the example's 0.2 m: times (s), positions (m), velocities (m/s)
PATH_T = np.array([0.0, 0.5, 1.0, 1.5])
PATH_P = np.array([0.2, 0.35, 0.55, 0.6])
PATH_V = np.array([0.0, 0.4, 0.3, 0.0])

ROS2_RUN = '''#!{python}
"""`ros2 run PACKAGE EXECUTABLE ARGS...`: PACKAGE's console script EXECUTABLE (ros2 run's lib/PACKAGE/EXECUTABLE)."""
import sys
from importlib.metadata import distribution

if sys.argv[1:2] != ["run"]:
    sys.exit("this stand-in for ros2cli knows `ros2 run` only")
package, executable, args = sys.argv[2], sys.argv[3], sys.argv[4:]
(entry,) = [e for e in distribution(package).entry_points if e.group == "console_scripts" and e.name == executable]
sys.argv = [executable, *args]
sys.exit(entry.load()())
'''


@dataclass(frozen=True)
class Example:
    params_name: str  # the file name the block's first comment gives
    params: str  # the YAML block as written
    commands: dict[str, str]  # "(a)", "(b)" -> the command under that comment, continuation lines joined
    comments: dict[str, str]  # "(a)", "(b)" -> the comment above it


def readme_example() -> Example:
    section = readme_section(SECTION)
    (params,) = code_blocks(section, "yaml")
    (shell,) = code_blocks(section, "sh")
    (name,) = re.findall(r"^# (\S+\.yaml)$", params, flags=re.M)
    found, comments, label = {}, {}, None
    for line in shell.replace("\\\n", " ").splitlines():
        marked = re.match(r"#\s*(\([a-z]\))\s*(.*)", line)
        if marked:
            label = marked.group(1)
            comments[label] = marked.group(2)
        elif line.strip():
            found[label] = line.strip()
    return Example(name, params, found, comments)


def remap(text: str) -> tuple[str, str]:
    """The one ``-r FROM:=TO`` in ``text``."""
    (pair,) = re.findall(r"-r\s+(\S+):=(\S+)", text)
    return pair


class Running:
    """One of the example's commands as a process of its own (a session of its own: the shell and the planner)."""

    def __init__(self, command: str, cwd: Path, log: Path) -> None:
        bin_dir = cwd / "bin"
        bin_dir.mkdir(exist_ok=True)
        ros2 = bin_dir / "ros2"
        ros2.write_text(ROS2_RUN.format(python=sys.executable))
        ros2.chmod(0o755)
        env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ['PATH']}", "PYTHONUNBUFFERED": "1"}
        self.log = log
        self.process = subprocess.Popen(["bash", "-c", command], cwd=cwd, env=env, stdout=log.open("w"),
                                        stderr=subprocess.STDOUT, start_new_session=True)

    def alive(self) -> bool:
        return self.process.poll() is None

    def stop(self) -> None:
        if self.alive():
            os.killpg(self.process.pid, signal.SIGTERM)  # the session this test started: bash and the planner
        try:
            self.process.wait(timeout=15.0)
        except subprocess.TimeoutExpired:
            os.killpg(self.process.pid, signal.SIGKILL)
            self.process.wait(timeout=5.0)

    def tail(self) -> str:
        return self.log.read_text()[-3000:]


def zvd_impulses() -> tuple[np.ndarray, np.ndarray]:
    """The textbook ZVD (Singer and Seering): amplitudes [1, 2K, K²]/(1+K)² at 0, T_d/2, T_d."""
    k = np.exp(-DAMPING * np.pi / np.sqrt(1 - DAMPING**2))
    t_d = 1.0 / (FREQUENCY_HZ * np.sqrt(1 - DAMPING**2))
    return np.array([1.0, 2 * k, k * k]) / (1 + k) ** 2, np.array([0.0, t_d / 2, t_d])


def start_example(command: str, example: Example, cwd: Path, name: str, params: str | None = None) -> Running:
    (cwd / example.params_name).write_text(example.params if params is None else params)
    return Running(command, cwd, cwd / f"{name}.log")


def wait_started(client: GraphClient, running: Running, matched: list[tuple[str, str]]) -> None:
    """Until the planner's status is heard and each (kind, topic) is matched: the planner up and wired."""
    def ready() -> bool:
        if not running.alive():
            raise AssertionError(f"the example's planner ended (exit {running.process.returncode}):\n{running.tail()}")
        counts = {"publishes": client.node.count_publishers, "subscribes": client.node.count_subscribers}
        return bool(client.statuses) and all(counts[kind](topic) >= 1 for kind, topic in matched)

    assert client.spin_until(ready, 60.0), f"the example's planner did not come up:\n{running.tail()}"


class ForwardController:
    """forward_position_controller's side of the topic: every command with its publication sequence number (one per
    servo tick, so a message this reader lost is a known gap) and when it came, in a context and a thread of its own
    (rclpy's single-threaded executor hands a callback the message info; the graph client's events executor does
    not). ``fifo``: the thread (and the middleware's threads rclpy's init makes from it) at that SCHED_FIFO priority."""

    def __init__(self, fifo: int | None = None) -> None:
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.signals import SignalHandlerOptions

        self.values: dict[int, float] = {}
        self.heard: dict[int, float] = {}
        ready = threading.Event()
        self._fifo = fifo

        def run() -> None:
            if self._fifo is not None:
                at_fifo(self._fifo)
            self.context = Context()
            rclpy.init(context=self.context, signal_handler_options=SignalHandlerOptions.NO)
            self.node = rclpy.create_node("forward_position_controller_stand_in", context=self.context)
            self.node.create_subscription(Float64MultiArray, FORWARD_TOPIC, self._take, CONTROLLER_QOS)
            self.executor = SingleThreadedExecutor(context=self.context)
            self.executor.add_node(self.node)
            ready.set()
            try:
                self.executor.spin()
            except Exception:  # the context shut down under spin: the stand-in is done
                pass

        self.thread = threading.Thread(target=run, daemon=True)
        self.thread.start()
        assert ready.wait(30.0), "the controller stand-in did not start"

    def _take(self, msg: Float64MultiArray, info: dict) -> None:
        seq = int(info["publication_sequence_number"])
        self.values[seq] = msg.data[0]
        self.heard[seq] = time.monotonic()

    def matched(self) -> bool:
        return self.node.count_publishers(FORWARD_TOPIC) >= 1

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=2.0)
        self.node.destroy_node()
        self.context.try_shutdown()
        self.thread.join(timeout=5.0)


def trajectory(times: np.ndarray, positions: np.ndarray, velocities: np.ndarray) -> JointTrajectory:
    """A one-joint JointTrajectory as a user's script builds it (no header stamp: now)."""
    msg = JointTrajectory(joint_names=["x"])
    for t, p, v in zip(times, positions, velocities):
        ns = round(float(t) * 1e9)
        msg.points.append(JointTrajectoryPoint(positions=[float(p)], velocities=[float(v)],
                                               time_from_start=Duration(sec=ns // 10**9, nanosec=ns % 10**9)))
    return msg


def test_the_readme_example_shapes_a_timed_path_for_joint_trajectory_controller(tmp_path: Path) -> None:
    example = readme_example()
    source_from, source_to = remap(example.comments["(a)"])
    assert source_from.lstrip("/") == JTC_TOPIC.lstrip("/"), "the source's remap starts from the controller's topic"
    running = start_example(example.commands["(a)"], example, tmp_path, "a")
    client = GraphClient("trajectory_source_and_controller")
    try:
        received: list[JointTrajectory] = []
        client.node.create_subscription(JointTrajectory, JTC_TOPIC, received.append, CONTROLLER_QOS)
        source = client.node.create_publisher(JointTrajectory, source_to, 10)  # a user's script's publisher
        wait_started(client, running, [("publishes", JTC_TOPIC), ("subscribes", source_to)])
        published = time.monotonic()
        source.publish(trajectory(PATH_T, PATH_P, PATH_V))
        assert client.spin_until(lambda: received, 30.0, extend=client.late_s), (
            f"nothing reached {JTC_TOPIC}; planner status: {[r.message for r in client.statuses][-5:]}")
        arrived, arrived_ns = time.monotonic(), time.time_ns()
        (shaped,) = received
        stamp_ns = shaped.header.stamp.sec * 10**9 + shaped.header.stamp.nanosec  # the move's first tick
        assert list(shaped.joint_names) == ["x"]
        times = np.array([pt.time_from_start.sec + pt.time_from_start.nanosec * 1e-9 for pt in shaped.points])
        p = np.array([pt.positions[0] for pt in shaped.points])
        v = np.array([pt.velocities[0] for pt in shaped.points])
        a = np.array([pt.accelerations[0] for pt in shaped.points])
        amplitudes, impulse_times = zvd_impulses()
        # from where the robot holds (initial_position) to the path's end, at rest at both ends
        assert p[0] == pytest.approx(PATH_P[0], abs=EXACT) and p[-1] == pytest.approx(PATH_P[-1], abs=EXACT)
        assert v[-1] == pytest.approx(0.0, abs=1e-9) and a[-1] == pytest.approx(0.0, abs=1e-6)
        # within the limits (a positive filter keeps the path's own peaks, here below them)
        assert np.max(np.abs(v)) <= V_MAX and np.max(np.abs(a)) <= A_MAX
        # the path ends the ZVD's duration later; a move lasts whole servo ticks
        assert times[-1] == pytest.approx(PATH_T[-1] + impulse_times[-1], abs=DT)
        # each point: the given path (JTC's cubic: Hermite segments, held at its ends) through the textbook ZVD
        given = CubicHermiteSpline(PATH_T, PATH_P, PATH_V)

        def x(t: np.ndarray) -> np.ndarray:
            return given(np.clip(t, PATH_T[0], PATH_T[-1]))

        expected = sum(amp * x(times - t_i) for amp, t_i in zip(amplitudes, impulse_times))
        # the planner's impulses sit on the textbook's times to round-off, and its knots are exact: the two agree
        # to the round-off of cubics of 0.6 m evaluated at 1e-16 relative (a few 1e-15 m); 1e-9 m leaves room for
        # an impulse time placed 1e-9 s off (|v| <= 0.4 m/s)
        deviation = np.max(np.abs(p - expected))
        # the move's event follows the trajectory (the planner sends the move first)
        started = client.spin_until(lambda: [m.extra for m in map(move_start_from_report, client.statuses)
                                             if m is not None], 10.0, extend=client.late_s)
        print(f"(a) {len(times)} points to {times[-1]:.4f} s; |shaped - ZVD * given| max {deviation:.3e} m; "
              f"publish to arrival {(arrived - published) * 1e3:.1f} ms, stamp to arrival "
              f"{(arrived_ns - stamp_ns) * 1e-6:.1f} ms; move_started: deviation "
              f"{started[-1].get('path_deviation_m') if started else None} m, added "
              f"{started[-1].get('path_added_s') if started else None} s")
        assert deviation <= 1e-9
        # the event's added time is the ZVD's duration (an exact filter: to round-off of the impulse times)
        assert started and float(started[-1]["path_added_s"]) == pytest.approx(impulse_times[-1], abs=1e-9)

        # refused, as the section says: a multi-point trajectory whose times do not increase, with one line; the
        # controller gets nothing
        rejected_before = sum(r.values.get("event") == "goal_rejected" for r in client.statuses)
        source.publish(trajectory(np.array([0.5, 0.2]), np.array([0.3, 0.4]), np.array([0.0, 0.0])))
        rejected = client.spin_until(lambda: [r for r in client.statuses if r.values.get("event") == "goal_rejected"]
                                     [rejected_before:], 10.0, extend=client.late_s)
        assert rejected, "the planner did not refuse a trajectory whose times do not increase"
        print(f"(a) refused: {rejected[0].values.get('reason', rejected[0].message)}")
        assert "time" in str(rejected[0].values.get("reason", rejected[0].message))
        assert len(received) == 1
        assert running.alive(), running.tail()
    finally:
        client.close()
        running.stop()


TELEOP = '''"""A teleop: the commands of a JSON file on a topic at a fixed period, once the planner's reader matched this
publisher (its input is best effort: a command sent before is lost); the publish times (CLOCK_MONOTONIC, the test's
clock) to a JSON file. A process of its own, so no other Python thread of the test holds its interpreter."""
import json, os, sys, time
topic, values_path, sent_path, period, fifo = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4]), sys.argv[5]
if fifo == "1":  # before rclpy's init: the middleware's threads inherit it
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(50))
    except OSError as err:
        print(f"the teleop stays at SCHED_OTHER: {err}", flush=True)
import rclpy
from std_msgs.msg import Float64MultiArray
values = json.load(open(values_path))
rclpy.init()
node = rclpy.create_node("teleop")
pub = node.create_publisher(Float64MultiArray, topic, 10)
deadline = time.monotonic() + 20.0
while pub.get_subscription_count() < 1:  # discovery runs in the middleware's threads
    if time.monotonic() > deadline:
        sys.exit(f"the planner never matched the teleop's publisher on {topic}")
    time.sleep(0.01)
sent, t0 = [], time.monotonic()
for n, value in enumerate(values):
    time.sleep(max(0.0, t0 + n * period - time.monotonic()))  # pacing a publisher, not waiting on a state
    pub.publish(Float64MultiArray(data=[value]))
    sent.append(time.monotonic())
with open(sent_path + ".part", "w") as f:  # whole or absent: the test reads it once it exists
    json.dump(sent, f)
os.replace(sent_path + ".part", sent_path)
node.destroy_node()
rclpy.shutdown()
'''


class Teleop:
    """:data:`TELEOP` as a process: ``values`` on ``topic`` at 200 Hz, at the planner's FIFO 50 where ``fifo``."""

    def __init__(self, cwd: Path, topic: str, values: list[float], fifo: bool) -> None:
        (cwd / "teleop.py").write_text(TELEOP)
        (cwd / "commands.json").write_text(json.dumps(values))
        self.sent_path = cwd / "sent.json"
        self.log = cwd / "teleop.log"
        self.process = subprocess.Popen(
            [sys.executable, str(cwd / "teleop.py"), topic, str(cwd / "commands.json"), str(self.sent_path),
             repr(PERIOD_S), "1" if fifo else "0"], stdout=self.log.open("w"), stderr=subprocess.STDOUT)

    def done(self) -> bool:
        """Every command sent (the publish times written, just before the teleop shuts rclpy down), or the
        process ended without (its log says why: :meth:`sent`). Not the exit alone: a middleware shutting down
        beside real-time threads may take its time, and it is not what the output waits for."""
        return self.sent_path.exists() or self.process.poll() is not None

    def sent(self) -> list[float]:
        assert self.sent_path.exists(), f"the teleop ended (exit {self.process.poll()}) before sending all:\n{self.tail()}"
        return json.loads(self.sent_path.read_text())

    def tail(self) -> str:
        return self.log.read_text()[-2000:] if self.log.exists() else ""

    def stop(self) -> None:
        if self.process.poll() is None:
            self.process.terminate()
        try:
            self.process.wait(timeout=10.0)
        except subprocess.TimeoutExpired:
            self.process.kill()
            self.process.wait(timeout=5.0)


def time_at(t: np.ndarray, y: np.ndarray, level: float) -> tuple[float, float, float]:
    """When the least-squares line through (t, y) reaches ``level``, its standard error there (s), and its slope."""
    (slope, icpt), cov = np.polyfit(t, y, 1, cov=True)
    at = (level - icpt) / slope
    # the line's value error at ``at`` (cov of the fit), as a time: the standard error of the crossing
    sigma = float(np.sqrt(cov[1, 1] + 2 * at * cov[0, 1] + at * at * cov[0, 0])) / abs(slope)
    return float(at), sigma, float(slope)


def cruise_lag(t_in: np.ndarray, y_in: np.ndarray, t_out: np.ndarray, y_out: np.ndarray,
               level: float) -> tuple[float, float, float, float]:
    """How much later the output's cruise line reaches ``level`` than the input's: (lag, its standard error,
    input slope, output slope). For a ramp through a FIR of unit gain the output is the ramp delayed by the
    filter's mean delay exactly, so the lag is that delay whatever the level."""
    t_i, s_i, slope_i = time_at(t_in, y_in, level)
    t_o, s_o, slope_o = time_at(t_out, y_out, level)
    return t_o - t_i, float(np.hypot(s_i, s_o)), slope_i, slope_o


def realtime_options() -> str:
    """The ``-p realtime.*`` options the README's "Deploying on a real machine" gives the planner, as written."""
    (line,) = [ln for ln in readme_section("Deploying on a real machine (real-time options)").replace("\\\n", " ")
               .splitlines() if ln.strip().startswith("flexaxis-planner --ros-args")]
    return " ".join(re.findall(r"-p realtime\.\S+", line))


def at_fifo(priority: int) -> bool:
    """This thread at SCHED_FIFO ``priority``, where allowed (a refusal leaves it as it is); whether it is."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
        return True
    except OSError as err:
        print(f"this thread stays at SCHED_OTHER: {err}")
        return False


@pytest.mark.parametrize(("law", "realtime"), [("zvd", False), ("zv", True), ("zvd", True), ("ei", True)],
                         ids=["zvd-as-written", "zv-realtime", "zvd-realtime", "ei-realtime"])
def test_the_readme_example_shapes_a_teleop_stream_for_forward_command_controller(tmp_path: Path, law: str,
                                                                                   realtime: bool) -> None:
    """As written (ZVD), and for the lag per law with the README's real-time options appended: on a loaded machine
    the planner's ticks otherwise run late and take the commands in bursts, and the lag is not judged."""
    example = readme_example()
    command = example.commands["(b)"] + (f" {realtime_options()}" if realtime else "")
    stream_from, stream_to = remap(command)
    params = example.params if law == "zvd" else re.sub(r"(?m)^(\s*law:\s*)zvd$", rf"\g<1>{law}", example.params)
    assert ("law: zvd" in example.params) and (law == "zvd" or f"law: {law}" in params)
    running = start_example(command, example, tmp_path, f"b_{law}_{realtime}", params)
    # with the real-time options, the controller stand-in as the README sets a monitor: FIFO 40, below the planner's 50
    controller = ForwardController(40 if realtime else None)
    client = GraphClient("planner_status_reader")
    teleop: Teleop | None = None
    try:
        received, heard = controller.values, controller.heard  # by publication sequence number: one per tick
        beats: list[tuple[float, dict]] = []  # every planner heartbeat with when it came

        def beat(msg: DiagnosticArray) -> None:
            now = time.monotonic()
            beats.extend((now, r.values) for r in reports_from_msg(msg) if r.values.get("event") == "heartbeat")

        client.node.create_subscription(DiagnosticArray, topics.PLANNER_STATUS, beat, qos.STATUS_QOS)
        wait_started(client, running, [("subscribes", stream_to)])
        assert client.spin_until(controller.matched, 20.0), "the planner's forward command never matched the controller"
        assert client.spin_until(lambda: len(received) > 50, 20.0, extend=client.late_s), "no forward command at rest"
        assert client.spin_until(lambda: beats, 10.0, extend=client.late_s), "no planner heartbeat"
        first = max(received)  # the tick of this message is the output's origin
        values = commands()
        teleop = Teleop(tmp_path, stream_to, values, realtime)
        shaper = make_shaper(law, FREQUENCY_HZ, DAMPING)
        duration_s = float(shaper.times[-1])
        rest = int(duration_s / DT)

        def settled() -> bool:  # every command sent, then a filter length of output at rest on the last
            if not running.alive():
                raise AssertionError(f"the example's planner ended (exit {running.process.returncode}):\n"
                                     f"{running.tail()}")
            last = max(received)
            return teleop.done() and abs(received[last] - END) <= EXACT and all(
                received.get(k) == received[last] for k in range(last - rest, last))

        def unsettled() -> str:  # what the output did instead, for the failure's message
            snapshot = received.copy()
            last = max(snapshot)
            window = [snapshot.get(k) for k in range(last - rest, last + 1)]
            stream = {k: v for k, v in (beats[-1][1] if beats else {}).items() if k.startswith("stream_")}
            return (f"the output did not rest on the last command {END} m: teleop done {teleop.done()} (exit "
                    f"{teleop.process.poll()}), {len(snapshot)} outputs to sequence {last}, the last {snapshot[last]!r}; "
                    f"missing in the last {rest + 1}: {sum(v is None for v in window)}, distinct values "
                    f"{len(set(window))}; the planner's last heartbeat: {stream}\nteleop:\n{teleop.tail()}\n"
                    f"planner:\n{running.tail()}")

        assert client.spin_until(settled, 30.0, extend=client.late_s), unsettled()
        sent = teleop.sent()
        assert len(sent) == len(values)
        # the output tick by tick from the origin, NaN where this reader lost a message (a loaded machine)
        snapshot = received.copy()  # one C call: atomic against the stand-in thread
        out = np.array([snapshot.get(k, np.nan) for k in range(first, max(snapshot) + 1)])
        arrived = np.array([heard.get(k, np.nan) for k in range(first, first + out.size)]) - sent[0]
        kept = ~np.isnan(out)
        lost_here = int(np.count_nonzero(~kept))
        # at rest on the file's initial_position before, on the last command after, exactly
        assert out[0] == pytest.approx(START, abs=EXACT), "the output did not start where the file says the robot is"
        assert out[-1] == pytest.approx(END, abs=EXACT)
        # within the limits: differences of consecutive positions the controller got
        step = np.diff(out)
        assert np.nanmax(np.abs(step)) <= V_MAX * DT * (1 + 1e-9)
        assert np.nanmax(np.abs(np.diff(step))) <= A_MAX * DT * DT * (1 + 1e-6)

        # the stream's end: a heartbeat after the output came to rest naming the stream stale (its counts are final)
        heard_before = len(client.statuses)

        def final() -> dict | None:
            beats = [r.values for r in client.statuses[heard_before:] if r.values.get("event") == "heartbeat"
                     and r.values.get("stream_stale") == "true"]
            return beats[-1] if beats else None

        heartbeat = client.spin_until(final, 10.0, extend=client.late_s)
        assert heartbeat is not None, "no heartbeat named the stream stale after it stopped"
        # the planner's input is best effort (any publisher matches): a loaded machine loses commands (two thirds of
        # them beside a load of 20 without the real-time options); the output still ends on the last (above)
        assert int(heartbeat["stream_received"]) > 0, heartbeat

        # the lag: lines through the cruise of the commands (at their ticks) and of the output, at mid-cruise. The
        # first output off rest is the tick that took the first command (known if the tick before it came); the
        # others' ticks follow from their publish times on the tick grid, which is the wall clock's
        moving = np.nonzero(kept & (out != out[0]))[0]
        start_tick = int(moving[0])
        anchored = bool(kept[start_tick - 1])
        arrivals = start_tick * DT + np.ceil((np.array(sent) - sent[0]) / DT - 1e-9) * DT
        cruise = (START + SPEED**2 / (2 * ACCELERATION) + 0.01, END - SPEED**2 / (2 * ACCELERATION) - 0.01)
        level = 0.5 * (cruise[0] + cruise[1])
        ramp = np.array([cruise[0] < c < cruise[1] for c in values])
        delay_s = float(np.sum(shaper.amplitudes * shaper.times) / np.sum(shaper.amplitudes))  # the mean delay
        ticks = np.arange(out.size) * DT
        window = kept & (ticks >= arrivals[ramp][0] + duration_s + 0.02) & (ticks <= arrivals[ramp][-1])  # the cruise
        lag_s, sigma_s, slope_c, slope_p = cruise_lag(arrivals[ramp], np.array(values)[ramp], ticks[window],
                                                      out[window], level)
        # what the controller sees on the wall clock: from each command's publish to each output's arrival (the
        # planner's lateness and both transports included; reported, not judged: it is the machine's)
        in_cruise = kept & (out > cruise[0] + 0.01) & (out < cruise[1] - 0.01)
        wall_lag_s, _, _, _ = cruise_lag(np.array(sent)[ramp] - sent[0], np.array(values)[ramp], arrived[in_cruise],
                                         out[in_cruise], level)
        hold_s = PERIOD_S - DT  # one command period, less the tick it is taken at
        superseded = int(heartbeat["stream_superseded"])
        lost = len(values) - int(heartbeat["stream_received"])
        # the planner over the measurement, from the first command to the output's cruise end: the last heartbeat
        # that came before it, and the second after (the first may have been sent before the end)
        end_s = float(np.nanmax(arrived[window])) + sent[0]
        before = [v for t, v in beats if t < sent[0]]
        after = [v for t, v in beats if t > end_s]
        assert before and len(after) >= 2, "no planner heartbeat around the measurement"
        during = {k: int(after[1][k]) - int(before[-1][k]) for k in ("stalled_ticks", "stream_superseded")}
        options = " with real-time options" if realtime else ""
        print(f"(b) {law}{options}: lag {lag_s * 1e3:.3f} ± {sigma_s * 1e3:.3f} ms against mean delay "
              f"{delay_s * 1e3:.3f} ms + hold {hold_s * 1e3:.3f} ms = {(delay_s + hold_s) * 1e3:.3f} ms (filter "
              f"{duration_s * 1e3:.3f} ms); slopes {slope_c:.4f} / {slope_p:.4f} m/s; publish to arrival "
              f"{wall_lag_s * 1e3:.3f} ms; superseded {superseded}, lost {lost} (here {lost_here}); during the "
              f"measurement ticks over 5 ms late {during['stalled_ticks']}, superseded {during['stream_superseded']}")
        # judged where each command had a tick of its own and no tick was 5 ms late (a burst of late ticks takes two at
        # once, or a command at another tick than its publish time says: the stream shaped is then not the one sent)
        if during["stream_superseded"] == 0 and during["stalled_ticks"] == 0 and lost == 0 and anchored:
            assert slope_p == pytest.approx(slope_c, rel=1e-2)  # a line through jittered arrivals: ~1 tick in 0.5 s
            # whole ticks estimated from publish times, the anchor up to one tick after its publish: one servo period,
            # and three standard errors of the two lines' crossings
            assert abs(lag_s - (delay_s + hold_s)) <= DT + 3 * sigma_s
        else:
            print(f"lag not judged: {during['stream_superseded']} command(s) superseded and {during['stalled_ticks']} "
                  f"tick(s) over 5 ms late during it, {lost} lost, the anchor {'kept' if anchored else 'lost'} "
                  f"(a loaded machine)")
        assert running.alive(), running.tail()
    finally:
        client.close()
        controller.close()
        if teleop is not None:
            teleop.stop()
        running.stop()
