"""Setup script of the ament_python package mpd_rig."""

import os

from setuptools import find_packages, setup

package_name = 'mpd_rig'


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
# The repository-level config/ (plant.yaml, estimator.yaml, controller.yaml, scenarios/*.yaml)
# is installed as share/mpd_rig/config/... so the rig finds it through the ament index.
# (and fastdds.xml, the rig's Fast DDS participant profile)
data_files += _tree_data_files(
    os.path.join('..', '..', 'config'), 'share/' + package_name + '/config',
    ('.yaml', '.yml', '.xml'),
)
# launch/rig.launch.py, for `ros2 launch mpd_rig rig.launch.py` on a full ROS 2 install
data_files += _tree_data_files('launch', 'share/' + package_name + '/launch', ('.py',))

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
        'Rig runner of the MPD simulation: starts the plant, estimator and controller '
        'nodes, drives time, plays scenarios, records bags and checks results.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'mpd-sim = mpd_rig.cli.sim:main',
            'mpd-montecarlo = mpd_rig.cli.montecarlo:main',
            'mpd-l1-check = mpd_rig.cli.l1_check:main',
            'mpd-monitor = mpd_rig.observers.monitor:main',
            'mpd-scenario = mpd_rig.cli.scenario:main',
            'mpd-param = mpd_rig.cli.param:main',
            'mpd-event = mpd_rig.cli.event:main',
            'mpd-kpi = mpd_rig.cli.kpi:main',
            'mpd-plot = mpd_rig.cli.plot:main',
            'mpd-record = mpd_rig.observers.recorder:main',
            'mpd-replay = mpd_rig.bags.replay:main',
            'mpd-bag = mpd_rig.cli.bag:main',
            'mpd-rig-plan = mpd_rig.cli.rig_plan:main',
            'mpd-hosts-env = mpd_rig.cli.hosts:main',
            'mpd-benchmark = mpd_rig.cli.benchmark:main',
            'mpd-margins = mpd_rig.cli.margins:main',
            'mpd-design-front = mpd_rig.cli.design_front:main',
        ],
    },
)
