"""The names of the logged quantities that training writes and the report reads, declared once.
Torch-free and importing nothing of ours, so the results stage reads the same names."""
from __future__ import annotations

# A batch's weights (weighting.weight_stats): train.csv, every mode.
WEIGHT_ESS = "weight_ess"                      # (sum w)^2 / (B sum w^2): 1 uniform
WEIGHT_MAX = "weight_max"                      # max w / mean w
WEIGHT_TD_CORR = "weight_td_corr"              # corr(w, |TD error|) over the batch
WEIGHT_ENTROPY = "weight_entropy_normalized"   # entropy of w / log B: 1 uniform
WEIGHT_STATS = (WEIGHT_ESS, WEIGHT_MAX, WEIGHT_TD_CORR, WEIGHT_ENTROPY)

DISCOR = "discor_"  # the prefix of DisCor's own quantities in train.csv


def discor(quantity: str, model: int = 0) -> str:
    """DisCor's ``quantity`` of error model ``model`` (counted from 0; one per critic online, one in
    the tabular modes): discor("tau") is "discor_tau1"."""
    return f"{DISCOR}{quantity}{model + 1}"


DISCOR_TAU1 = discor("tau")                    # the temperature of the first error model's weights
DISCOR_DELTA_TABLE_MEAN = "discor_delta_mean"  # exact mode: Delta's mean over every (s, a), one table

# The Monte-Carlo check of the critics (evaluation/error_tracking.py): eval.csv.
MC_RETURN_TO_GO_MEAN = "mc_return_to_go_mean"
MC_Q_ABS_ERROR = "mc_q_abs_error"
MC_DELTA_MEAN = "mc_delta_mean"
MC_DELTA_COVERS_FRAC = "mc_delta_covers_frac"
MC_DELTA_SPEARMAN = "mc_delta_spearman"
