# The complete low-dimensional state needed to put the task back exactly where it was
# (Assumption 1 of the Tendency RL paper: "we can arbitrarily reset the agent into any start state").
# A simulator restores it bit for bit; a real robot driver moves its joints there and places objects
# as well as it can, and refuses (SetState.Response.success = false, with a reason) what it cannot place.

# header.stamp: when the state was read (sim time for a simulator); header.frame_id: the fixed
# frame that `object_poses` are expressed in (e.g. "world").
std_msgs/Header header

# Robot joints: name, position (rad or m), velocity (rad/s or m/s). `effort` is ignored on set_state.
# Names must be joint names the driver knows; an unknown name is an error, not a silent ignore.
sensor_msgs/JointState joints

# Free objects (cubes, balls, plates): one name per pose, poses in header.frame_id, metres and unit
# quaternions. Same length as `object_poses`.
string[] object_names
geometry_msgs/Pose[] object_poses

# Velocities of the same objects in header.frame_id: linear m/s, angular rad/s. Empty (object at rest, or a
# driver that cannot measure it) or the same length as `object_poses`.
geometry_msgs/Twist[] object_twists

# Task-specific values that are neither joints nor poses (Maze agent cell [row, col], the index of the
# green basket, the magnet on/off, the current step count ...). Same length as `extra_values`.
# Integers are carried exactly in float64 up to 2^53.
string[] extra_names
float64[] extra_values

# An emulator's or simulator's own save state (Mario's NES snapshot), opaque to everyone but the driver that
# made it: only that driver reads it, and it refuses one that is not its own (its header: format, ROM and
# emulator version, size and checksum). Empty for drivers whose state the fields above describe whole. The
# learner stores and sends it back as it is; the curriculum's kernel reads the named values only.
uint8[] snapshot
