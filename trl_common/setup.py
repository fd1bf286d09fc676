from setuptools import find_packages, setup

package_name = 'trl_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='trl-ros maintainers',
    maintainer_email='maintainers@trl-ros.org',
    description='What every trl-ros process shares: the driver contract types and state files, and the ROS layer '
                'the nodes share (node lifecycle, message conversion, reply cache).',
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
)
