# trl train maze7: the embedded default task. A 7 x 7 maze (layout seed 3, whose exit is reachable but rarely
# found by chance from the start), small enough that the whole node suite reaches 80 % success from the task
# start on a 2-core machine well within 15 minutes. ROS 2 parameter file: one section per node (wildcard
# namespaces), plus `trl_train` for the launcher itself (not passed to the nodes).
trl_train:
  task: maze7
  workers: 2                 # A3C workers, each with its own sim node
  variant: trl               # trl | rcg | plain | plain_a3c (no curriculum)
  keyframes: ''              # '' none, 'shipped' the task's keyframe file, or a path (trl_common.state_files)
  record_topics: [/trl/curriculum_node/phase_status, /trl/policy_node/stats, /trl/worker0/sim_node/image_raw]
  max_minutes: 15.0          # stop with an error when the curriculum is not done by then
  eval_episodes: 50          # trl eval / the final evaluation from the task start
/**/sim_node:
  ros__parameters:
    task: maze7
    seed: 3                  # layout seed of the generated maze
    max_steps: 100
/**/tendency_node:
  ros__parameters:
    epochs: 20
/**/curriculum_node:
  ros__parameters:
    phase_size: 10           # K
    max_walk_steps: 10       # x_max of Eq. 4
    success_rollouts: 10     # m
    phase_episode_budget: 3000
    final_window: 50          # the last 50 task-start episodes must succeed >= 80 %
/**/policy_node:
  ros__parameters:
    eval_every_steps: 2000     # the task-start curve (task_start_eval.csv)  # at most 20 x 100 steps each
    eval_episodes: 20
    checkpoint_every_steps: 20000
    a3c:
      network: maze
      learning_rate: 0.001
      t_max: 20
