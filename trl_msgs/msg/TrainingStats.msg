# Training statistics of the policy node, published once a second (and after the last episode).

# header.stamp: wall time of the policy node when the window closed.
std_msgs/Header header

# Environment steps taken by all workers since training began (a resumed run continues its count).
uint64 env_steps

# Episodes finished by all workers since training began.
uint64 episodes

# Environment steps per second over the last window (all workers together).
float64 steps_per_second

# Fraction of the last `window_episodes` episodes that reached the goal (r_f = 1), and that window's size.
float64 success_rate
uint32 window_episodes

# Mean task return (sum of r_f) and mean tendency return (sum of lambda T) of the episodes in the window.
float64 mean_task_return
float64 mean_tendency_return

# Fraction of the window's steps that received a tendency hint from the tendency node (revisited states,
# and runs without the tendency reward, get none).
float64 hint_rate

# Curriculum phase of the last finished episode's start state (0: the task start, no curriculum).
uint32 phase_index
