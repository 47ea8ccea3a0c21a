from setuptools import find_packages, setup

package_name = 'nh_bag'

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs test/ with pytest
    zip_safe=True,
    maintainer="nh-stabilization maintainers",
    maintainer_email="maintainers@nh-stabilization.invalid",
    description=(
        "rosbag2-compatible MCAP bags in pure Python (no ROS, no DDS): writer, recovering "
        "reader, independent checker, bag directories, schemas and offered QoS."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "check = nh_bag.check:main",
            "info = nh_bag.info:main",
        ],
    },
)
