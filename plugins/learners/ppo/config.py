"""The ppo learner's config: run-level keys, and hyper-parameters that default to a named preset.

A hyper-parameter left at ``None`` takes its value from ``learner.preset``; one set on the command
line (``learner.gamma=0.98``) wins over the preset. ``resolve_hyperparameters`` does the merge.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from skillforge.errors import ConfigError


def _key(default: Any, help_text: str) -> Any:
    """A config field with its one-line help (what ``skillforge show`` prints)."""
    return field(default=default, metadata={"help": help_text})


@dataclass(frozen=True, kw_only=True)
class Hyperparameters:
    """Every PPO number of a run, resolved: what goes into rsl-rl's config and the checkpoint."""

    gamma: float
    lam: float
    learning_rate: float
    schedule: str
    desired_kl: float
    clip_param: float
    rollout_steps: int
    num_epochs: int
    minibatch_size: int
    entropy_coef: float
    value_loss_coef: float
    max_grad_norm: float
    init_std: float
    share_cnn: bool
    image_encoder: str
    cnn_channels: tuple[int, ...]
    cnn_kernels: tuple[int, ...]
    cnn_strides: tuple[int, ...]
    hidden_dims: tuple[int, ...]
    obs_normalization: bool


# Chosen for 48x48 images, sparse reward and episodes of <= 20 steps on a 2-core CPU: a half-width
# Nature CNN (136 µs a sample for forward+backward of actor and critic), short rollouts so an
# iteration takes seconds, exploration from a wide initial std, and a fixed learning rate: with
# sparse reward, rsl-rl's KL-adaptive schedule sat at its 1e-5 floor between successes and needed
# ~2.5x the env steps (reach, 6 cm, 20 steps: 90% success after ~15k steps fixed, ~37k adaptive).
DEFAULT = Hyperparameters(
    gamma=0.99, lam=0.95, learning_rate=3e-4, schedule="fixed", desired_kl=0.01, clip_param=0.2,
    rollout_steps=1024, num_epochs=5, minibatch_size=256, entropy_coef=0.005, value_loss_coef=1.0,
    max_grad_norm=1.0, init_std=0.6, share_cnn=False, image_encoder="flatten", cnn_channels=(16, 32, 32), cnn_kernels=(8, 4, 3),
    cnn_strides=(4, 2, 1), hidden_dims=(256, 128), obs_normalization=True,
)

# Table 2 of the grasping paper (seed 001): γ 0.993, α 4e-4, ε 0.07, GAE λ 0.95, N 2800, 10 epochs,
# batch 128; its actor and critic share one feature network (its Fig. 2). A fixed learning rate:
# the paper names no schedule. What the paper leaves open keeps the default preset's value.
PAPER = dataclasses.replace(
    DEFAULT, gamma=0.993, learning_rate=4e-4, clip_param=0.07, lam=0.95, rollout_steps=2800, num_epochs=10,
    minibatch_size=128, schedule="fixed", share_cnn=True,
)

PRESETS: dict[str, Hyperparameters] = {"default": DEFAULT, "paper": PAPER}


