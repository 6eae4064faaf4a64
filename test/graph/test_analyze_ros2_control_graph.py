"""`flexaxis analyze` on a bag the monitor recorded with the README's ros2_control settings.

The monitor measured ``joint_states`` (``feedback_topic``), the axis answered a forward_command controller's
topic; the bag says so (``monitor.feedback_topic``, ``monitor.joints``) and analyze feeds the monitor's own core
from it. On the code before the monitor core, analyze looked for ``flexaxis/joint_states``, found no measured
positions and gave every metric as NaN ("0 of 1 reported moves agree").
"""

from __future__ import annotations

import math

import pytest

from flexaxis_msgs_py.moves import parse_report_values
from flexaxis_sim.analysis import analyze_bag, compare_values

pytestmark = pytest.mark.graph


@pytest.mark.parametrize("controller", ["forward_command", "joint_trajectory"])
def test_analyze_reproduces_the_monitor_on_a_ros2_control_bag(flexaxis_graph, controller):
    graph = flexaxis_graph({
        "planner": {"law": "zv", "outputs": ["flexaxis", controller]},
        "axis": {"input": controller, "publish_load": False},
        "monitor": {"settle_s": 1.0, "measure": "encoder", "feedback_topic": "joint_states"},
    })
    move = graph.move([0.4])
    (live,) = graph.wait_report(move)
    graph.stop()

    analysis = analyze_bag(graph.bag_path)
    assert analysis.topics.measured == analysis.settings["feedback_topic"], analysis.topics
    assert analysis.topics.measured.endswith("/joint_states") and "flexaxis/" not in analysis.topics.measured
    assert analysis.settings["joints"] == list(graph.joints)
    (recomputed,) = analysis.moves
    assert recomputed.matches_monitor is True, (recomputed.mismatches, recomputed.values, live.message)
    if not math.isfinite(parse_report_values(live.values)["residual_vibration_m"]):  # analyze agreed; nothing more to show
        pytest.xfail(f"the monitor lost the axis's joint_states live (the known ros2_control loss): {live.message}; "
                     f"recorded {analysis.message_counts}")
    assert math.isfinite(recomputed.values["residual_vibration_m"]), (recomputed.values, live.message)
    assert recomputed.matches_monitor is True, recomputed.mismatches
    assert compare_values(recomputed.values, parse_report_values(live.values)) == ()
    recorded = analysis.streams["measured"]["recorded"]
    assert {k: analysis.streams["measured"]["recomputed"][k] for k in recorded} == recorded  # the monitor's loss counts
