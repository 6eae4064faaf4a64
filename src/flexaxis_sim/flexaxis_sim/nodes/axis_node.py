"""The simulated axis node: one plant step per received setpoint, one encoder sample back.

It subscribes to ``flexaxis/setpoint`` reliably, steps the plant of each joint once
per setpoint (the setpoint is held for one servo period, ZOH, as a drive does on
each fieldbus cycle) and publishes ``flexaxis/joint_states`` with the setpoint's
stamp (and ``flexaxis/load_states``). A gap in the stamps is bridged by the
straight line to the next setpoint for the missing cycles; a duplicate is answered with the last
sample without stepping. Both are counted and reported on ``flexaxis/axis_status``, the
setpoints bridged also per move: when the planner reports a move finished
(``move_finished`` on ``flexaxis/planner_status``), the axis reports the setpoints it
bridged since that move started (event ``move_bridged``).
Before the first setpoint the axis holds still at ``initial_position``.

Every setpoint, of every input, goes through the drive guard (:mod:`~flexaxis_sim.nodes.drive_guard`):
a refused one (outside the stroke or the limits, or not continuing the last command) starts a controlled
stop, and so does a stream silent for ``STREAM_LOSS_S`` or restarted elsewhere; the axis then holds
and takes a stream only where it holds. Its stroke and limits are declared on ``flexaxis/axis_limits``
(:mod:`flexaxis_msgs_py.axis_declaration`), with the position it holds.

``~/reset`` puts the plant at rest exactly at the last setpoint's position. A linear
plant is stepped in coordinates relative to that origin (inputs x_ref − x_0, outputs
+ x_0), so at rest under the held setpoint its state is exactly zero and stays so,
however many holding ticks pass before the next move: every move starts from the
same state, bit for bit, whenever the reset landed. A nonlinear plant (friction, varying
stiffness) keeps absolute coordinates and is not stepped at all while it rests where it was
put under that setpoint (:class:`~flexaxis_sim.plant.model.RestHold`: the rest is an exact
equilibrium, stepping it would only add rounding), so its moves start from one state too. A failed publish is retried,
counted and reported on the status topic (:mod:`flexaxis_msgs_py.runtime.publish`).
"""

from __future__ import annotations

import math
from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.axis_declaration import AxisDeclaration
from flexaxis_msgs_py.cdr import decode_setpoint, encode_joint_state
from flexaxis_msgs_py.checks import ContractError, brief
from flexaxis_msgs_py.convert import Report, reports_from_msg, reports_to_msg
from flexaxis_msgs_py.mode_description import mode_params
from flexaxis_msgs_py.moves import MOVE_FINISHED, MOVE_STARTED, PLANNER_STATUS_NAME
from flexaxis_msgs_py.runtime.backlog import BatchedSubscription
from flexaxis_msgs_py.runtime.one_graph import OwnTopicsGuard
from flexaxis_msgs_py.runtime.parameters import Config, ParameterSet, per_joint
from flexaxis_msgs_py.runtime.publish import GuardedPublisher, publish_values
from flexaxis_msgs_py.runtime.realtime import RealtimeSetup
from flexaxis_msgs_py.runtime.spin import run_node
from flexaxis_msgs_py.runtime.throttled_log import ThrottledLog
from flexaxis_sim.measure.stream_check import Arrival, StreamCheck
from flexaxis_sim.nodes.axis_controller_input import ControllerInput
from flexaxis_sim.nodes.axis_params import AXIS_PARAMS, build_axis_model, check_axis_config, jerk_limit, physical_bounds
from flexaxis_sim.nodes.drive_guard import REFUSED_OUT_OF_STROKE, REFUSED_OVER_LIMIT, DriveGuard, GuardMode
from flexaxis_sim.nodes.setpoint_guard import HORIZON_S, StampGate, StampVerdict
from flexaxis_sim.plant.model import RestHold

