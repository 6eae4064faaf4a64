from setuptools import find_packages, setup

package_name = "flexaxis_msgs_py"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
    ],
    install_requires=["setuptools", "numpy"],
    zip_safe=True,
    maintainer="flexaxis developers",
    maintainer_email="flexaxis@example.com",
    description="The flexaxis topic contract: topic names, QoS, validated converters.",
    license="Apache-2.0",
)
