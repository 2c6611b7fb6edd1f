"""Write a policy-only copy of a PPO checkpoint (what ships as ``pretrained:NAME``):

    .venv/bin/python -m skillforge.plugins.learners.ppo.export runs/grasp-ppo/<stamp> plugins/learners/ppo/pretrained/grasp.pt

The critic and the optimizer state are dropped (a fifth of the size); the copy evaluates and acts
exactly like the original but cannot be resumed. Several runs before the target make an ensemble, one
file that acts with the mean of their actions (the runs must share the task view and the network):

    .venv/bin/python -m skillforge.plugins.learners.ppo.export runs/grasp-ppo/A runs/grasp-ppo/B grasp.pt

An ensemble source (a file or ``pretrained:NAME``) adds all its members: ``pretrained:grasp runs/grasp-ppo/C``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from skillforge.plugins.learners.ppo.checkpoint import ENSEMBLE_RULES, export_ensemble, resolve_checkpoint

from skillforge.errors import SkillforgeError


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sources", nargs="+", help="ppo run directories, checkpoint files or pretrained:NAME (several: an ensemble)")
    parser.add_argument("target", type=Path, help="the .pt file to write")
    parser.add_argument("--rule", default="mean", choices=ENSEMBLE_RULES,
                        help="how an ensemble's members combine: their mean action, or the member action nearest "
                             "the others")
    args = parser.parse_args(argv)
    try:
        print(export_ensemble([resolve_checkpoint(source) for source in args.sources], args.target, args.rule))
    except SkillforgeError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
