"""The simulated axis node: one plant step per received setpoint, one encoder sample back.

It subscribes to ``flexaxis/setpoint`` reliably, steps the plant of each joint once
per setpoint (the setpoint is held for one servo period, ZOH, as a drive does on
each fieldbus cycle) and publishes ``flexaxis/joint_states`` with the setpoint's
stamp (and ``flexaxis/load_states``). A gap in the stamps is bridged by holding
the last setpoint for the missing cycles; a duplicate is answered with the last
sample without stepping. Both are counted and reported on ``flexaxis/axis_status``.
Before the first setpoint the axis holds still at ``initial_position``.

``~/reset`` puts the plant at rest exactly at the last setpoint's position. A linear
plant is stepped in coordinates relative to that origin (inputs x_ref − x_0, outputs
+ x_0), so at rest under the held setpoint its state is exactly zero and stays so,
however many holding ticks pass before the next move: every move starts from the
same state, bit for bit, whenever the reset landed. A failed publish is retried,
counted and reported on the status topic (:mod:`flexaxis_msgs_py.runtime.publish`).
"""

from __future__ import annotations

from typing import Any

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py import qos, topics
from flexaxis_msgs_py.cdr import decode_setpoint, encode_joint_state
from flexaxis_msgs_py.checks import ContractError
from flexaxis_msgs_py.convert import Report, reports_to_msg
from flexaxis_msgs_py.runtime.parameters import Config, ParameterSet, per_joint
from flexaxis_msgs_py.runtime.publish import GuardedPublisher, publish_values
from flexaxis_msgs_py.runtime.spin import run_node
from flexaxis_sim.measure.stream_check import Arrival, StreamCheck
from flexaxis_sim.nodes.axis_controller_input import ControllerInput
from flexaxis_sim.nodes.axis_params import AXIS_PARAMS, build_axis_model


class AxisNode(Node):
    """Simulated flexible axis in a cascaded loop (see :mod:`flexaxis_sim.plant`)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__("axis", **kwargs)
        self.params = ParameterSet(AXIS_PARAMS, check=self._check)
        self.params.on_accepted = self._on_accepted
        self.params.on_rejected = lambda reason: self._publish_status("error", f"rejected: {reason}")
        config = self.params.declare(self)
        self.joints = tuple(config["joints"])
        self.dt = 1.0 / config["servo_rate_hz"]
        self.check = StreamCheck(period_ns=round(1e9 / config["servo_rate_hz"]))
        self.rejected = 0
        self._last_setpoint: tuple[list[float], list[float], list[float]] | None = None
        self._last_reply: tuple[bytes, bytes] | None = None
        positions = per_joint(config["initial_position"], self.joints, "initial_position")
        self._build(config, positions)

        servo_qos = qos.servo_qos(config["pacing"])
        self.encoder_pub = GuardedPublisher(self.create_publisher(JointState, topics.JOINT_STATES, servo_qos), "encoder")
        self.load_pub = GuardedPublisher(self.create_publisher(JointState, topics.LOAD_STATES, servo_qos), "load")
        self.status_pub = GuardedPublisher(self.create_publisher(DiagnosticArray, topics.AXIS_STATUS, qos.STATUS_QOS), "status")
        if config["input"] == "flexaxis":
            self.create_subscription(JointTrajectory, topics.SETPOINT, self._on_setpoint, servo_qos, raw=True)
        else:
            self.controller_input = ControllerInput(self, config["input"], config)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_timer(1.0, lambda: self._publish_status("warn" if self.rejected else "ok", "running"))
        self._publish_status("ok", "holding still until the first setpoint")

    # --- configuration ----------------------------------------------------------------
    def _check(self, config: Config) -> None:
        build_axis_model(config, config["joints"])

    def _build(self, config: Config, positions: list[float]) -> None:
        self.config = config
        models = build_axis_model(config, self.joints)
        # Linear plants run relative to the origin (exact rest at zero); others in absolute positions.
        self.origin = [p if _is_linear(m) else 0.0 for m, p in zip(models, positions)]
        self.steppers = [m.stepper(self.dt, initial_position=p - o) for m, p, o in zip(models, positions, self.origin)]
        self.motor = list(positions)
        self.load = list(positions)

    def _on_accepted(self, config: Config) -> None:
        # A plant change takes effect at once, from rest at the current encoder position.
        self._build(config, list(self.motor))
        self._publish_status("ok", "plant parameters changed; plant restarted at rest")

    def _on_reset(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        held = list(self._last_setpoint[0]) if self._last_setpoint is not None else list(self.motor)
        self._build(self.config, held)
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
        missing = self.check.missing_before(sp.stamp_ns)
        arrival = self.check.observe(sp.stamp_ns)
        if arrival is Arrival.DUPLICATE and self._last_reply is not None:
            self.encoder_pub.publish(self._last_reply[0])
            self.load_pub.publish(self._last_reply[1])
            return
        if arrival is Arrival.OUT_OF_ORDER:
            self.get_logger().warning(f"out-of-order setpoint at {sp.stamp_ns} ns dropped", throttle_duration_sec=1.0)
            return
        if missing and self._last_setpoint is not None:
            for _ in range(missing):  # the drive holds the last setpoint through lost cycles
                self._step(*self._last_setpoint)
            self.get_logger().warning(f"{missing} setpoint(s) lost before {sp.stamp_ns} ns", throttle_duration_sec=1.0)
        self._last_setpoint = (list(sp.position), list(sp.velocity), list(sp.acceleration))
        self._step(*self._last_setpoint)
        reply = (
            encode_joint_state(sp.stamp_ns, self.joints, self.motor),
            encode_joint_state(sp.stamp_ns, self.joints, self.load),
        )
        self._last_reply = reply
        self.encoder_pub.publish(reply[0])
        if self.config["publish_load"]:
            self.load_pub.publish(reply[1])

    def _reject(self, reason: str) -> None:
        """Count a refused setpoint; log and report at most once a second (a bad stream is 1 kHz)."""
        self.rejected += 1
        self.last_rejection = reason
        self.get_logger().warning(reason, throttle_duration_sec=1.0)

    def _step(self, position: list[float], velocity: list[float], acceleration: list[float]) -> None:
        for i, stepper in enumerate(self.steppers):
            sample = stepper.step(position[i] - self.origin[i], velocity[i], acceleration[i])
            self.motor[i] = sample.motor_position + self.origin[i]
            self.load[i] = sample.load_position + self.origin[i]

    def _publish_status(self, level: str, message: str) -> None:
        values = {
            **self.check.as_values(),
            **publish_values([self.encoder_pub, self.load_pub, self.status_pub] if hasattr(self, "status_pub") else []),
            "rejected": self.rejected,
            "last_rejection": getattr(self, "last_rejection", ""),
            "model": self.params_model(),
            "encoder_subscribers": self.encoder_pub.get_subscription_count() if hasattr(self, "encoder_pub") else 0,
            "load_subscribers": self.load_pub.get_subscription_count() if hasattr(self, "load_pub") else 0,
        }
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
