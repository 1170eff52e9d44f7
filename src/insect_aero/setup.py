"""Build script of the ament_python package insect_aero (see README.md, "Install").

Installed by scripts/setup.sh as an editable package into the project's virtual environment;
on a full ROS 2 install it builds with colcon. A pure library: no ROS dependency and no
executables (its nodes live in insect_sim).
"""
from setuptools import find_packages, setup

PACKAGE = 'insect_aero'

setup(
    name=PACKAGE,
    version='0.1.0',
    description=(
        'Wing geometry, kinematics and quasi-steady blade-element loads of hovering '
        'insects (pure library: numpy, scipy, PyYAML; no ROS import).'
    ),
    license='Apache-2.0',
    maintainer='insect-hover team',
    maintainer_email='insect-hover@example.org',
    packages=find_packages(exclude=['test', 'test.*']),
    package_data={PACKAGE: ['data/insects/*.yaml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + PACKAGE]),
        ('share/' + PACKAGE, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    python_requires='>=3.10',
)
