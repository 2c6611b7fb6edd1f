"""The ``ppo`` learner: rsl-rl's PPO on vectorized skillforge envs.

Rooms: ``config`` (rsl-rl's sections as dataclasses), ``learner`` (the rsl-rl config), ``init`` (starting the
actor from a trained policy), ``runner`` (rsl-rl's runner with gloo and a per-iteration callback),
``training`` (one session), ``plugin``. What it shares with dagger is in ``learners/policies``. See README.md.
"""
