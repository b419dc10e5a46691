"""Setup script of the ament_python package mpd_estimator."""

from setuptools import find_packages, setup

package_name = 'mpd_estimator'

data_files = [
    ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
    ('share/' + package_name, ['package.xml']),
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
        'Bottomhole pressure and flow estimator (observer and filters) from topside '
        'measurements and telemetry.'
    ),
    license='Apache-2.0',
    entry_points={
        'console_scripts': [
            'estimator_node = mpd_estimator.node:main',
        ],
    },
)
