"""The replay's pacing on the monitor's progress: a progress standing still lets one more window out.

The progress is the oldest of the servo streams' latest stamps. In the fast-replay graph test a stream's last
50 samples reached the monitor 5 s late, only when the player sent on: waiting for the progress was a deadlock
that ended in "the rest went out unpaced" (and lost samples). Here the progress is fed by hand.
"""

from __future__ import annotations

import time

import pytest

from flexaxis_msgs_py.cdr import encode_joint_state
from flexaxis_sim.replay import player as player_module
from flexaxis_sim.replay.player import PROGRESS_WINDOW_S, BagPlayer, PlayResult

MS = 1_000_000
FIRST = 10**18


@pytest.fixture
def player(ros_context, monkeypatch):
    from rclpy.node import Node

    monkeypatch.setattr(player_module, "PROGRESS_NUDGE_S", 0.05)
    monkeypatch.setattr(player_module, "PROGRESS_STALL_S", 0.5)
    node = Node("replay_pacing_test", context=ros_context)
    bag_player = BagPlayer(node, None, [], rate=0.0, pacing="realtime")
    yield bag_player
    bag_player.close()
    node.destroy_node()


def progress(player: BagPlayer, stamp_ns: int) -> None:
    player._on_progress(bytes(encode_joint_state(stamp_ns, (), [])))


def test_a_progress_standing_still_lets_one_more_window_out_and_pacing_goes_on(player):
    window = round(PROGRESS_WINDOW_S * 1e9)
    result = PlayResult()
    spins = []
    real_spin = player._spin
    player._spin = lambda seconds: spins.append(seconds) or real_spin(seconds)

    def waits(stamp_ns: int) -> int:
        """How many times the player spun waiting before ``stamp_ns`` could go out."""
        before = len(spins)
        player._await_progress(stamp_ns, FIRST, result)
        return len(spins) - before

    progress(player, FIRST)
    assert waits(FIRST + window) == 0  # within the window: goes out at once
    ahead = FIRST + window + MS
    started = time.monotonic()
    assert waits(ahead) > 0
    assert time.monotonic() - started >= 0.05 and result.nudges == 1 and not result.pacing_stalled
    # the player went on from there: one more window without a word from the monitor
    assert waits(ahead + window) == 0 and result.nudges == 1
    # the monitor's progress moves again: the pacing follows it
    progress(player, ahead + window)
    assert waits(ahead + 2 * window) == 0
    assert result.nudges == 1 and not result.pacing_stalled


def test_a_progress_that_never_moves_again_stops_the_pacing(player):
    window = round(PROGRESS_WINDOW_S * 1e9)
    result = PlayResult()
    progress(player, FIRST)
    stamp = FIRST
    started = time.monotonic()
    while not result.pacing_stalled:
        stamp += window + MS
        player._await_progress(stamp, FIRST, result)
        assert time.monotonic() - started < 30, "the pacing never gave up"
    assert result.nudges >= 5  # went on every 0.05 s until 0.5 s without progress
