# Table 2 of the grasping paper (../shared/seeds/001_*.txt): γ 0.993, α 4e-4, ε 0.07, GAE λ 0.95, N 2800,
# 10 epochs, batch 128; its actor and critic share one feature network (its Fig. 2). A fixed learning rate:
# the paper names no schedule. What the paper leaves open keeps the ppo learner's default.
#   skillforge run task=grasp preset=paper learner.max_wall_time_s=7200
select:
  learner: ppo
learner:
  rollout_steps: 2800  # N, per process (rsl-rl splits it into 22 minibatches of 127)
  algorithm:
    gamma: 0.993
    learning_rate: 4.0e-4
    clip_param: 0.07
    lam: 0.95
    num_epochs: 10
    minibatch_size: 128
    schedule: fixed
  critic:
    share_cnn: true
