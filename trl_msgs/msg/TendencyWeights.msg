# The tendency classifier's weights (paper Sec. 4.1), published by the tendency node on ~/weights (transient
# local: a late subscriber gets the latest) at start when it loaded a trained model, after every update and after
# a rollback. Policy workers compute their tendency hints from them (trl_learning.tendency_hints), so a rollout
# needs no ~/evaluate call; the hints equal ~/evaluate's for the same weights and observations.

# header.stamp: when the weights were published.
std_msgs/Header header

# The last curriculum phase the classifier was updated on (0: never).
uint32 trained_phase

# Updates made so far.
uint32 updates

# false: untrained, every hint is 0 (Alg. 1: phase 1 has no tendency).
bool trained

# torch.save of the network's state_dict with the layout of its inputs (obs_shape, image encoding, observation
# encoding, hint mapping); read it with trl_learning.tendency_hints.read_payload (torch.load, weights only).
uint8[] model
