# What the agent perceives after a reset or a step.

# header.stamp: capture time (sim time for a simulator); header.frame_id: the camera's optical frame.
std_msgs/Header header

# The task's camera or egocentric grid: rgb8 (colour), 32FC1 (depth in metres) or mono8 (Maze cell
# codes: 0 free, 1 wall, 2 exit, 3 agent, 4 outside the maze). Empty (width = height = 0) when the task has
# no image.
sensor_msgs/Image image

# Low-dimensional observation vector in the order of the task's observation spec (may be empty).
float32[] vector
