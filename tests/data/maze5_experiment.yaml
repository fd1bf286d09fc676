# The experiment runner's system test (tests/test_experiment_system.py): a 5 x 5 maze and a tiny evaluation
# schedule, so that four runs through the whole node suite take about a minute and a half.
trl_train:
  task: maze5
  workers: 2
  variant: trl
  keyframes: ''
  max_minutes: 4.0
  eval_episodes: 5
/**/sim_node:
  ros__parameters:
    task: maze5
    seed: 1
    max_steps: 40
/**/tendency_node:
  ros__parameters:
    epochs: 3
/**/curriculum_node:
  ros__parameters:
    phase_size: 5
    max_walk_steps: 5
    success_rollouts: 5
    phase_episode_budget: 300
    final_window: 10
/**/policy_node:
  ros__parameters:
    eval_every_steps: 400
    eval_episodes: 3
    a3c:
      network: maze
      learning_rate: 0.001
