# What a driver's task is: published once, latched (transient local, depth 1), on <driver>/task_spec by
# sim_node and by any robot driver. The learner's nodes (policy, tendency, curriculum) read their action count,
# observation shape and encodings here instead of repeating them in their configs, and refuse to start when a
# parameter set by hand differs (naming the field).

# Task name, e.g. maze7, grasp (a robot driver: its own).
string name

# Size of the discrete action set: Action.discrete is in [0, num_actions).
uint32 num_actions

# One name per action, in order (may be empty).
string[] action_names

# Shape of one observation image: [height, width] (mono8, 32FC1) or [height, width, 3] (rgb8).
uint32[] observation_shape

# sensor_msgs/Image encoding of the observations on the wire: mono8, rgb8 or 32FC1.
string image_encoding

# How the learner encodes one frame: maze_codes (mono8 Maze cell codes 0..4, one-hot), mono8, rgb8, depth.
string observation_encoding

# An episode is truncated after this many steps.
uint32 max_steps

# Names of the state extras (TaskState.extra_names) that count time within an episode, e.g. steps: the curriculum
# sets them to 0 in every start state it makes and leaves them out of the kernel's state vectors (may be empty).
string[] episode_counters
