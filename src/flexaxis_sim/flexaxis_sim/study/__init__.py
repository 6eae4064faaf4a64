"""`flexaxis study`: the paper's numerical study (figs. 4, 7, 9-12, eqs. (2), (4)) and its claims table.

``run_study(out_dir, quick=False) -> StudyResult`` runs every sweep on the paper's move with
the offline cores (``flexaxis_planner`` laws, eq. (1) and the two-mass axis of ``flexaxis_sim``),
evaluates the claims (``claims.evaluate_claims``) and writes the figures, ``study.json``,
``claims.md`` and ``study.md``.
"""

from flexaxis_sim.study.claims import CLAIM_EVALUATORS, Claim, evaluate_claims
from flexaxis_sim.study.runner import STUDY_FILES, StudyResult, compute_numbers, run_study
from flexaxis_sim.study.scenario import Scenario, StudyGrid, paper_scenario

__all__ = ["CLAIM_EVALUATORS", "Claim", "evaluate_claims", "STUDY_FILES", "StudyResult", "compute_numbers",
           "run_study", "Scenario", "StudyGrid", "paper_scenario"]
