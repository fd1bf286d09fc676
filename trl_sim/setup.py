from glob import glob

from setuptools import find_packages, setup

package_name = 'trl_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # Task models ship inside the Python package, so they are found the same way from a source tree,
    # a colcon install and a symlink install.
    package_data={package_name: ['models/*/*']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='trl-ros maintainers',
    maintainer_email='maintainers@trl-ros.org',
    description=('MuJoCo tasks of the Tendency RL paper (Maze, grasp, conveyance, pick-and-place) with '
                 'reset-to-arbitrary-state, and the sim node that serves them over ROS 2.'),
    license='Apache-2.0',
    # colcon test runs pytest when the 'test' extra names it (tests_require is gone from setuptools).
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'sim_node = trl_sim.executables:sim_node',
        ],
    },
)
