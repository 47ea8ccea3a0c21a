from setuptools import find_packages, setup

package_name = 'nh_dds_runtime'

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="nh-stabilization maintainers",
    maintainer_email="maintainers@nh-stabilization.invalid",
    description=(
        "ROS-free runtime: the rclpy subset the nodes use, on Eclipse Cyclone DDS "
        "with ROS 2 wire conventions, plus the backend seam."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
