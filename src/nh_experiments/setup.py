from setuptools import find_packages, setup

package_name = 'nh_experiments'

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
    description="In-process closed-loop simulator (the node graph's reference, no middleware) and the paper's experiments: reproduction, Theorem 1 sweep, baselines, car law search, plots.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
        ],
    },
)
