# written by trl train; run-folder paths are relative to this folder (see trl_tools.launch_plan)
trl_train:
  task: maze40
  workers: 2
  variant: trl
  demonstrations: []
  max_env_steps: 3000000
  until: task_start
  drivers: sim
  goal: ''
  keyframes: ''
  preset: ''
  max_minutes: 600.0
  eval_episodes: 50
  no_final_eval: false
  record: false
  record_topics:
  - /trl/curriculum_node/phase_status
  - /trl/policy_node/stats
  record_storage: sqlite3
  bag: ''
# end of launcher.yaml
