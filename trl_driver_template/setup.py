from setuptools import find_packages, setup

package_name = 'trl_driver_template'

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
    description=('A complete, documented example robot driver for trl-ros (a base on a grid), written from the '
                 'driver contract alone.'),
    license='Apache-2.0',
    extras_require={'test': ['pytest']},
    entry_points={
        'console_scripts': [
            'grid_driver = trl_driver_template.executables:grid_driver',
        ],
    },
)
