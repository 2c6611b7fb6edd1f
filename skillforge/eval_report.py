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


def summarize_outcomes(outcomes: dict[str, list[bool]], categories: dict[str, str]) -> dict[str, Any]:
    """Per-object and per-category rates; the headline rate is the mean over objects."""
    per_object = {}
    for name, results in outcomes.items():
        n, k = len(results), sum(results)
        lo, hi = wilson_interval(k, n)
        per_object[name] = {"category": categories.get(name, name), "success_rate": k / n if n else 0.0,
                            "successes": k, "trials": n, "ci95": [round(lo, 4), round(hi, 4)]}
    per_category: dict[str, dict[str, Any]] = {}
    for name, row in per_object.items():
        cat = per_category.setdefault(row["category"], {"successes": 0, "trials": 0, "objects": []})
        cat["successes"] += row["successes"]
        cat["trials"] += row["trials"]
        cat["objects"].append(name)
    for cat in per_category.values():
        cat["success_rate"] = cat["successes"] / cat["trials"] if cat["trials"] else 0.0
        cat["ci95"] = [round(v, 4) for v in wilson_interval(cat["successes"], cat["trials"])]
    rates = [row["success_rate"] for row in per_object.values()]
    return {"success_rate": sum(rates) / len(rates) if rates else 0.0, "per_object": per_object,
            "per_category": per_category}


def _pct(rate: float) -> str:
    return f"{100 * rate:.1f}%"


def markdown_table(result: dict[str, Any]) -> str:
    """One row per object: policy rate with its interval, and the random baseline beside it if run."""
    baseline = result.get("random_baseline")
    head = "| object | category | trials | success | 95% CI |"
    rule = "|---|---|---|---|---|"
    if baseline:
        head += " random policy | random 95% CI |"
        rule += "---|---|"
    lines = [f"Evaluation of `{result['source']}` on task `{result['task']}`, objects `{result['objects']}`", "",
             head, rule]
    for name, row in result["per_object"].items():
        line = (f"| {name} | {row['category']} | {row['trials']} | {_pct(row['success_rate'])} | "
                f"{_pct(row['ci95'][0])}–{_pct(row['ci95'][1])} |")
        if baseline:
            b = baseline["per_object"][name]
            line += f" {_pct(b['success_rate'])} | {_pct(b['ci95'][0])}–{_pct(b['ci95'][1])} |"
        lines.append(line)
    mean = f"| **mean over objects** | | | **{_pct(result['success_rate'])}** | |"
    if baseline:
        mean += f" **{_pct(baseline['success_rate'])}** | |"
    lines.append(mean)
    return "\n".join(lines) + "\n"


def bar_chart(result: dict[str, Any], path: Path) -> None:
    """Success per object with 95% intervals, the random baseline as a second bar."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    names = list(result["per_object"])
    x = np.arange(len(names))
    series = [("policy", result)] + ([("random policy", result["random_baseline"])]
                                     if result.get("random_baseline") else [])
    width = 0.8 / len(series)
    fig, ax = plt.subplots(figsize=(max(5.0, 1.0 + 0.9 * len(names)), 3.6))
    for i, (label, res) in enumerate(series):
        rows = [res["per_object"][n] for n in names]
        rates = np.array([r["success_rate"] for r in rows])
        err = np.array([[r["success_rate"] - r["ci95"][0], r["ci95"][1] - r["success_rate"]] for r in rows]).T
        ax.bar(x + (i - (len(series) - 1) / 2) * width, rates, width, yerr=err, capsize=3, label=label)
    ax.set_xticks(x, names, rotation=30, ha="right")
    ax.set_ylim(0, 1.05)
    ax.set_ylabel("success rate (95% Wilson CI)")
    ax.set_title(f"{result['source']} on {result['task']} ({result['objects']})")
    ax.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
