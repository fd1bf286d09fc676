#!/usr/bin/env python3
"""Print exact pins of what pip installed in this interpreter's environment (for requirements.lock).

Unlike `pip freeze`, this skips the .egg-info metadata that the ros-jazzy-* wheels carry inside them
(action_msgs, rclpy, ...): pip did not install those on their own, PyPI does not serve them, and a lock
naming them cannot be installed. A distribution installed by pip has an INSTALLER file.
torch's local version label (+cpu) is dropped: `torch==2.13.0` resolves to the CPU wheel on disk here.
"""
import importlib.metadata as md


def main() -> None:
    pins = {}
    for dist in md.distributions():
        if dist.read_text('INSTALLER') is None:
            continue
        name = dist.metadata['Name']
        if name.lower() in ('pip', 'setuptools', 'wheel'):
            continue
        version = dist.version.split('+')[0] if name.lower() == 'torch' else dist.version
        pins[name.lower()] = f'{name}=={version}'
    print('\n'.join(pins[k] for k in sorted(pins)))


if __name__ == '__main__':
    main()
