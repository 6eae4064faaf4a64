"""``flexaxis replay``: republish a recording on the graph, as ``ros2 bag play`` would.

- :mod:`.plan` (pure, no ROS): which topics are replayed, with which contract kind, and
  when each message is due (:class:`ReplayClock`).
- :mod:`.player` (rclpy): :class:`~flexaxis_sim.replay.player.BagPlayer` publishes the
  recorded bytes with the contract QoS, waiting for a live monitor's reports where the
  recording has them.

Importing this package does not import rclpy (the player is imported where it plays).
"""

from __future__ import annotations

from flexaxis_sim.replay.plan import ReplayClock, ReplayTopic, check_rate, replay_offsets_s, replay_topics

__all__ = ["ReplayClock", "ReplayTopic", "check_rate", "replay_offsets_s", "replay_topics"]
