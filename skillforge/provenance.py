"""Where a run or a policy file came from: the project's version and commit, and the versions it ran on."""

from __future__ import annotations

import platform
import subprocess
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

_PACKAGES = ("skillforge-robotics", "torch", "rsl-rl-lib", "mujoco", "gymnasium", "pin", "mink", "numpy", "rerun-sdk")


def package_version(package: str) -> str:
    """The installed version of ``package``, or unknown."""
    try:
        return version(package)
    except PackageNotFoundError:
        return "unknown"


def source_commit() -> str:
    """The git commit of the checkout skillforge runs from (``+dirty`` with uncommitted changes), or unknown."""
    here = Path(__file__).resolve().parent
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=here, capture_output=True, text=True, timeout=10,
                                check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=here, capture_output=True,
                               text=True, timeout=10, check=True).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return commit + ("+dirty" if dirty else "")


def provenance() -> dict[str, Any]:
    """Plain data for a run directory and a checkpoint: package versions, the commit, Python and the platform."""
    return {"versions": {package: package_version(package) for package in _PACKAGES}, "commit": source_commit(),
            "python": platform.python_version(), "platform": platform.platform()}
