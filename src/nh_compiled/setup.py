from setuptools import find_packages, setup

package_name = 'nh_compiled'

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
        "The project's one-state and batched Python code made into numba functions "
        "without restating it (the Specializer), with a disk cache of the machine code; "
        "numba is optional and imported only when a compiled core is asked for."
    ),
    license="Apache-2.0",
    entry_points={
        "console_scripts": [],
    },
)
