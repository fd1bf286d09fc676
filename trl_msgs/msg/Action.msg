# One action for a lock-step step. Tasks in trl-ros have discrete action sets (paper App. C), so
# `discrete` is the normal field; `continuous` is there for drivers and future tasks that take
# real-valued commands. A driver rejects (Step.Response.success = false) an action whose kind
# does not match its action spec or that is out of range.

# Index into the task's discrete action set, 0-based (e.g. Maze: 0=N, 1=S, 2=E, 3=W).
# -1 means "no discrete action" (use `continuous`).
int32 discrete -1

# Real-valued command, one value per action dimension in the task's action spec order, SI units
# (m, rad, m/s, rad/s) as that spec states. Empty for discrete tasks.
float64[] continuous
