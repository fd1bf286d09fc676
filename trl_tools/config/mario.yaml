# trl train mario: Super Mario Bros. 1-1 (paper Sec. 5.2, App. C.2) through a 16 x 13 tile view, 5 actions,
# r_f = 1 at the flagpole, with its 4 shipped keyframes (trl_sim/models/mario/states_1-1.yaml) and App. D.2's
# network. The paper trained ~40,000 steps on 8 threads with a GPU for ~21 hours; this machine runs the game at
# ~100 env steps/s per core, so a run here shows how far a budget gets rather than finishing the level.
trl_train:
  task: mario
  workers: 2
  variant: trl
  keyframes: shipped
  record_topics: [/trl/curriculum_node/phase_status, /trl/policy_node/stats, /trl/worker0/sim_node/image_raw]
  max_minutes: 600.0
  eval_episodes: 20
/**/sim_node:
  ros__parameters:
    task: mario
    max_steps: 1000          # 4,000 frames: about twice what walking through 1-1 takes (trl_sim.mario)
/**/tendency_node:
  ros__parameters:
    epochs: 20
/**/curriculum_node:
  ros__parameters:
    phase_size: 20           # K
    max_walk_steps: 20       # x_max of Eq. 4: 20 steps are 80 frames, a few tiles of walking
    success_rollouts: 10     # m
/**/policy_node:
  ros__parameters:
    eval_every_steps: 20000  # the task-start curve (task_start_eval.csv)
    eval_episodes: 10
    progress_extra: x        # the completion degree (paper Table 2) on the task-start curve: Mario's x in tiles,
    progress_from: 2.5       # 1-1's start (40 px)
    progress_to: 197.5625    # to its flagpole (3,161 px: trl_sim.mario.progress_span('1-1'), a test checks)
    a3c:
      network: mario         # App. D.2: 48@4x4, 48@3x3, 96@2x2, LSTM 960, FC 240
      learning_rate: 0.0001
