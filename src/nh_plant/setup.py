from setuptools import find_packages, setup

package_name = 'nh_plant'

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    # the parameter schemas (found with importlib.resources, also when installed)
    package_data={package_name: ["*_parameters.yaml"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},  # colcon test runs test/ with pytest
    zip_safe=True,
    maintainer="nh-stabilization maintainers",
    maintainer_email="maintainers@nh-stabilization.invalid",
    description='Plant simulator for the four nonholonomic systems: true dynamics, publishes JointState and Odometry at 500 Hz.',
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'plant_node = nh_plant.plant_node:main'
        ],
    },
)
