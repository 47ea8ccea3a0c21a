from setuptools import find_packages, setup

package_name = 'nh_kinematics'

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
    description='Kinematic descriptions shared by stabilizer and tracker: constraint maps, chained forms, actuator maps, ROS message mapping. Pure numpy; no dynamics.',
    license="Apache-2.0",
    entry_points={
        "console_scripts": [

        ],
    },
)
