"""The keys every actor-training learner shares (``learner.*`` and ``learner.actor.*``), torch-free.

Every env worker imports the plugins' config classes when the plugins register, and a worker never
needs torch: this module imports nothing heavy.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from skillforge.errors import ConfigError
from skillforge.fields import check_ranges, setting

START_METHODS = ("forkserver", "spawn", "fork")


@dataclass(kw_only=True)
class SessionConfig:
    """The keys every actor-training learner has (``learner.*``): budget, envs, checkpoints, devices."""

    max_iterations: int = setting(1000, "total iterations of the training (a resumed run counts the saved ones)",
                                  at_least=1)
    max_wall_time_s: float | None = setting(None, "stop after the iteration that passes this wall time (null: no "
                                                  "limit)", above=0)
    rollout_steps: int = setting(1024, "env steps per iteration and process (num_envs x steps per env)", at_least=1)
    num_envs: int = setting(2, "envs per process, each in its own worker process", at_least=1)
    subprocess_envs: bool = setting(True, "step envs in worker processes (false: in this process, for debugging)")
    start_method: str = setting("forkserver", "how env workers start: forkserver | spawn | fork", choices=START_METHODS)
    batch_rewards: bool = setting(False, "score a reward learned from video here, every env's frame of a step in one "
                                         "batch, instead of in each env worker: the same rewards; with 8 workers on "
                                         "2 cores 1.2x the collection, with 4 none (docs/lab/tile-rl.md)")
    late_rewards: bool = setting(False, "with batch_rewards: score a step's frames while the workers simulate the "
                                        "next one; PPO gets the same rewards a step late, before its returns")
    save_every: int = setting(50, "write checkpoints/model_<iter>.pt every N iterations (and at the end)", at_least=1)
    eval_episodes: int = setting(2, "traced deterministic episodes with env 0 at every checkpoint (0: none)",
                                 at_least=0)
    torch_threads: int = setting(1, "torch threads of the learner during updates (0: cores / local processes)",
                                 at_least=0)
    device: str = setting("auto", "torch device: auto | cpu | cuda (under torchrun: cuda:LOCAL_RANK)")
    resume: str | None = setting(None, "continue from a run directory or checkpoint file of this learner (writes a new "
                                    "run directory)")
    progress: bool = setting(True, "show a progress bar on stderr")


def check_session(config: SessionConfig) -> None:
    """One-line errors for what the fields' ranges (checked when the config is composed) cannot say, before any
    run directory exists; the ranges again for a config built in code rather than composed."""
    problems = check_ranges(config, "learner")
    if problems:
        raise ConfigError("; ".join(problems))
    if config.rollout_steps % config.num_envs:
        raise ConfigError(f"learner.rollout_steps={config.rollout_steps} must be a positive multiple of "
                          f"learner.num_envs={config.num_envs} (rollout = steps per env x num_envs)")
    if config.late_rewards and not config.batch_rewards:
        raise ConfigError("learner.late_rewards=true scores the learner's reward batches while the workers step: "
                          "set learner.batch_rewards=true too")
    check_device(config.device)


def check_device(device: str, key: str = "learner.device") -> None:
    """A one-line error for a device torch does not know or this machine does not have."""
    if device == "auto":
        return
    if not re.fullmatch(r"cpu|cuda(:\d+)?|mps", device):
        raise ConfigError(f"{key}={device} is unknown; choose auto, cpu, cuda or cuda:N")
    if device == "cpu":
        return
    import torch

    if device.startswith("cuda") and not torch.cuda.is_available():
        raise ConfigError(f"{key}={device}, but this machine has no CUDA GPU (or torch was built without CUDA); "
                          "use auto or cpu")
    if device.startswith("cuda:") and int(device.split(":")[1]) >= torch.cuda.device_count():
        raise ConfigError(f"{key}={device}, but this machine has {torch.cuda.device_count()} CUDA GPU(s)")
    if device == "mps" and not torch.backends.mps.is_available():
        raise ConfigError(f"{key}=mps, but this machine has no MPS device; use auto or cpu")


ENCODERS = ("flatten", "keypoints")


@dataclass(kw_only=True)
class ActorConfig:
    """The actor: an image encoder per image group, an MLP, a Gaussian with a scalar std."""

    image_encoder: str = setting("flatten", "flatten (rsl-rl's CNN, flattened) | keypoints (spatial soft-argmax: where "
                                         "each feature is, models.py)", choices=ENCODERS)
    cnn_channels: list[int] = setting([16, 32, 32], "output channels of each conv layer", at_least=1)
    cnn_kernels: list[int] = setting([8, 4, 3], "kernel size of each conv layer", at_least=1)
    cnn_strides: list[int] = setting([4, 2, 1], "stride of each conv layer", at_least=1)
    hidden_dims: list[int] = setting([256, 128], "MLP layers after the encoder", at_least=1)
    obs_normalization: bool = setting(True, "running mean/std normalization of the vector groups")
    init_std: float = setting(0.6, "initial std of the Gaussian policy (PPO explores with it; DAgger fits the mean "
                                   "only)", above=0)
    observations: list[str] | None = setting(None, "observation groups the actor sees (null: all but 'privileged'), "
                                                "e.g. [proprio,privileged] for a state-based diagnostic")


def check_actor(actor: ActorConfig) -> None:
    """One-line errors for an actor config rsl-rl would fail on later."""
    if not actor.cnn_channels or not (len(actor.cnn_channels) == len(actor.cnn_kernels) == len(actor.cnn_strides)):
        raise ConfigError("learner.actor.cnn_channels, cnn_kernels and cnn_strides must be non-empty lists of one length")
