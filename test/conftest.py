"""Shared fixtures: an isolated rclpy context (no graph needed) and a unique DDS domain."""

from __future__ import annotations

import os

import pytest

os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ.setdefault("FLEXAXIS_TEST_DOMAIN", os.environ["ROS_DOMAIN_ID"])  # the flexaxis_graph fixture's domain


@pytest.fixture
def ros_context():
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context)
    yield context
    rclpy.try_shutdown(context=context)
