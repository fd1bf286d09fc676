"""A Ctrl-C or SIGTERM that reaches an executable before its node exists is a clean stop (exit 0, no traceback).

A node executable spends its first seconds importing (rclpy, MuJoCo, torch: 0.5-1 s here, several seconds under
load) before rclpy installs its signal handlers. A stop in that window was a KeyboardInterrupt traceback (exit 1
or -2) or, for SIGTERM, death by the signal (-15): measured on sim_node stopped 0.05 and 0.3 s after its start.
Launchers and tests that stop a run early read that as a crash. Each package's console entry points
(`<pkg>/executables.py`) import their node module through `main_of`, which holds both signals for that import
only and then puts the previous handlers back, so rclpy's own handling of a running node is unchanged.
Measured here: the handlers are in place 70-90 ms after the exec (the console script's own start), sim_node is
ready after 0.6-0.8 s; a stop in those first ~80 ms is still Python's default. No rclpy here: the point is to run
before it is imported.
"""
import importlib
import signal

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM)


def _stop_before_start(signum, frame):
    raise SystemExit(0)  # nothing exists yet that a stop could lose


def main_of(module: str):
    """The `main` of `module`, imported while SIGINT and SIGTERM exit 0 (a stop before the node exists)."""
    previous = {sig: signal.signal(sig, _stop_before_start) for sig in STOP_SIGNALS}
    try:
        return importlib.import_module(module).main
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)
