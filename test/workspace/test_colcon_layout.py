"""The packages are real ament_python packages: colcon builds them and `ros2 run` finds them.

There is no ``ros2`` CLI on PyPI, so this test does what ``ros2 run PKG EXE`` does:
look the package up in the ament index on AMENT_PREFIX_PATH, then run
``<prefix>/lib/<pkg>/<exe>``, with the environment that sourcing the install's
setup script would give.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("flexaxis_msgs_py", "flexaxis_planner", "flexaxis_sim")
EXECUTABLES = [("flexaxis_planner", "planner"), ("flexaxis_sim", "axis"), ("flexaxis_sim", "monitor")]

pytestmark = pytest.mark.colcon


@pytest.mark.parametrize("pkg", PACKAGES)
def test_package_manifest_is_ament_python_format_3(pkg):
    src = ROOT / "src" / pkg
    manifest = ET.parse(src / "package.xml").getroot()
    assert manifest.get("format") == "3"
    assert manifest.findtext("name") == pkg
    assert manifest.find("export").findtext("build_type") == "ament_python"
    assert (src / "resource" / pkg).is_file()
    cfg = (src / "setup.cfg").read_text()
    assert f"script_dir=$base/lib/{pkg}" in cfg and f"install_scripts=$base/lib/{pkg}" in cfg


@pytest.fixture(scope="module")
def colcon_install(tmp_path_factory):
    """colcon build of src/ into a temporary workspace; returns the install base."""
    work = tmp_path_factory.mktemp("colcon")
    colcon = Path(sys.executable).with_name("colcon")
    result = subprocess.run(
        [
            str(colcon), "--log-base", str(work / "log"), "build",
            "--base-paths", str(ROOT / "src"),
            "--build-base", str(work / "build"),
            "--install-base", str(work / "install"),
        ],
        cwd=work, capture_output=True, text=True, timeout=600,
    )
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return work / "install"


def sourced_env(install: Path) -> dict[str, str]:
    """The environment `source install/setup.bash` gives an isolated colcon install."""
    env = dict(os.environ)
    prefixes = [str(install / pkg) for pkg in PACKAGES]
    site = [str(install / pkg / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "site-packages")
            for pkg in PACKAGES]
    env["AMENT_PREFIX_PATH"] = os.pathsep.join(prefixes + [env.get("AMENT_PREFIX_PATH", "")]).rstrip(os.pathsep)
    env["PYTHONPATH"] = os.pathsep.join(site + [env.get("PYTHONPATH", "")]).rstrip(os.pathsep)
    return env


def ros2_run_path(pkg: str, exe: str, env: dict[str, str]) -> Path:
    """Resolve an executable as `ros2 run` does: ament index first, then <prefix>/lib/<pkg>/<exe>."""
    for prefix in env["AMENT_PREFIX_PATH"].split(os.pathsep):
        marker = Path(prefix) / "share" / "ament_index" / "resource_index" / "packages" / pkg
        if marker.is_file():
            candidate = Path(prefix) / "lib" / pkg / exe
            assert candidate.is_file() and os.access(candidate, os.X_OK), candidate
            return candidate
    raise AssertionError(f"package {pkg} not found in the ament index")


def test_install_has_setup_bash_and_sourcing_it_finds_the_packages(colcon_install):
    """ROS users type `source install/setup.bash` (colcon-bash, pinned in requirements.lock, writes it)."""
    setup = colcon_install / "setup.bash"
    assert setup.is_file() and (colcon_install / "local_setup.bash").is_file()
    code = "from ament_index_python.packages import get_package_prefix as p; print(p('flexaxis_sim'))"
    script = f'source "{setup}" && echo "$AMENT_PREFIX_PATH" && "{sys.executable}" -c "{code}"'
    env = {k: v for k, v in os.environ.items() if k not in ("AMENT_PREFIX_PATH", "PYTHONPATH")}
    result = subprocess.run(["bash", "-c", script], env=env, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    prefixes, found = result.stdout.split()
    assert set(prefixes.split(os.pathsep)) >= {str(colcon_install / pkg) for pkg in PACKAGES}
    assert found == str(colcon_install / "flexaxis_sim")


def test_ament_index_lists_our_packages(colcon_install):
    env = sourced_env(colcon_install)
    code = "from ament_index_python.packages import get_packages_with_prefixes as g; print(sorted(g()))"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    for pkg in PACKAGES:
        assert f"'{pkg}'" in out
    code = "import flexaxis_planner, flexaxis_sim; print(flexaxis_planner.__file__); print(flexaxis_sim.__file__)"
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert all(line.startswith(str(colcon_install)) for line in out.split()), out


@pytest.mark.parametrize(("pkg", "exe"), EXECUTABLES)
def test_ros2_run_help(colcon_install, pkg, exe):
    env = sourced_env(colcon_install)
    path = ros2_run_path(pkg, exe, env)
    result = subprocess.run([str(path), "--help"], env=env, capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    assert "usage:" in result.stdout and "--ros-args" in result.stdout


@pytest.mark.parametrize(("pkg", "exe"), EXECUTABLES)
def test_ros2_run_starts_and_stops_cleanly(colcon_install, pkg, exe, tmp_path):
    env = sourced_env(colcon_install)
    path = ros2_run_path(pkg, exe, env)
    args = [str(path), "--ros-args", "-r", f"__node:=layout_probe_{exe}"]
    if exe == "monitor":
        args += ["-p", f"output_dir:={tmp_path}"]
    proc = subprocess.Popen(args, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    time.sleep(2.0)
    assert proc.poll() is None, proc.communicate()[1]
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=20)
    assert proc.returncode == 0, err
