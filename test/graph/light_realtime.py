"""Realtime settings for graph tests whose claim does not depend on the servo rate.

At the default 1 kHz the three nodes take about 1.1 cores of a 2-core machine, so a realtime test
beside any other load (a CPU hog, a busy CI host) starves a node and loses samples for reasons of the
machine, not of the code under test. At 250 Hz the same graph fits in the core a hog leaves. Tests of
what 1 kHz itself gives (the tick period's tail, counted losses under load, the ros2_control timing)
keep the default rate.
"""

from __future__ import annotations

SERVO_RATE_HZ = 250.0
REALTIME = {"pacing": "realtime", "servo_rate_hz": SERVO_RATE_HZ}
"""Overrides for every node (``{"/**": REALTIME}``)."""
