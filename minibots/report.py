"""Plain-text tables of results for the terminal, and the one 'mean ± std' format."""

from __future__ import annotations

import math


def plus_minus(mean, std, digits: int = 1, scale: float = 1.0) -> str:
    """'mean ± std', scaled and rounded to ``digits``; '-' without a mean (None or NaN)."""
    if mean is None or math.isnan(mean):
        return "-"
    return f"{mean * scale:.{digits}f} ± {std * scale:.{digits}f}"


def result_table(doc: dict) -> str:
    """Mean ± std over runs of the final greedy test in a summary.json document."""
    a = doc["aggregate"]
    rows = [
        ("success (%)", plus_minus(a["success_rate_mean"], a["success_rate_std"], scale=100)),
        ("no failure (%)", plus_minus(a["no_failure_rate_mean"], a["no_failure_rate_std"],
                                      scale=100)),
        ("truncated (%)", plus_minus(a["truncation_rate_mean"], a["truncation_rate_std"],
                                     scale=100)),
        ("path (cm)", plus_minus(a["path_length_cm_mean"], a["path_length_cm_std"], 2)),
        ("path (moves)", plus_minus(a["path_steps_mean"], a["path_steps_std"], 2)),
    ]
    head = (f"scenario {doc['scenario']}, {doc['algorithm']} Q, {len(doc['runs'])} runs x "
            f"{doc['test_episodes']} greedy test episodes after {doc['episodes_done']:,} "
            f"training episodes ({doc['train_seconds']:.1f} s, "
            f"{doc['episodes_per_second']:,.0f} episodes/s)")
    width = max(len(k) for k, _ in rows)
    return "\n".join([head] + [f"  {k:<{width}}  {v}" for k, v in rows])
