"""Setup script of the ament_python package mpd_l1_controller."""

import os

from setuptools import find_packages, setup

package_name = 'mpd_l1_controller'


def _tree_data_files(src_root, dest_root, patterns=('.yaml', '.yml')):
    """Return data_files entries for every matching file under src_root (relative paths).

    setuptools wants paths relative to the directory of this setup.py, which is the working
    directory of pip and colcon when they build the package.
    """
    entries = []
    if not os.path.isdir(src_root):
        return entries
    for dirpath, dirnames, filenames in os.walk(src_root):
        dirnames.sort()
        files = sorted(os.path.join(dirpath, f) for f in filenames if f.endswith(patterns))
        if files:
            rel = os.path.relpath(dirpath, src_root)
            dest = dest_root if rel == '.' else os.path.join(dest_root, rel)
            entries.append((dest, files))
    return entries


data_files = [
    ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
    ('share/' + package_name, ['package.xml']),
]
# The package's own config/ (if any) goes to share/<package>/config like a ROS package's.
data_files += _tree_data_files('config', 'share/' + package_name + '/config')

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
        'L1 adaptive bottomhole-pressure controller actuating the MPD choke.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'controller_node = mpd_l1_controller.node:main',
        ],
    },
)
