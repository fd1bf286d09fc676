"""trl_learning: Tendency RL (tendency reward, phase administrator, keyframes) and its A3C learner.

The pure core (numpy/torch, no rclpy) lives in this package's modules; the nodes only translate messages.
"""
__version__ = '0.1.0'
