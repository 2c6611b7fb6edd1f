"""Data-parallel training under torchrun: ranks, devices, and the few collectives the sessions need.

rsl-rl's runner brings its own NCCL path for GPUs; on CPU the process group is gloo (rsl-rl 5.5 hard-codes
NCCL, see ppo/runner.py). Every function here is a no-op in a single process.
"""

from __future__ import annotations

import os
from typing import Any

import torch
import torch.distributed as dist


def process_ranks() -> tuple[int, int, int]:
    """(rank, local rank, world size) from torchrun's environment; (0, 0, 1) outside it."""
    return int(os.getenv("RANK", "0")), int(os.getenv("LOCAL_RANK", "0")), int(os.getenv("WORLD_SIZE", "1"))


def resolve_device(device: str, local_rank: int) -> str:
    """``auto`` is the local GPU when there is one; under torchrun a GPU must be ``cuda:LOCAL_RANK``."""
    if device == "auto":
        device = "cuda" if torch.cuda.is_available() else "cpu"
    return f"cuda:{local_rank}" if device == "cuda" else device



def start_process_group(device: str) -> bool:
    """Join torchrun's process group (gloo on CPU, NCCL on GPUs) if there is one to join and it is not yet
    joined; True when this call started it (and so must end it)."""
    _, _, world = process_ranks()
    if world <= 1 or dist.is_initialized():
        return False
    dist.init_process_group(backend="nccl" if str(device).startswith("cuda") else "gloo")
    return True


def is_distributed() -> bool:
    return dist.is_available() and dist.is_initialized() and dist.get_world_size() > 1


def broadcast_flag(value: bool, device: str) -> bool:
    """Rank 0's ``value`` on every rank, so all ranks stop after the same iteration."""
    if not is_distributed():
        return value
    flag = torch.tensor([1 if value else 0], dtype=torch.int64, device=device)
    dist.broadcast(flag, src=0)
    return bool(flag.item())


def all_reduce_sum(values: Any, device: str) -> Any:
    """``values`` (a float array) summed over ranks."""
    if not is_distributed():
        return values
    tensor = torch.as_tensor(values, dtype=torch.float64, device=device)
    dist.all_reduce(tensor, op=dist.ReduceOp.SUM)
    return tensor.cpu().numpy()


def broadcast_module(module: torch.nn.Module) -> None:
    """Rank 0's parameters and buffers on every rank (every rank then starts from the same model)."""
    if not is_distributed():
        return
    for tensor in [*module.parameters(), *module.buffers()]:
        dist.broadcast(tensor.data, src=0)
