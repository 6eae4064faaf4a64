"""Measurement of moves from sampled signals (pure numpy/scipy).

- :mod:`.metrics`: residual vibration (fit of the lag exponential and the damped mode after
  T_f), maximum error after T_f, cycle time (first instant after which the error stays in
  the band);
- :mod:`.identification`: the mode (frequency, damping) from a free response;
- :mod:`.move_tracker`: cuts setpoint and measured streams into moves and measures each;
- :mod:`.stream_check`: gaps, duplicates and reordering in a stamped stream.
"""
