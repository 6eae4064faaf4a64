from setuptools import find_packages, setup

package_name = "flexaxis_planner"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", ["config/planner.yaml"]),
    ],
    install_requires=["setuptools", "numpy", "scipy", "ruckig", "highspy"],
    zip_safe=True,
    maintainer="flexaxis developers",
    maintainer_email="flexaxis@example.com",
    description="Motion laws for flexible axes and the planner node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            # `ros2 run flexaxis_planner planner` finds lib/flexaxis_planner/planner.
            "planner = flexaxis_planner.ros.node:main",
            "flexaxis-planner = flexaxis_planner.ros.node:main",
            "flexaxis = flexaxis_planner.cli:main",
        ],
        # Verbs of the `flexaxis` command; other packages add their own.
        "flexaxis.verbs": [
            "shaper = flexaxis_planner.verbs.shaper",
            "law = flexaxis_planner.verbs.law",
        ],
    },
)
