"""The ``ppo`` learner: rsl-rl's PPO on vectorized skillforge envs, with checkpoints and a policy loader.

Rooms: ``config`` (the dataclass and presets), ``observations`` (Dict spaces as rsl-rl groups),
``workers`` (env processes), ``vec_env`` (them as an rsl-rl ``VecEnv``), ``runner`` (the rsl-rl runner
with gloo), ``training`` (one session), ``checkpoint`` (atomic save, safe load), ``policy``
(inference), ``curves``, ``learner``, ``plugin``. See README.md.
"""