def _preset_key(name: str, help_text: str) -> Any:
    """A hyper-parameter field: null by default, help naming each preset's value."""
    values = {preset: getattr(hp, name) for preset, hp in PRESETS.items()}
    shown = {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
    note = (f"{shown['default']} in every preset" if len(set(map(str, shown.values()))) == 1
            else ", ".join(f"{k} {v}" for k, v in shown.items()))
    return _key(None, f"{help_text} (null: the preset's; {note})")


@dataclass(kw_only=True)
class PPOConfig:
    preset: str = _key("default", "hyper-parameter preset: default | paper (Table 2 of the grasping paper)")
    max_iterations: int = _key(1000, "total PPO iterations of the training (a resumed run counts the saved ones)")
    max_wall_time_s: float | None = _key(None, "stop after the iteration that passes this wall time (null: no limit)")
    num_envs: int = _key(2, "envs per process, each in its own worker process")
    subprocess_envs: bool = _key(True, "step envs in worker processes (false: in this process, for debugging)")
    start_method: str = _key("forkserver", "how env workers start: forkserver | spawn | fork")
    save_every: int = _key(50, "write checkpoints/model_<iter>.pt every N iterations (and at the end)")
    eval_episodes: int = _key(2, "traced deterministic episodes with env 0 at every checkpoint (0: none)")
    torch_threads: int = _key(1, "torch threads of the learner during updates (0: cores / local processes)")
    asymmetric_critic: bool = _key(True, "the critic also sees the 'privileged' observation group when there is one")
    actor_obs: list[str] | None = _key(None, "observation groups the actor sees (null: all but 'privileged'); "
                                             "e.g. [proprio,privileged] for a state-based diagnostic")
    warm_start_iterations: int = _key(0, "first iterations imitate the task's expert_action() by DAgger, then PPO "
                                         "(0: PPO from the start); they count toward max_iterations")
    warm_start_beta: float = _key(0.5, "share of the expert's own actions executed in the first warm-start iteration "
                                       "(falls linearly to 0 at the last)")
    warm_start_updates: int = _key(100, "minibatches of imitation per warm-start iteration, drawn from all data so far")
    warm_start_shift: int = _key(0, "pixels each imitation minibatch's images are shifted by at random "
                                    "(edge-padded; against memorizing objects, docs/RESULTS.md)")
    warm_start_shift_groups: list[str] | None = _key(None, "the image groups warm_start_shift moves (null: every "
                                                          "one), e.g. [image] to keep a wrist view unshifted")
    warm_start_lr: float = _key(1e-3, "Adam learning rate of the imitation")
    warm_start_lr_final: float | None = _key(None, "the imitation's learning rate at the last warm-start iteration, "
                                                   "reached by a cosine from warm_start_lr (null: fixed)")
    warm_start_last_weight: float = _key(1.0, "weight in the imitation loss of each episode's last action (the one "
                                              "that commits, e.g. where the grasp closes) against 1 for the others")
    warm_start_last_steps: int = _key(1, "how many of each episode's last actions get warm_start_last_weight "
                                         "(2: also the move before it)")
    warm_start_std: float | None = _key(None, "policy std set when PPO takes over from the warm start "
                                             "(null: keep the preset's init_std)")
    device: str = _key("auto", "torch device: auto | cpu | cuda (under torchrun: cuda:LOCAL_RANK)")
    resume: str | None = _key(None, "continue from a run directory or checkpoint file (writes a new run directory)")
    progress: bool = _key(True, "show a progress bar on stderr")
    # hyper-parameters: None means "the preset's value"
    gamma: float | None = _preset_key("gamma", "discount factor γ")
    lam: float | None = _preset_key("lam", "GAE λ")
    learning_rate: float | None = _preset_key("learning_rate", "Adam learning rate")
    schedule: str | None = _preset_key("schedule", "learning-rate schedule: adaptive (KL-driven) | fixed")
    desired_kl: float | None = _preset_key("desired_kl", "KL target of the adaptive schedule")
    clip_param: float | None = _preset_key("clip_param", "PPO clip ε")
    rollout_steps: int | None = _preset_key("rollout_steps", "env steps per iteration and process")
    num_epochs: int | None = _preset_key("num_epochs", "passes over each rollout")
    minibatch_size: int | None = _preset_key("minibatch_size", "samples per gradient step, rounded to split evenly")
    entropy_coef: float | None = _preset_key("entropy_coef", "entropy bonus weight")
    value_loss_coef: float | None = _preset_key("value_loss_coef", "value loss weight")
    max_grad_norm: float | None = _preset_key("max_grad_norm", "gradient norm clip")
    init_std: float | None = _preset_key("init_std", "initial std of the Gaussian policy")
    share_cnn: bool | None = _preset_key("share_cnn", "actor and critic share one CNN encoder")
    image_encoder: str | None = _preset_key("image_encoder", "flatten (rsl-rl's CNN) | keypoints (spatial soft-argmax, "
                                                             "models.py)")
    cnn_channels: list[int] | None = _preset_key("cnn_channels", "output channels of each conv layer")
    cnn_kernels: list[int] | None = _preset_key("cnn_kernels", "kernel size of each conv layer")
    cnn_strides: list[int] | None = _preset_key("cnn_strides", "stride of each conv layer")
    hidden_dims: list[int] | None = _preset_key("hidden_dims", "MLP layers after the encoder")
    obs_normalization: bool | None = _preset_key("obs_normalization", "running mean/std normalization of vector groups")


def resolve_hyperparameters(config: PPOConfig) -> Hyperparameters:
    """The preset named by ``config.preset`` with every non-null hyper-parameter of ``config`` on top."""
    if config.preset not in PRESETS:
        raise ConfigError(f"learner.preset={config.preset} is unknown; choose one of {', '.join(PRESETS)}")
    chosen = {f.name: getattr(config, f.name) for f in dataclasses.fields(Hyperparameters)
              if getattr(config, f.name) is not None}
    chosen = {k: tuple(v) if isinstance(v, list) else v for k, v in chosen.items()}
    hp = dataclasses.replace(PRESETS[config.preset], **chosen)
    _check(hp, config)
    return hp


def _check(hp: Hyperparameters, config: PPOConfig) -> None:
    if config.num_envs < 1:
        raise ConfigError(f"learner.num_envs={config.num_envs} must be at least 1")
    if hp.rollout_steps % config.num_envs:
        raise ConfigError(f"learner.rollout_steps={hp.rollout_steps} is not a multiple of learner.num_envs="
                          f"{config.num_envs}; change one of them (rollout = num_steps_per_env × num_envs)")
    if hp.image_encoder not in ("flatten", "keypoints"):
        raise ConfigError(f"learner.image_encoder={hp.image_encoder} is unknown; choose flatten or keypoints")
    if hp.schedule not in ("adaptive", "fixed"):
        raise ConfigError(f"learner.schedule={hp.schedule} is unknown; choose adaptive or fixed")
    if not (len(hp.cnn_channels) == len(hp.cnn_kernels) == len(hp.cnn_strides)) or not hp.cnn_channels:
        raise ConfigError("learner.cnn_channels, cnn_kernels and cnn_strides must be non-empty lists of one length")
    if not 0 <= config.warm_start_iterations <= config.max_iterations:
        raise ConfigError(f"learner.warm_start_iterations={config.warm_start_iterations} must be in "
                          f"0..learner.max_iterations ({config.max_iterations})")
    if config.max_iterations < 1 or config.save_every < 1:
        raise ConfigError("learner.max_iterations and learner.save_every must be at least 1")
    if config.start_method not in ("forkserver", "spawn", "fork"):
        raise ConfigError(f"learner.start_method={config.start_method} is unknown; choose forkserver, spawn or fork")


def num_mini_batches(hp: Hyperparameters) -> int:
    """rsl-rl splits a rollout into equal parts: the count closest to ``minibatch_size`` samples each."""
    return max(1, round(hp.rollout_steps / hp.minibatch_size))


def as_dict(hp: Hyperparameters) -> dict[str, Any]:
    return {k: list(v) if isinstance(v, tuple) else v for k, v in dataclasses.asdict(hp).items()}
