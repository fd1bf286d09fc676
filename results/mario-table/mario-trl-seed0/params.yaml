# written by trl train; run-folder paths are relative to this folder (see trl_tools.launch_plan)
/**/sim_node:
  ros__parameters:
    task: mario
    max_steps: 1000
/**/tendency_node:
  ros__parameters:
    epochs: 20
    seed: 0
    run_dir: .
/**/curriculum_node:
  ros__parameters:
    phase_size: 20
    max_walk_steps: 20
    success_rollouts: 10
    seed: 0
    run_dir: .
    variant: trl
    goal_file: goal.yaml
    keyframes_file: keyframes.yaml
/**/policy_node:
  ros__parameters:
    eval_every_steps: 20000
    eval_episodes: 10
    progress_extra: x
    progress_from: 2.5
    progress_to: 197.5625
    a3c:
      network: mario
      learning_rate: 0.0001
      seed: 0
      workers: 2
    run_dir: .
    variant: trl
    max_env_steps: 60000
# end of params.yaml
