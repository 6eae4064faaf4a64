"""flexaxis_sim: the simulated flexible axis, the monitor, bags and the paper's study.

Sub-packages: :mod:`.plant` (axis models), :mod:`.measure` (metrics, identification, move
tracking), :mod:`.bag` (rosbag2 MCAP writing and reading), :mod:`.analysis` (metrics
recomputed from a bag, reports, figures), :mod:`.replay`, :mod:`.nodes` (axis and monitor),
:mod:`.graph` (launcher, client, demo), :mod:`.study`, :mod:`.verbs`.
"""
