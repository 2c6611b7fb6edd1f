# The recipe of the shipped pretrained:grasp (docs/RESULTS.md): DAgger from the grasp task's scripted
# expert on random objects only (imitation of its actions from pixels, images shifted at random),
# then PPO; the keypoint image encoder; one object in the tray, a closer camera, the jaw starting at yaw 0.
#   .venv/bin/skillforge run config=examples/grasp_tools.yaml          (~80 min on 2 CPU cores)
#   .venv/bin/skillforge eval runs/grasp-ppo/<stamp> task.objects=tools trials=100
# Any key can still be overridden on the command line after config=.
select:
  task: grasp
  learner: ppo
task:
  num_objects: 1
  camera_distance: 0.66
  camera_elevation: 62
  start_yaw_range: 0  # the jaw starts at yaw 0, as pybullet's Kuka does: it makes the turn learnable
learner:
  image_encoder: keypoints
  cnn_kernels: [8, 3, 3]
  cnn_strides: [4, 1, 1]
  warm_start_iterations: 240
  warm_start_updates: 150
  warm_start_std: 0.15
  warm_start_shift: 4
  learning_rate: 1.0e-4
  max_iterations: 280
  save_every: 20
  eval_episodes: 10
  max_wall_time_s: 4800
