from setuptools import find_packages, setup

package_name = 'nh_dds_runtime'

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    # Jazzy's own definitions of the interfaces the runtime serves without ROS, and the
    # sitecustomize that makes unmodified rclpy programs import the runtime (rclpy_shim)
    package_data={package_name: ["ros_interfaces/*/*/*.msg", "ros_interfaces/*/*/*.srv",
                                 "shim/*.py"]},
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
