"""How long ``import skillforge`` and ``skillforge --help`` take, against a bare interpreter (issue 18's targets:
import <= 0.1 s above bare, --help <= 0.5 s). Medians of ``--repeats`` fresh processes each.

    .venv/bin/python benchmarks/bench_import.py --repeats 5 [--json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path

BIN = Path(sys.executable).parent


def wall(command: list[str], repeats: int) -> float:
    times = []
    for _ in range(repeats):
        started = time.perf_counter()
        subprocess.run(command, check=True, capture_output=True)
        times.append(time.perf_counter() - started)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    bare = wall([sys.executable, "-c", "pass"], args.repeats)
    imported = wall([sys.executable, "-c", "import skillforge"], args.repeats)
    helped = wall([str(BIN / "skillforge"), "--help"], args.repeats)
    gym = wall([sys.executable, "-c", "import skillforge, gymnasium; gymnasium.make('skillforge/Reach-v0')"],
               args.repeats)
    result = {"bare_s": round(bare, 3), "import_skillforge_s": round(imported, 3),
              "import_above_bare_s": round(imported - bare, 3), "help_s": round(helped, 3),
              "gymnasium_make_reach_s": round(gym, 3), "repeats": args.repeats}
    print(json.dumps(result, indent=2) if args.json else "\n".join(f"{k}: {v}" for k, v in result.items()))


if __name__ == "__main__":
    main()
