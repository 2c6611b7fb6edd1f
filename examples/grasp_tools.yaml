# One member of the shipped pretrained:grasp (docs/RESULTS.md): 40 iterations of DAgger from the grasp task's
# scripted expert on random objects only (imitation of its actions from pixels, tray images shifted at random);
# the keypoint image encoder; one object in the tray, a closer camera, the jaw starting at yaw 0, and a
# second 48x48 view from the hand (task.camera_wrist: it turns with the jaw; the paper has the tray view only).
#   .venv/bin/skillforge run config=examples/grasp_tools.yaml seed=0   (~25 min alone on 2 CPU cores)
#   .venv/bin/skillforge eval runs/grasp-ppo/<stamp> task.objects=tools trials=100
# pretrained:grasp is twelve members: seeds 0-5 of this file and seeds 0-5 with learner.warm_start_last_weight=10
#   bash examples/train_grasp_ensemble.sh w5.pt                                      (~80 min)
#   SKILLFORGE_OVERRIDES="learner.warm_start_last_weight=10" bash examples/train_grasp_ensemble.sh w10.pt
#   .venv/bin/python -m skillforge.plugins.learners.ppo.export w10.pt w5.pt grasp.pt
# (run 11, shipped before the ensembles, was this file without camera_wrist, warm_start_shift_groups and
# warm_start_last_weight, with warm_start_iterations=240 max_iterations=280 max_wall_time_s=4800: 240 iterations
# of DAgger, then 40 of PPO).
# Any key can still be overridden on the command line after config=.
select:
  task: grasp
  learner: ppo
task:
  num_objects: 1
  camera_distance: 0.66
  camera_elevation: 62
  start_yaw_range: 0  # the jaw starts at yaw 0, as pybullet's Kuka does: it makes the turn learnable
  camera_wrist: true  # the hand's view: an object's angle in it is the turn still needed
learner:
  image_encoder: keypoints
  cnn_kernels: [8, 3, 3]
  cnn_strides: [4, 1, 1]
  warm_start_iterations: 40
  warm_start_updates: 150
  warm_start_std: 0.15
  warm_start_shift: 4
  warm_start_shift_groups: [image]  # the tray view only: in the wrist view an offset is the move still needed
  warm_start_last_weight: 5  # each episode's last action, the one that sets where the jaw closes, weighs 5x
  learning_rate: 1.0e-4
  max_iterations: 40
  save_every: 20
  eval_episodes: 10
  max_wall_time_s: 3600
