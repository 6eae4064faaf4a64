"""Former home of the shaper table, kept so that ``flexaxis_planner.shapers.make_shaper`` still imports.

The table lives in :mod:`flexaxis_planner.filters.shapers`.
"""

from flexaxis_planner.filters.shapers import *  # noqa: F401,F403
from flexaxis_planner.filters.shapers import __all__  # noqa: F401
