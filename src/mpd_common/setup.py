"""Setup script of the ament_python package mpd_common."""

from setuptools import find_packages, setup

package_name = 'mpd_common'

data_files = [
    ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
    ('share/' + package_name, ['package.xml']),
    # the repository's well description, the nodes' default well_file (mpd_common.well)
    ('share/' + package_name + '/config', ['../../config/well.yaml']),
]

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*']),
    data_files=data_files,
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='MPD simulation team',
    maintainer_email='mpd@example.com',
    description=(
        'Shared numerics of the MPD rig simulation (projection operator, filter '
        'discretisation, units) and ROS helpers.'
    ),
    license='Apache-2.0',
    entry_points={'console_scripts': []},
)
