"""Former home of the move metrics, kept so that ``flexaxis_sim.metrics.move_metrics`` still imports.

The metrics live in :mod:`flexaxis_sim.measure.metrics`.
"""

from flexaxis_sim.measure.metrics import *  # noqa: F401,F403
from flexaxis_sim.measure.metrics import __all__  # noqa: F401
