"""Success tables for evaluations: Wilson intervals, markdown, JSON and a bar chart."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any


def wilson_interval(successes: int, trials: int, z: float = 1.959964) -> tuple[float, float]:
    """95% Wilson score interval: honest near 0 and 1, where the normal approximation is not."""
    if trials == 0:
        return (0.0, 1.0)
    p = successes / trials
    denom = 1 + z * z / trials
    centre = (p + z * z / (2 * trials)) / denom
    half = z * math.sqrt(p * (1 - p) / trials + z * z / (4 * trials * trials)) / denom
    return (max(0.0, centre - half), min(1.0, centre + half))


def summarize_outcomes(outcomes: dict[str, list[bool]], groups: dict[str, str], case_kind: str = "case",
                       group_kind: str = "group") -> dict[str, Any]:
    """Per-case and per-group rates (``per_<case_kind>``, ``per_<group_kind>``); the headline is the mean over cases,
    its ``ci95`` the Wilson interval of all trials pooled (an evaluation gives every case the same number)."""
    per_case = {}
    for name, results in outcomes.items():
        n, k = len(results), sum(results)
        lo, hi = wilson_interval(k, n)
        per_case[name] = {group_kind: groups.get(name, name), "success_rate": k / n if n else 0.0,
                          "successes": k, "trials": n, "ci95": [round(lo, 4), round(hi, 4)]}
    per_group: dict[str, dict[str, Any]] = {}
    for name, row in per_case.items():
        group = per_group.setdefault(row[group_kind], {"successes": 0, "trials": 0, f"{case_kind}s": []})
        group["successes"] += row["successes"]
        group["trials"] += row["trials"]
        group[f"{case_kind}s"].append(name)
    for group in per_group.values():
        group["success_rate"] = group["successes"] / group["trials"] if group["trials"] else 0.0
        group["ci95"] = [round(v, 4) for v in wilson_interval(group["successes"], group["trials"])]
    rates = [row["success_rate"] for row in per_case.values()]
    pooled = wilson_interval(sum(r["successes"] for r in per_case.values()), sum(r["trials"] for r in per_case.values()))
    return {"success_rate": sum(rates) / len(rates) if rates else 0.0, "ci95": [round(v, 4) for v in pooled],
            f"per_{case_kind}": per_case, f"per_{group_kind}": per_group}


def _pct(rate: float) -> str:
    return f"{100 * rate:.1f}%"


def markdown_table(result: dict[str, Any], case_kind: str = "case", group_kind: str = "group") -> str:
    """One row per case: policy rate with its interval, and the random baseline beside it if run."""
    baseline = result.get("random_baseline")
    head = f"| {case_kind} | {group_kind} | trials | success | 95% CI |"
    rule = "|---|---|---|---|---|"
    if baseline:
        head += " random policy | random 95% CI |"
        rule += "---|---|"
    lines = [f"Evaluation of `{result['source']}` on task `{result['task']}`, {result['cases']}", "", head, rule]
    for name, row in result[f"per_{case_kind}"].items():
        line = (f"| {name} | {row[group_kind]} | {row['trials']} | {_pct(row['success_rate'])} | "
                f"{_pct(row['ci95'][0])}–{_pct(row['ci95'][1])} |")
        if baseline:
            b = baseline[f"per_{case_kind}"][name]
            line += f" {_pct(b['success_rate'])} | {_pct(b['ci95'][0])}–{_pct(b['ci95'][1])} |"
        lines.append(line)
    mean = f"| **mean over {case_kind}s** | | | **{_pct(result['success_rate'])}** | |"
    if baseline:
        mean += f" **{_pct(baseline['success_rate'])}** | |"
    lines.append(mean)
    return "\n".join(lines) + "\n"


def bar_chart(result: dict[str, Any], path: Path, case_kind: str = "case") -> None:
    """Success per case with 95% intervals, the random baseline as a second bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = list(result[f"per_{case_kind}"])
    x = np.arange(len(names))
    series = [("policy", result)] + ([("random policy", result["random_baseline"])]
                                     if result.get("random_baseline") else [])
    width = 0.8 / len(series)
    fig, ax = plt.subplots(figsize=(max(5.0, 1.0 + 0.9 * len(names)), 3.6))
    for i, (label, res) in enumerate(series):
        rows = [res[f"per_{case_kind}"][n] for n in names]
        rates = np.array([r["success_rate"] for r in rows])
        err = np.array([[r["success_rate"] - r["ci95"][0], r["ci95"][1] - r["success_rate"]] for r in rows]).T
        ax.bar(x + (i - (len(series) - 1) / 2) * width, rates, width, yerr=err, capsize=3, label=label)
    ax.set_xticks(x, names, rotation=30, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (95% Wilson CI)")
    ax.set_title(f"{result['source']} on {result['task']} ({result['cases']})")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
