from glob import glob

from setuptools import find_packages, setup

package_name = "flexaxis_sim"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{package_name}"]),
        (f"share/{package_name}", ["package.xml"]),
        (f"share/{package_name}/config", glob("config/*.yaml")),
        (f"share/{package_name}/launch", glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools", "numpy", "scipy", "mcap", "matplotlib", "PyYAML"],
    zip_safe=True,
    maintainer="flexaxis developers",
    maintainer_email="flexaxis@example.com",
    description="Simulated flexible axis, metrics, axis and monitor nodes, MCAP logging.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "axis = flexaxis_sim.nodes.axis_node:main",
            "monitor = flexaxis_sim.nodes.monitor_node:main",
            "flexaxis-axis = flexaxis_sim.nodes.axis_node:main",
            "flexaxis-monitor = flexaxis_sim.nodes.monitor_node:main",
        ],
        "pytest11": ["flexaxis = flexaxis_sim.testing"],
        "flexaxis.verbs": [
            "launch = flexaxis_sim.verbs.launch",
            "move = flexaxis_sim.verbs.move",
            "analyze = flexaxis_sim.verbs.analyze",
            "replay = flexaxis_sim.verbs.replay",
            "study = flexaxis_sim.verbs.study",
            "demo = flexaxis_sim.verbs.demo",
            "identify = flexaxis_sim.verbs.identify",
            "recommend = flexaxis_sim.verbs.recommend",
        ],
    },
)
