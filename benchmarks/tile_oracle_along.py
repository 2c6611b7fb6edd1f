"""The task's ground-truth progress (what reward=tile_oracle pays the changes of) at each share of the expert's way.

The counterpart of tile_score_along.py for the oracle: the held tile teleported to shares 0, 0.05, .., 1 of the
scripted expert's learned segment in validation contexts (seeds 30000+), the mean progress printed.

    MUJOCO_GL=egl python benchmarks/tile_oracle_along.py --seeds 30000:30004 task.grid.open_beyond=true
"""

from __future__ import annotations

import argparse

import numpy as np
from tile_score_along import SEGMENT, SHARES

from skillforge.tasks.tile.start import start_under_cell
from skillforge.testing import make_env


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="30000:30004", help="validation seeds, start:stop")
    parser.add_argument("overrides", nargs="*", help="more task overrides (task.grid.open_beyond=true)")
    args = parser.parse_args()
    env = make_env("tile", *SEGMENT, "task.views.render=false", *args.overrides)
    task = env.unwrapped
    shares = SHARES
    rows = []
    start, stop = map(int, args.seeds.split(":"))
    for seed in range(start, stop):
        env.reset(seed=seed, options={"evaluation": True})
        row = []
        for share in shares:
            start_under_cell(task, float(share))
            row.append(task.quantities()["progress"])
        rows.append(row)
    print("share    " + " ".join(f"{s:.2f}" for s in shares))
    print("progress " + " ".join(f"{v:.2f}" for v in np.mean(rows, 0)))


if __name__ == "__main__":
    main()
