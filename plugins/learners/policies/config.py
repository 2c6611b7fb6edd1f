"""The keys every actor-training learner shares (``learner.*`` and ``learner.actor.*``), torch-free.

Every env worker imports the plugins' config classes when the plugins register, and a worker never
needs torch: this module imports nothing heavy.
"""

from __future__ import annotations

from dataclasses import dataclass

from skillforge.errors import ConfigError
from skillforge.fields import setting

START_METHODS = ("forkserver", "spawn", "fork")


@dataclass(kw_only=True)
class SessionConfig:
    """The keys every actor-training learner has (``learner.*``): budget, envs, checkpoints, devices."""

    max_iterations: int = setting(1000, "total iterations of the training (a resumed run counts the saved ones)")
    max_wall_time_s: float | None = setting(None, "stop after the iteration that passes this wall time (null: no limit)")
    rollout_steps: int = setting(1024, "env steps per iteration and process (num_envs x steps per env)")
    num_envs: int = setting(2, "envs per process, each in its own worker process")
    subprocess_envs: bool = setting(True, "step envs in worker processes (false: in this process, for debugging)")
    start_method: str = setting("forkserver", "how env workers start: forkserver | spawn | fork")
    save_every: int = setting(50, "write checkpoints/model_<iter>.pt every N iterations (and at the end)")
    eval_episodes: int = setting(2, "traced deterministic episodes with env 0 at every checkpoint (0: none)")
    torch_threads: int = setting(1, "torch threads of the learner during updates (0: cores / local processes)")
    device: str = setting("auto", "torch device: auto | cpu | cuda (under torchrun: cuda:LOCAL_RANK)")
    resume: str | None = setting(None, "continue from a run directory or checkpoint file of this learner (writes a new "
                                    "run directory)")
    progress: bool = setting(True, "show a progress bar on stderr")


def check_session(config: SessionConfig) -> None:
    """One-line errors for the shared keys, before any run directory exists."""
    if config.num_envs < 1:
        raise ConfigError(f"learner.num_envs={config.num_envs} must be at least 1")
    if config.rollout_steps < 1 or config.rollout_steps % config.num_envs:
        raise ConfigError(f"learner.rollout_steps={config.rollout_steps} must be a positive multiple of "
                          f"learner.num_envs={config.num_envs} (rollout = steps per env x num_envs)")
    if config.max_iterations < 1 or config.save_every < 1:
        raise ConfigError("learner.max_iterations and learner.save_every must be at least 1")
    if config.start_method not in START_METHODS:
        raise ConfigError(f"learner.start_method={config.start_method} is unknown; choose {', '.join(START_METHODS)}")


ENCODERS = ("flatten", "keypoints")


@dataclass(kw_only=True)
class ActorConfig:
    """The actor: an image encoder per image group, an MLP, a Gaussian with a scalar std."""

    image_encoder: str = setting("flatten", "flatten (rsl-rl's CNN, flattened) | keypoints (spatial soft-argmax: where "
                                         "each feature is, models.py)")
    cnn_channels: list[int] = setting([16, 32, 32], "output channels of each conv layer")
    cnn_kernels: list[int] = setting([8, 4, 3], "kernel size of each conv layer")
    cnn_strides: list[int] = setting([4, 2, 1], "stride of each conv layer")
    hidden_dims: list[int] = setting([256, 128], "MLP layers after the encoder")
    obs_normalization: bool = setting(True, "running mean/std normalization of the vector groups")
    init_std: float = setting(0.6, "initial std of the Gaussian policy (PPO explores with it; DAgger fits the mean only)")
    observations: list[str] | None = setting(None, "observation groups the actor sees (null: all but 'privileged'), "
                                                "e.g. [proprio,privileged] for a state-based diagnostic")


def check_actor(actor: ActorConfig) -> None:
    """One-line errors for an actor config rsl-rl would fail on later."""
    if actor.image_encoder not in ENCODERS:
        raise ConfigError(f"learner.actor.image_encoder={actor.image_encoder} is unknown; choose {' or '.join(ENCODERS)}")
    if not actor.cnn_channels or not (len(actor.cnn_channels) == len(actor.cnn_kernels) == len(actor.cnn_strides)):
        raise ConfigError("learner.actor.cnn_channels, cnn_kernels and cnn_strides must be non-empty lists of one length")
    if not actor.init_std > 0:
        raise ConfigError(f"learner.actor.init_std={actor.init_std} must be > 0")
