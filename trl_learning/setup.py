from glob import glob

from setuptools import find_packages, setup

package_name = 'trl_learning'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/config', glob('config/*.yaml')),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='trl-ros maintainers',
    maintainer_email='maintainers@trl-ros.org',
    description=('Tendency RL: tendency reward, phase administrator, keyframes and the A3C learner, '
                 'with the policy, tendency and curriculum nodes.'),
    license='Apache-2.0',
    # colcon test runs pytest when the 'test' extra names it (tests_require is gone from setuptools).
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'tendency_node = trl_learning.executables:tendency_node',
            'policy_node = trl_learning.executables:policy_node',
            'curriculum_node = trl_learning.executables:curriculum_node',
        ],
    },
)
