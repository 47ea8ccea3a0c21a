from glob import glob

from setuptools import find_packages, setup

package_name = 'nh_bringup'

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    # the parameter schemas (found with importlib.resources, also when installed)
    package_data={package_name: ["*_parameters.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
        ("share/" + package_name + "/config", glob("config/*.yaml")),
        ("share/" + package_name + "/foxglove", glob("foxglove/*.json")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="nh-stabilization maintainers",
    maintainer_email="maintainers@nh-stabilization.invalid",
    description='What starts a system: graph runner, component container, configurations, MCAP recorder, replay and live-view nodes, demo.',
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "container = nh_bringup.container:main",
            "graph = nh_bringup.graph:main",
            "recorder_node = nh_bringup.recorder_node:main",
            "replay_node = nh_bringup.replay_node:main",
            "foxglove_bridge = nh_bringup.foxglove_bridge_node:main",
        ],
    },
)
