"""A fast stream into a node too slow for it, through rclpy's EventsExecutor: the native heap stays flat.

A 1 kHz publisher and a subscription whose handler needs 2 ms per message, in one process: the reader's
KEEP_LAST history overwrites most samples. Through a plain subscription, each overwritten sample leaves
an executor event queued (about 150 bytes of native memory each, measured with glibc's ``mallinfo2``,
which Python's own allocator does not use for these small blocks); through :class:`BatchedSubscription`
the heap stays where it was. Timed (seconds of traffic), so marked slow.
"""

from __future__ import annotations

import ctypes
import threading
import time

import pytest
from std_msgs.msg import UInt64

from flexaxis_msgs_py.runtime.backlog import BatchedSubscription

pytestmark = pytest.mark.slow

RUN_S = 12.0
HANDLE_S = 0.002  # twice the stream's period: the node keeps up with half of it at best


class _MallInfo2(ctypes.Structure):
    _fields_ = [(name, ctypes.c_size_t) for name in ("arena", "ordblks", "smblks", "hblks", "hblkhd", "usmblks",
                                                      "fsmblks", "uordblks", "fordblks", "keepcost")]


def native_in_use_bytes() -> int:
    """Bytes glibc's malloc has handed out and not had back (every arena)."""
    libc = ctypes.CDLL("libc.so.6")
    libc.mallinfo2.restype = _MallInfo2
    return int(libc.mallinfo2().uordblks)


def overloaded(ros_context, batched: bool) -> dict:
    """Growth of the native heap per sample lost while a slow handler reads a 1 kHz stream (after a warm-up)."""
    from rclpy.experimental import EventsExecutor
    from rclpy.node import Node
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

    topic = f"/batched_probe_{int(batched)}"
    pub_node = Node("batched_probe_pub", context=ros_context)
    sub_node = Node("batched_probe_sub", context=ros_context)
    qos = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT)
    pub = pub_node.create_publisher(UInt64, topic, qos)
    seen = {"handled": 0, "last": -1}

    def handler(msg: UInt64) -> None:
        seen["handled"] += 1
        seen["last"] = msg.data
        time.sleep(HANDLE_S)  # a starved node's handler (the GIL released, so the publisher thread keeps its pace)

    batched_sub = None
    if batched:
        batched_sub = BatchedSubscription(sub_node, UInt64, topic, handler, qos, limit=qos.depth, on_error=pytest.fail, raw=False)
    else:
        sub_node.create_subscription(UInt64, topic, handler, qos)
    stop = threading.Event()
    sent = {"n": 0}

    def publish() -> None:
        due = time.perf_counter()
        while not stop.is_set():
            pub.publish(UInt64(data=sent["n"]))
            sent["n"] += 1
            due += 0.001
            ahead = due - time.perf_counter()
            if ahead > 0:  # behind: publish at once, without giving the GIL away
                time.sleep(ahead)

    executor = EventsExecutor(context=ros_context)
    executor.add_node(sub_node)
    publisher = threading.Thread(target=publish, daemon=True)
    publisher.start()
    try:
        start = time.monotonic()
        marks: dict[str, tuple[int, int, int]] = {}
        while time.monotonic() - start < RUN_S:
            executor.spin_once(timeout_sec=0.05)
            if "warm" not in marks and time.monotonic() - start >= RUN_S / 3:  # the history full, pools grown
                marks["warm"] = (native_in_use_bytes(), sent["n"], seen["handled"])
        marks["end"] = (native_in_use_bytes(), sent["n"], seen["handled"])
    finally:
        stop.set()
        publisher.join()
        executor.shutdown(timeout_sec=1.0)
        sub_node.destroy_node()
        pub_node.destroy_node()
    (heap0, sent0, handled0), (heap1, sent1, handled1) = marks["warm"], marks["end"]
    lost = (sent1 - sent0) - (handled1 - handled0)
    return {"lost": lost, "bytes_per_lost": (heap1 - heap0) / max(lost, 1), "handled": handled1 - handled0,
            "batches": None if batched_sub is None else batched_sub.batches}


def test_a_plain_subscription_leaves_native_memory_behind_per_sample_lost(ros_context):
    """The control: rclpy's EventsExecutor as it is, an event queued per sample the history overwrote."""
    run = overloaded(ros_context, batched=False)
    assert run["lost"] > 2000, run  # overloaded, or the comparison below says nothing
    assert run["bytes_per_lost"] > 50, run


def test_a_batched_subscription_keeps_the_native_heap_flat(ros_context):
    run = overloaded(ros_context, batched=True)
    assert run["lost"] > 2000, run
    assert run["batches"] > 10, run  # the backlog was handled in scheduled batches, not only at once
    # An executor event is about 150 bytes; a tenth of that per lost sample would still be the leak, slower.
    assert run["bytes_per_lost"] < 15, run