STREAM_LOSS_S = HORIZON_S
"""A stream input silent this long while the axis follows it (longer than any gap bridged) is lost: controlled stop."""
STREAM_CHECK_PERIOD_S = 0.05
"""How often a stream input's silence is checked, s."""
ONE_GRAPH_CHECK_S = 0.5
"""How often the axis looks for another publisher of its topics (its status heartbeat is 1 s)."""


class AxisNode(Node):
    """Simulated flexible axis in a cascaded loop (see :mod:`flexaxis_sim.plant`)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("axis", **kwargs)
        self._throttled_log = ThrottledLog(self.get_logger())  # lines on paths hit at servo rate
        self.params = ParameterSet(AXIS_PARAMS, check=self._check)
        self.params.on_accepted = self._on_accepted
        self.params.on_rejected = lambda reason: self._publish_status("error", f"rejected: {reason}")
        config = self.params.declare(self, more=lambda first: mode_params(first["joints"]))
        self.realtime = RealtimeSetup(config, self.get_logger())
        self.joints = tuple(config["joints"])
        self.dt = 1.0 / config["servo_rate_hz"]
        self.check = StreamCheck(period_ns=round(1e9 / config["servo_rate_hz"]))
        self.stamp_gate = StampGate(self.check.period_ns, round(HORIZON_S * 1e9))
        self.out_of_bounds = 0
        self.rejected = 0
        self._move_lost: dict[int, int] = {}  # open move id -> setpoints bridged before it started
        self._last_reply: tuple[bytes, bytes] | None = None
        self._last_arrival_ns: int | None = None  # node clock of the last setpoint or command received
        self._last_check_ns: int | None = None
        positions = per_joint(config["initial_position"], self.joints, "initial_position")
        self._build(config, positions)
        self.guard = DriveGuard(self.bounds, self.dt, positions, self.max_jerk)

        servo_qos = qos.servo_qos(config["pacing"])
        self.encoder_pub = GuardedPublisher(self.create_publisher(JointState, topics.JOINT_STATES, servo_qos), "encoder")
        self.load_pub = GuardedPublisher(self.create_publisher(JointState, topics.LOAD_STATES, servo_qos), "load")
        self.status_pub = GuardedPublisher(self.create_publisher(DiagnosticArray, topics.AXIS_STATUS, qos.STATUS_QOS), "status")
        self.declaration_pub = GuardedPublisher(
            self.create_publisher(DiagnosticArray, topics.AXIS_LIMITS, qos.DECLARATION_QOS), "declaration")
        if config["input"] == "flexaxis":
            self.setpoint_sub = BatchedSubscription(
                self, JointTrajectory, topics.SETPOINT, self._on_setpoint, servo_qos, qos.backlog_limit(servo_qos),
                on_error=lambda exc: self._reject(f"setpoint rejected: {type(exc).__name__}: {exc}"))
        else:
            self.controller_input = ControllerInput(self, config["input"], config)
        owned = [self.encoder_pub, self.load_pub, self.status_pub]
        if getattr(self, "controller_input", None) is not None:
            owned.append(self.controller_input.state_pub)
        self.one_graph = OwnTopicsGuard(self, [p.publisher.topic_name for p in owned], DiagnosticArray,
                                        lambda change: self._publish_status(change.level, change.message(), **change.values()))
        self.create_timer(ONE_GRAPH_CHECK_S, self.one_graph.check)
        self.create_subscription(DiagnosticArray, topics.PLANNER_STATUS, self._on_planner_status, qos.STATUS_QOS)
        self.create_service(Trigger, "~/reset", self._on_reset)
        if config["input"] != "joint_trajectory":  # the trajectory input's timer never loses a stream
            self.create_timer(STREAM_CHECK_PERIOD_S, self._check_stream)
        self._declare()
        self.create_timer(1.0, lambda: self._publish_status("warn" if self.rejected else "ok", "running"))
        self._publish_status("warn" if self.realtime.report.warnings else "ok", "holding still until the first setpoint")
        self.realtime.gc.started()

    # --- configuration ----------------------------------------------------------------
    def _check(self, config: Config) -> None:
        check_axis_config(config)

    def _build(self, config: Config, positions: list[float]) -> None:
        self.config = config
        self.bounds = physical_bounds(config, self.joints)
        self.max_jerk = jerk_limit(config, self.joints)
        if hasattr(self, "guard"):
            self.guard.bounds, self.guard.max_jerk = self.bounds, self.max_jerk
        models = build_axis_model(config, self.joints)
        # Linear plants run relative to the origin (exact rest at zero); others in absolute positions.
        self.origin = [p if _is_linear(m) else 0.0 for m, p in zip(models, positions)]
        self.steppers = [RestHold(m.stepper(self.dt), p - o) for m, p, o in zip(models, positions, self.origin)]
        self.motor = list(positions)
        self.load = list(positions)

    def _on_accepted(self, config: Config) -> None:
        # A plant change takes effect at once, from rest at the current encoder position.
        self._build(config, list(self.motor))
        self._publish_status("ok", "plant parameters changed; plant restarted at rest")
        self._declare()

    def _on_reset(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        held = [float(p) for p in self.guard.position]
        if not all(math.isfinite(p) for p in held):  # never: setpoints are checked; a last resort
            held = per_joint(self.config["initial_position"], self.joints, "initial_position")
        try:
            self._build(self.config, held)
        except ValueError as exc:
            response.success, response.message = False, f"reset refused: {exc}"
            return response
        before = self.guard.mode
        self.guard.rest_at(held)
        self._guard_changed(before, "reset")
        response.success = True
        response.message = f"plant at rest at {self.motor}"
        return response

    # --- servo cycle --------------------------------------------------------------------
    def _on_setpoint(self, data: bytes) -> None:
        try:
            sp = decode_setpoint(data, expected_joints=self.joints)
        except ContractError as exc:
            self._reject(f"setpoint rejected: {exc}")
            return
        if sp.joint_names != self.joints:
            self._reject(f"setpoint joint_names {list(sp.joint_names)} must be {list(self.joints)}")
            return
        self._last_arrival_ns = self.get_clock().now().nanoseconds
        verdict = self.stamp_gate.admit(self.check.last_ns, sp.stamp_ns)
        if verdict is StampVerdict.REFUSED:
            self._reject(self.stamp_gate.reason(self.check.last_ns, sp.stamp_ns))
            return
        if verdict is StampVerdict.RESTART:
            skipped = self.check.skipped
            self.check.restart(sp.stamp_ns)
            arrival, missing = Arrival.FIRST, 0
            skipped = self.check.skipped - skipped
            self._lose_stream("the setpoint stream restarted elsewhere")
            message = (f"setpoint stream restarted at {sp.stamp_ns} ns ({skipped} period(s) skipped, beyond the "
                       "bridging horizon): taken only where the axis holds")
            self.get_logger().warning(message)
            self._publish_status("warn", message, event="stream_restarted", skipped_setpoints=skipped)
        else:
            missing = self.check.missing_before(sp.stamp_ns)
            arrival = self.check.observe(sp.stamp_ns)
        if arrival is Arrival.DUPLICATE and self._last_reply is not None:
            self.encoder_pub.publish(self._last_reply[0])
            self.load_pub.publish(self._last_reply[1])
            return
        if arrival is Arrival.OUT_OF_ORDER:
            self._throttled_log.warning("out_of_order", f"out-of-order setpoint at {sp.stamp_ns} ns dropped")
            return
        if missing:  # the drive bridges lost cycles (the straight line to this setpoint, or the stop)
            self._throttled_log.warning("lost", f"{missing} setpoint(s) lost before {sp.stamp_ns} ns")
        self.command(sp.position, sp.velocity, sp.acceleration, steps=missing + 1)
        reply = (
            encode_joint_state(sp.stamp_ns, self.joints, self.motor),
            encode_joint_state(sp.stamp_ns, self.joints, self.load),
        )
        self._last_reply = reply
        self.encoder_pub.publish(reply[0])
        if self.config["publish_load"]:
            self.load_pub.publish(reply[1])
        self.realtime.gc.after_tick()

    def command(self, position: Any, velocity: Any, acceleration: Any, steps: int = 1) -> bool:
        """One setpoint of any input through the drive guard to the plant (``steps`` ticks, a gap's included);
        True if it was accepted. A refusal is counted with its reason and the plant follows the stop."""
        before = self.guard.mode
        commands, refused = self.guard.setpoint(position, velocity, acceleration, steps)
        for c in commands:
            self._step(list(c.position), list(c.velocity), list(c.acceleration))
        if refused is not None:
            if refused.key in (REFUSED_OUT_OF_STROKE, REFUSED_OVER_LIMIT):
                self.out_of_bounds += 1
            self._reject(refused.reason)
        self._guard_changed(before, refused.reason if refused is not None else "")
        return refused is None

    def refuse(self, key: str, reason: str) -> None:
        """A message refused before any value reached the guard (a second publisher, a malformed command): stop."""
        before = self.guard.mode
        self.guard.refuse(key)
        self._reject(reason)
        self._guard_changed(before, reason)

    def idle_tick(self) -> None:
        """A servo tick without a command (the trajectory input's timer): the stop goes on, or the axis holds."""
        before = self.guard.mode
        c = self.guard.idle()
        self._step(list(c.position), list(c.velocity), list(c.acceleration))
        self._guard_changed(before, "")

    def _lose_stream(self, why: str) -> None:
        """The stream is gone: the whole controlled stop at once (a stream input's time is its stream's)."""
        before = self.guard.mode
        for c in self.guard.lose_stream():
            self._step(list(c.position), list(c.velocity), list(c.acceleration))
        self._guard_changed(before, why)

    def _check_stream(self) -> None:
        """A stream input silent for STREAM_LOSS_S while following or stopping: the stream is lost."""
        now, last, checked = self.get_clock().now().nanoseconds, self._last_arrival_ns, self._last_check_ns
        self._last_check_ns = now
        if checked is not None and now - checked > 4 * STREAM_CHECK_PERIOD_S * 1e9:
            return  # this process was stalled: what arrived meanwhile is still queued, taken first
        if self.guard.mode is not GuardMode.HOLDING and last is not None and now - last > STREAM_LOSS_S * 1e9:
            self._lose_stream(f"no setpoint for {STREAM_LOSS_S:g} s: the stream is lost")

    def _guard_changed(self, before: GuardMode, why: str) -> None:
        """Report a stop begun, a hold reached, a stream resumed (status event and the axis's declaration)."""
        after = self.guard.mode
        if after is before:
            return
        if after is GuardMode.FOLLOWING:
            message, level = "stream taken where the axis holds", "ok"
        elif after is GuardMode.STOPPING:
            message, level = f"controlled stop: {why}", "error"
        else:
            held = [round(float(p), 9) for p in self.guard.position]
            message, level = f"holding at {held} m" + (f" after a refusal: {why}" if why else ""), "warn"
        self.get_logger().warning(message) if level != "ok" else self.get_logger().info(message)
        self._publish_status(level, brief(message), event=f"guard_{after.value}")
        self._declare()

    def _declare(self) -> None:
        """The axis's declaration (stroke, limits, what it holds) on its latched topic."""
        declaration = AxisDeclaration(
            self.joints, tuple(self.bounds.low), tuple(self.bounds.high), tuple(self.bounds.max_velocity),
            tuple(self.bounds.max_acceleration), tuple(self.max_jerk) if self.max_jerk is not None else None,
            None if self.guard.held is None else tuple(self.guard.held))
        self.declaration_pub.publish(reports_to_msg([declaration.to_report()], self.check.last_ns or 0))

    def _on_planner_status(self, msg: DiagnosticArray) -> None:
        """Moves begin and end on the planner's events: setpoints bridged per move, the collector between moves."""
        try:
            reports = [r for r in reports_from_msg(msg) if r.name == PLANNER_STATUS_NAME]
        except ContractError:
            return
        for report in reports:
            event = report.values.get("event")
            try:
                move_id = int(report.values.get("move_id" if event == MOVE_STARTED else "finished_move_id", -1))
            except ValueError:
                continue
            if event == MOVE_STARTED:
                self._move_lost = {**dict(list(self._move_lost.items())[-8:]), move_id: self.check.lost}
            elif event == MOVE_FINISHED and move_id in self._move_lost:
                bridged = self.check.lost - self._move_lost.pop(move_id)
                self._publish_status("warn" if bridged else "ok", f"move {move_id}: {bridged} setpoint(s) bridged",
                                     event="move_bridged", bridged_move_id=move_id, bridged_setpoints=bridged)
                self.realtime.gc.between_moves()

    def _reject(self, reason: str) -> None:
        """Count a refused setpoint; log and report at most once a second (a bad stream is 1 kHz)."""
        self.rejected += 1
        self.last_rejection = reason = brief(reason)
        self._throttled_log.warning("refused", reason)

    def _step(self, position: list[float], velocity: list[float], acceleration: list[float]) -> None:
        for i, stepper in enumerate(self.steppers):
            sample = stepper.step(position[i] - self.origin[i], velocity[i], acceleration[i])
            self.motor[i] = sample.motor_position + self.origin[i]
            self.load[i] = sample.load_position + self.origin[i]

    def _publish_status(self, level: str, message: str, **extra: Any) -> None:
        values = {
            **self.check.as_values(),
            **self.realtime.values(),
            **extra,
            **publish_values([self.encoder_pub, self.load_pub, self.status_pub] if hasattr(self, "status_pub") else []),
            "rejected": self.rejected,
            **(self.one_graph.values() if hasattr(self, "one_graph") else {}),
            "out_of_bounds": getattr(self, "out_of_bounds", 0),
            "stamp_jumps": self.stamp_gate.jumps if hasattr(self, "stamp_gate") else 0,
            **(self.guard.as_values() if hasattr(self, "guard") else {}),
            "last_rejection": getattr(self, "last_rejection", ""),
            "model": self.params_model(),
            "kfv": float(getattr(self, "config", {}).get("kfv", 1.0)),  # the plant's feedforward, for analyze's config
            "encoder_subscribers": self.encoder_pub.get_subscription_count() if hasattr(self, "encoder_pub") else 0,
            "load_subscribers": self.load_pub.get_subscription_count() if hasattr(self, "load_pub") else 0,
        }
        if getattr(self, "controller_input", None) is not None:  # the drive's answers, as joint_state_broadcaster's
            values["joint_states_subscribers"] = self.controller_input.state_pub.get_subscription_count()
            values.update(self.controller_input.values())
        dropped = sum(int(v) for k, v in values.items() if k.endswith("_publish_dropped"))
        if level == "ok" and dropped:
            level, message = "warn", f"{message}; {dropped} message(s) not published"
        report = Report("flexaxis/axis", message, level, ",".join(self.joints), values)
        self.status_pub.publish(reports_to_msg([report], self.check.last_ns or 0))

    def params_model(self) -> str:
        return str(getattr(self, "config", {}).get("model", ""))


def _is_linear(model: Any) -> bool:
    """True when the plant is linear (no friction, constant stiffness), hence translation-invariant."""
    parameters = getattr(model, "parameters", None)
    return bool(getattr(parameters, "is_linear", True))


def main(argv: list[str] | None = None) -> int:
    return run_node(AxisNode, prog="axis", description="flexaxis simulated axis: two-mass plant in a cascaded loop", argv=argv,
                    parameters=AXIS_PARAMS)


if __name__ == "__main__":
    import sys

    sys.exit(main())
