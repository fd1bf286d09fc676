# written by trl train; run-folder paths are relative to this folder (see trl_tools.launch_plan)
trl_train:
  task: maze11
  workers: 2
  variant: data_efficient
  keyframes: ''
  record_topics:
  - /trl/curriculum_node/phase_status
  - /trl/policy_node/stats
  max_minutes: 18.0
  eval_episodes: 50
  demonstrations:
  - /work/exp/results/demonstrations/demonstration-maze11-detour.yaml
  until: task_start
  max_env_steps: 250000
  record: false
# end of launcher.yaml
