"""Per-message cost of the CDR codec against the rclpy path it replaces, for setpoints and encoder samples.

Peer (rclpy): encode = build the dataclass, ``convert.*_to_msg``, ``serialize_message``;
decode = ``deserialize_message``, ``convert.*_from_msg``. Codec: ``encode_*`` (or the cached
``SetpointEncoder`` / ``JointStateEncoder``) and ``decode_*``, which validate exactly as convert does.
Every message has its own stamp and values (numpy arrays, as the nodes hold them). The figure is the
best of ``repeats`` rounds over ``messages`` messages, in CPU microseconds per message; ratios are peer
time divided by codec time, measured in the same run.

Run: ``.venv/bin/python bench/bench_cdr.py [--messages N] [--joints N]``
"""

from __future__ import annotations

import argparse
import gc
import time
from collections.abc import Callable

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import JointTrajectory

from flexaxis_msgs_py.cdr import (
    JointStateEncoder,
    SetpointEncoder,
    decode_joint_state,
    decode_setpoint,
    encode_joint_state,
    encode_setpoint,
)
from flexaxis_msgs_py.convert import (
    EncoderSample,
    Setpoint,
    encoder_from_msg,
    encoder_to_msg,
    setpoint_from_msg,
    setpoint_to_msg,
)

T0_NS = 1_700_000_000_000_000_000


def _best_us(loops: dict[str, Callable[[], None]], messages: int, repeats: int) -> dict[str, float]:
    """CPU microseconds per message of each loop, best of ``repeats`` rounds that run every loop once.

    Process CPU time, not wall time: the machine is shared, and a descheduled process is not working.
    """
    best = dict.fromkeys(loops, float("inf"))
    for _ in range(repeats):
        for label, loop in loops.items():
            gc.collect()
            start = time.process_time()
            loop()
            best[label] = min(best[label], time.process_time() - start)
    return {f"{label} [us]": seconds / messages * 1e6 for label, seconds in best.items()}


def run(messages: int = 20_000, joints: int = 3, repeats: int = 5) -> dict[str, float]:
    """Microseconds per message for each path, and the peer/codec ratios."""
    names = tuple(f"axis_{i}" for i in range(joints))
    rng = np.random.default_rng(0)
    stamps = [T0_NS + k * 1_000_000 for k in range(messages)]
    values = [tuple(rng.normal(size=joints) for _ in range(3)) for _ in range(messages)]
    setpoint_encoder, state_encoder = SetpointEncoder(names), JointStateEncoder(names)

    ours_sp = [encode_setpoint(t, names, *v) for t, v in zip(stamps, values)]
    ref_sp = [serialize_message(setpoint_to_msg(Setpoint(t, names, *v))) for t, v in zip(stamps, values)]
    ours_js = [encode_joint_state(t, names, v[0], v[1]) for t, v in zip(stamps, values)]
    ref_js = [serialize_message(encoder_to_msg(EncoderSample(t, names, v[0], v[1]))) for t, v in zip(stamps, values)]
    pairs = list(zip(stamps, values))
    ref, ref_js, ours_sp, ours_js = ([(b,) for b in blobs] for blobs in (ref_sp, ref_js, ours_sp, ours_js))

    def each(step: Callable[..., object], items: list) -> Callable[[], None]:
        """A loop that applies ``step`` to every item and drops the results, as a node does."""

        def loop() -> None:
            for item in items:
                step(*item)

        return loop

    def rclpy_setpoint_encode(t, v):
        return serialize_message(setpoint_to_msg(Setpoint(t, names, *v)))

    def rclpy_encoder_encode(t, v):
        return serialize_message(encoder_to_msg(EncoderSample(t, names, v[0], v[1])))

    loops = {
        "setpoint encode, rclpy": each(rclpy_setpoint_encode, pairs),
        "setpoint encode, codec": each(lambda t, v: encode_setpoint(t, names, *v), pairs),
        "setpoint encode, SetpointEncoder": each(lambda t, v: setpoint_encoder.encode(t, *v), pairs),
        "setpoint decode, rclpy": each(lambda b: setpoint_from_msg(deserialize_message(b, JointTrajectory), names), ref),
        "setpoint decode, codec": each(lambda b: decode_setpoint(b, names), ours_sp),
        "encoder encode, rclpy": each(rclpy_encoder_encode, pairs),
        "encoder encode, codec": each(lambda t, v: encode_joint_state(t, names, v[0], v[1]), pairs),
        "encoder encode, JointStateEncoder": each(lambda t, v: state_encoder.encode(t, v[0], v[1]), pairs),
        "encoder decode, rclpy": each(lambda b: encoder_from_msg(deserialize_message(b, JointState), names), ref_js),
        "encoder decode, codec": each(lambda b: decode_joint_state(b, names), ours_js),
    }
    result = _best_us(loops, messages, repeats)
    for kind, cached in (("setpoint", "SetpointEncoder"), ("encoder", "JointStateEncoder")):
        peer = result[f"{kind} encode, rclpy [us]"] + result[f"{kind} decode, rclpy [us]"]
        codec = result[f"{kind} encode, codec [us]"] + result[f"{kind} decode, codec [us]"]
        with_cached = result[f"{kind} encode, {cached} [us]"] + result[f"{kind} decode, codec [us]"]
        for step in ("encode", "decode"):
            ratio = result[f"{kind} {step}, rclpy [us]"] / result[f"{kind} {step}, codec [us]"]
            result[f"{kind} {step} ratio rclpy/codec"] = ratio
        result[f"{kind} encode+decode ratio rclpy/codec"] = peer / codec
        result[f"{kind} encode+decode ratio rclpy/codec ({cached})"] = peer / with_cached
    return result


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--messages", type=int, default=20_000)
    parser.add_argument("--joints", type=int, default=3)
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    result = run(args.messages, args.joints, args.repeats)
    print(f"{args.messages} messages, {args.joints} joints, best of {args.repeats}")
    width = max(map(len, result))
    for key, value in result.items():
        print(f"{key:<{width}}  {value:8.2f}")


if __name__ == "__main__":
    main()
