from setuptools import find_packages, setup

package_name = 'nh_kinematic_stabilizer'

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
    description="M'Closkey-Murray rho-exponential kinematic stabilizer node: publishes the desired reduced velocity and its derivative.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            'stabilizer_node = nh_kinematic_stabilizer.stabilizer_node:main'
        ],
    },
)
