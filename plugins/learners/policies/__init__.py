"""What the ``ppo`` and ``dagger`` learners share: a learned policy and the envs it is trained on.

Rooms: ``observations`` (Dict spaces as rsl-rl groups), ``networks`` (the actor's config and its
rsl-rl model config), ``models`` (the keypoint image encoder), ``workers`` and ``vec_env`` (env
processes as rsl-rl's ``VecEnv``), ``session`` (one training session's bookkeeping: metrics, progress,
checkpoints, evaluation, budget, the end), ``distributed`` (torchrun ranks), ``checkpoint`` (the file
format, atomic writes, safe reads, export), ``provenance``, ``policy`` (inference, ensembles),
``loader`` (the ``skillforge_load_policy`` hook, ``pretrained:NAME``), ``export`` (the command),
``curves``. See README.md.
"""
