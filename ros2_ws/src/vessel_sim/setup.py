import os
from glob import glob

from setuptools import find_packages, setup

package_name = "vessel_sim"


def scenario_library():
    """The repository's scenarios/ folder as share/vessel_sim/scenarios data files, for
    installs that copy rather than symlink (vessel_sim.core.library finds either). Paths
    are relative to the working directory colcon runs setup.py in, as setuptools wants."""
    library = os.path.join(os.path.dirname(os.path.realpath(__file__)), "..", "..", "..",
                           "scenarios")
    files = {}
    for path in sorted(glob(os.path.join(library, "**", "*.yaml"), recursive=True)):
        folder = os.path.relpath(os.path.dirname(path), library)
        target = os.path.normpath(os.path.join("share", package_name, "scenarios", folder))
        files.setdefault(target, []).append(os.path.relpath(path))
    return sorted(files.items())


setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        *scenario_library(),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="AutoSim maintainers",
    maintainer_email="maintainers@autosim-project.org",
    description="Vessel simulator for AutoSim: own-ship dynamics and autopilot, obstacle behaviours, scenario files and their library, and the lock-step clock-master node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sim_node = vessel_sim.sim_node:main",
        ],
    },
)
