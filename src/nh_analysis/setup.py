from setuptools import find_packages, setup

package_name = 'nh_analysis'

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
    description="Analysis of recorded runs (ROS-free): metrics, figures, multi-bag comparison and the offline re-run of the controllers on recorded states.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "analyze = nh_analysis.__main__:main",
            "rerun = nh_analysis.rerun:main",
        ],
    },
)
