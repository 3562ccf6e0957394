"""Plain-text tables of results for the terminal."""

from __future__ import annotations


def _pm(mean, std, scale=1.0, digits=1) -> str:
    if mean is None:
        return "-"
    return f"{mean * scale:.{digits}f} ± {std * scale:.{digits}f}"


def result_table(doc: dict) -> str:
    """Mean ± std over runs of the final greedy test in a summary.json document."""
    a = doc["aggregate"]
    rows = [
        ("success (%)", _pm(a["success_rate_mean"], a["success_rate_std"], 100)),
        ("no failure (%)", _pm(a["no_failure_rate_mean"], a["no_failure_rate_std"], 100)),
        ("truncated (%)", _pm(a["truncation_rate_mean"], a["truncation_rate_std"], 100)),
        ("path (cm)", _pm(a["path_length_cm_mean"], a["path_length_cm_std"], 1, 2)),
        ("path (moves)", _pm(a["path_steps_mean"], a["path_steps_std"], 1, 2)),
    ]
    head = (f"scenario {doc['scenario']}, {doc['algorithm']} Q, {len(doc['runs'])} runs x "
            f"{doc['test_episodes']} greedy test episodes after {doc['episodes_done']:,} "
            f"training episodes ({doc['train_seconds']:.1f} s, "
            f"{doc['episodes_per_second']:,.0f} episodes/s)")
    width = max(len(k) for k, _ in rows)
    return "\n".join([head] + [f"  {k:<{width}}  {v}" for k, v in rows])
