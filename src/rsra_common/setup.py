from glob import glob
import os

from setuptools import find_packages, setup


HERE = os.path.dirname(os.path.abspath(__file__))
# The repository-level config/ and launch/ trees live two levels up; they are
# installed into share/rsra_common/ so nodes find them with
# ament_index_python.get_package_share_directory('rsra_common').
CONFIG = os.path.join(HERE, '..', '..', 'config')
LAUNCH = os.path.join(HERE, '..', '..', 'launch')


def yaml_tree(src, dest):
    """data_files entries for every *.yaml under src, subdirectories kept."""
    out = {}
    for path in sorted(glob(os.path.join(src, '**', '*.yaml'), recursive=True)):
        rel = os.path.relpath(os.path.dirname(path), src)
        key = os.path.normpath(os.path.join(dest, rel))
        # setup.py runs with the package directory as cwd: paths relative to it.
        out.setdefault(key, []).append(os.path.relpath(path, HERE))
    return sorted(out.items())


package_name = 'rsra_common'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test', 'tests']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ] + yaml_tree(CONFIG, os.path.join('share', package_name, 'config')) + [
        (os.path.join('share', package_name, 'launch'),
         [os.path.relpath(p, HERE) for p in sorted(glob(os.path.join(LAUNCH, '*.py')))]),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='rsra-hil maintainers',
    maintainer_email='rsra-hil@users.noreply.github.com',
    description='Shared leaf of rsra-hil: configuration/model loading, topic names, QoS profiles and message conversion helpers; installs the repository config/ tree.',
    license='Apache-2.0',
    entry_points={'console_scripts': []},
)
