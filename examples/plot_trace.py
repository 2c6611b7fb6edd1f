"""Plot a run's rewards, episode outcomes and skill spans from its trace.rrd, as a PNG.

    .venv/bin/python examples/plot_trace.py runs/<task>-<learner>/<stamp> [--out trace.png]

Everything comes from the recording itself, read with rerun-sdk's own reader (through
``skillforge.tracing.reader``): no run files besides trace.rrd are needed.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

from skillforge.tracing.reader import read_scalars, read_skill_spans


def plot(trace: Path, out: Path) -> Path:
    steps, rewards = read_scalars(trace, "metrics/reward")
    ep_steps, successes = read_scalars(trace, "episodes/success")
    spans = read_skill_spans(trace)
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(9, 5.5), sharex=True, height_ratios=[2, 1.4])
    top.plot(steps, rewards, lw=1.2, label="reward")
    for step, ok in zip(ep_steps, successes):
        top.axvline(step, color="tab:green" if ok > 0.5 else "tab:red", ls="--", lw=0.8)
    top.set_ylabel("reward per step")
    top.set_title(f"{trace.parent.name}: {int(sum(successes))}/{len(successes)} episodes succeeded "
                  "(dashed: episode ends, green = success)")
    leaves = [s for s in spans if "/" in s["path"].split("/", 1)[-1]] or spans
    names = sorted({s["skill"] for s in leaves})
    colours = {"success": "tab:green", "failure": "tab:red", "timeout": "tab:orange"}
    for s in leaves:
        bottom.barh(names.index(s["skill"]), max(s["end_step"] - s["start_step"], 0.5), left=s["start_step"],
                    color=colours.get(s["outcome"], "grey"), edgecolor="black", lw=0.3)
    bottom.set_yticks(range(len(names)), names)
    bottom.set_xlabel("step")
    bottom.set_title("skills (green success, red failure, orange timeout)", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run", type=Path, help="a run directory (or its trace.rrd)")
    parser.add_argument("--out", type=Path, default=None, help="PNG path (default: <run>/trace_plot.png)")
    args = parser.parse_args()
    trace = args.run if args.run.suffix == ".rrd" else args.run / "trace.rrd"
    print(plot(trace, args.out or trace.parent / "trace_plot.png"))


if __name__ == "__main__":
    main()
