"""Bases: the rest-to-rest profiles a law's filter acts on, all exact piecewise polynomials.

- :mod:`.knots`: ``KnotProfile``, p(t) = p0 + Σ c_k (t − t_k)₊^{m_k}/m_k! (the basis
  every filter maps exactly);
- :mod:`.bangbang`: the bang-bang in acceleration (trapezoidal velocity), time-optimal
  under v_max, a_max, with T1, T2 ≥ T_j for the jerk laws (``size_bangbang``);
- :mod:`.jerk_limited`: Ruckig's time-optimal jerk-limited profile, from any state
  (``ruckig_move``);
- :mod:`.smooth`: the sine, square-sine and minimum-jerk laws of the paper's section 2.2.
"""

from flexaxis_planner.bases.bangbang import BangBang, size_bangbang, stretch_bangbang
from flexaxis_planner.bases.jerk_limited import RuckigMove, ruckig_move
from flexaxis_planner.bases.knots import KnotProfile
from flexaxis_planner.bases.smooth import SMOOTH_LAWS, SmoothLaw, SmoothMove

__all__ = [
    "KnotProfile",
    "BangBang",
    "size_bangbang",
    "stretch_bangbang",
    "RuckigMove",
    "ruckig_move",
    "SMOOTH_LAWS",
    "SmoothLaw",
    "SmoothMove",
]
