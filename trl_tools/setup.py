from glob import glob

from setuptools import find_packages, setup

package_name = 'trl_tools'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        # *.xml: the Fast DDS profiles (fastdds_loopback.xml, the loopback-only default; docs/network.md).
        ('share/' + package_name + '/config', glob('config/*.yaml') + glob('config/*.xml')),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='trl-ros maintainers',
    maintainer_email='maintainers@trl-ros.org',
    description='The trl command line (health report, training launcher) and rosbag recording for trl-ros.',
    license='Apache-2.0',
    # colcon test runs pytest when the 'test' extra names it (tests_require is gone from setuptools).
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'trl = trl_tools.cli:main',
            'recorder = trl_tools.executables:recorder',
        ],
    },
)
