"""Running the CLI under torchrun with two CPU processes, and reading the ranks' parameter digests (shared by ppo tests)."""

from __future__ import annotations

import os
import re
import shutil
import socket
import subprocess
import sys
from pathlib import Path


def torchrun() -> str | None:
    local = Path(sys.executable).with_name("torchrun")
    return str(local) if local.is_file() else shutil.which("torchrun")


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def run_two_ranks(cli_args: list[str], cwd: Path) -> tuple[subprocess.CompletedProcess, dict[str, str]]:
    """``skillforge <cli_args>`` on 2 processes; the result and each rank's parameter digest."""
    args = [torchrun(), "--nproc_per_node=2", f"--master_port={free_port()}", "-m", "skillforge.cli", *cli_args]
    proc = subprocess.run(args, check=False, capture_output=True, text=True, timeout=120, cwd=cwd,
                          env={**os.environ, "OMP_NUM_THREADS": "1"})
    return proc, dict(re.findall(r"\[rank (\d)/2\] parameter digest ([0-9a-f]+)", proc.stderr))
