"""docker/Dockerfile and docker/compose.yaml, checked without Docker (no engine runs here or in CI).

Statically: every path they copy or mount exists and is not excluded from the build context; every
command they run is an executable of the workspace (``ros2 run PKG EXE`` is one of PKG's console
scripts, installed by colcon under lib/PKG, as test_colcon_layout.py proves); the pip pins are the
lock file's; the build is the colcon build the layout test runs. Natively: the monitor started with
the compose service's own arguments (container paths mapped to the files they mount) records into
the directory mounted at /runs, so the parameter override takes effect.
"""

from __future__ import annotations

import fnmatch
import os
import re
import shlex
import signal
import subprocess
import sys
import time
from importlib.metadata import distribution
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
DOCKER = ROOT / "docker"
PACKAGES = ("flexaxis_msgs_py", "flexaxis_planner", "flexaxis_sim")


def dockerfile_instructions() -> list[tuple[str, str]]:
    """(INSTRUCTION, arguments) of the Dockerfile, continuation lines joined, comments dropped."""
    text = re.sub(r"\\\n", " ", (DOCKER / "Dockerfile").read_text())
    lines = [line.strip() for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    return [(line.split(None, 1)[0].upper(), line.split(None, 1)[1] if " " in line else "") for line in lines]


def dockerignore() -> list[str]:
    lines = (ROOT / ".dockerignore").read_text().splitlines()
    return [line.strip() for line in lines if line.strip() and not line.startswith("#")]


def ignored(relative: str) -> bool:
    parts = Path(relative).parts
    for pattern in dockerignore():
        pattern = pattern.removeprefix("**/")
        if any(fnmatch.fnmatch(part, pattern) for part in parts) or fnmatch.fnmatch(relative, pattern):
            return True
    return False


def compose() -> dict:
    return yaml.safe_load((DOCKER / "compose.yaml").read_text())


def console_scripts(pkg: str) -> dict[str, str]:
    return {ep.name: ep.value for ep in distribution(pkg).entry_points if ep.group == "console_scripts"}


def copies() -> list[tuple[str, str]]:
    """(source in the build context, destination in the image) of every COPY."""
    out = []
    for instruction, args in dockerfile_instructions():
        if instruction == "COPY":
            *sources, destination = shlex.split(args)
            out += [(source, destination) for source in sources if not source.startswith("--")]
    return out


def lock_pins() -> dict[str, str]:
    pins = {}
    for line in (ROOT / "requirements.lock").read_text().splitlines():
        if "==" in line and not line.startswith("#"):
            name, version = line.split("==")
            pins[name.strip().lower()] = version.strip()
    return pins


def test_dockerignore_keeps_the_context_small():
    for heavy in (".venv", "runs", "build", "install", "log", ".git", "src/flexaxis_sim/__pycache__"):
        assert ignored(heavy), f"{heavy} is in the Docker build context"


def test_every_copied_path_exists_and_is_in_the_context():
    assert copies()
    for source, _ in copies():
        path = ROOT / source
        assert path.exists(), f"COPY {source}: no such path in the repository"
        assert not ignored(source.rstrip("/")), f"COPY {source}: excluded by .dockerignore"


def test_pip_installs_in_the_image_are_the_lock_files_pins():
    pins = lock_pins()
    installs = [args for instruction, args in dockerfile_instructions()
                if instruction == "RUN" and "pip3 install" in args]
    requested = dict(re.findall(r"([A-Za-z0-9_.-]+)==([0-9][^\s]*)", " ".join(installs)))
    assert {"ruckig", "mcap"} <= set(requested)
    for name, version in requested.items():
        assert pins.get(name.lower()) == version, f"{name}=={version} in the Dockerfile, lock file: {pins.get(name)}"


def test_the_image_builds_as_the_colcon_layout_test_does():
    runs = " ".join(args for instruction, args in dockerfile_instructions() if instruction == "RUN")
    assert "colcon build --base-paths src --build-base build --install-base install" in runs
    layout_test = (ROOT / "test" / "workspace" / "test_colcon_layout.py").read_text()
    for option in ('"--base-paths"', '"--build-base"', '"--install-base"'):
        assert option in layout_test


def ros2_run_exists(command: list[str]) -> None:
    """``ros2 run PKG EXE ...``: PKG is a workspace package and EXE one of its colcon-installed scripts."""
    assert command[:2] == ["ros2", "run"], command
    pkg, exe = command[2], command[3]
    assert pkg in PACKAGES, command
    assert exe in console_scripts(pkg), f"{pkg} has no executable {exe!r}"
    assert f"script_dir=$base/lib/{pkg}" in (ROOT / "src" / pkg / "setup.cfg").read_text()


def test_every_command_exists_in_the_workspace():
    cmds = [args for instruction, args in dockerfile_instructions() if instruction == "CMD"]
    assert len(cmds) == 1
    ros2_run_exists(yaml.safe_load(cmds[0]))
    for name, service in compose()["services"].items():
        ros2_run_exists(service["command"])
    # The entrypoint's own paths: the ROS setup, the workspace's setup.bash (colcon-bash), the flexaxis script.
    entrypoint = (DOCKER / "entrypoint.sh").read_text()
    assert "source /ws/install/setup.bash" in entrypoint and "source /opt/ros/jazzy/setup.bash" in entrypoint
    for pkg, exe in re.findall(r"/ws/install/(\w+)/lib/\1/([\w-]+)", entrypoint):
        assert exe in console_scripts(pkg), f"entrypoint runs {pkg}/{exe}, which is not an executable of {pkg}"


def test_exec_gets_the_entrypoint_environment():
    """`docker compose exec SERVICE ros2 ...` bypasses the ENTRYPOINT: ros2 on PATH must be the wrapper."""
    instructions = dockerfile_instructions()
    entrypoint = [yaml.safe_load(args) for instruction, args in instructions if instruction == "ENTRYPOINT"]
    assert entrypoint == [["/entrypoint.sh"]]
    destinations = {destination for _, destination in copies()}
    assert {"/entrypoint.sh", "/ros_env.sh"} <= destinations
    runs = " ".join(args for instruction, args in instructions if instruction == "RUN")
    for tool in ("ros2", "flexaxis"):
        assert f"ln -s /entrypoint.sh /usr/local/bin/{tool}" in runs
        assert re.search(rf"^\s+{tool}\) exec ", (DOCKER / "entrypoint.sh").read_text(), re.MULTILINE)
    assert ("ENV", "BASH_ENV=/ros_env.sh") in instructions
    assert os.access(DOCKER / "entrypoint.sh", os.X_OK)
    result = subprocess.run(["bash", "-n", str(DOCKER / "entrypoint.sh")], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr


def test_compose_mounts_existing_files_and_builds_from_the_repository():
    data = compose()
    for name, service in data["services"].items():
        build = service["build"]
        assert (DOCKER / build["context"]).resolve() == ROOT
        assert (ROOT / build["dockerfile"]).is_file()
        for volume in service["volumes"]:
            host, container = volume.split(":")[:2]
            if container != "/runs":
                assert (DOCKER / host).exists(), f"{name} mounts {host}, which does not exist"
    monitor_volumes = [v.split(":")[:2] for v in data["services"]["monitor"]["volumes"]]
    assert ["../runs", "/runs"] in monitor_volumes


def container_to_host(service: dict, runs: Path) -> dict[str, Path]:
    """Where each file a service reads lives on this machine: its volumes, then the image's COPYs."""
    mapping = {}
    for source, destination in copies():
        if destination.startswith("/params"):
            for path in (ROOT / source).rglob("*"):
                mapping[f"{destination.rstrip('/')}/{path.relative_to(ROOT / source)}"] = path
    for volume in service["volumes"]:
        host, container = volume.split(":")[:2]
        mapping[container] = runs if container == "/runs" else (DOCKER / host).resolve()
    return mapping


def host_paths(value, mapping: dict[str, Path]):
    """A parameter file's values with every mounted container path replaced by its host path."""
    if isinstance(value, dict):
        return {k: host_paths(v, mapping) for k, v in value.items()}
    if isinstance(value, list):
        return [host_paths(v, mapping) for v in value]
    if isinstance(value, str):
        for container, host in mapping.items():
            if value == container or value.startswith(container + "/"):
                return str(host) + value[len(container):]
    return value


@pytest.mark.graph
def test_the_monitor_records_into_the_mounted_volume(tmp_path):
    """The compose command, run natively: the bag lands in what is mounted at /runs, not in ./runs."""
    service = compose()["services"]["monitor"]
    runs = tmp_path / "mounted_runs"
    mapping = container_to_host(service, runs)
    command = service["command"]
    ros_args = [str(mapping.get(arg, arg)) for arg in command[4:]]
    assert all(not arg.startswith("/params") for arg in ros_args), ros_args
    files = [i + 1 for i, arg in enumerate(ros_args) if arg == "--params-file"]
    first = yaml.safe_load(Path(ros_args[files[0]]).read_text())
    assert first["monitor"]["ros__parameters"]["output_dir"] != "/runs"  # the override has work to do
    for i in files:  # the same files in the same order, with the container paths in their values mapped
        translated = tmp_path / f"params_{i}.yaml"
        translated.write_text(yaml.safe_dump(host_paths(yaml.safe_load(Path(ros_args[i]).read_text()), mapping)))
        ros_args[i] = str(translated)
    module = console_scripts(command[2])[command[3]].split(":")[0]
    work = tmp_path / "cwd"
    work.mkdir()
    proc = subprocess.Popen([sys.executable, "-m", module, *ros_args], cwd=work, text=True,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 20.0
        while time.monotonic() < deadline and not any(runs.glob("*/metadata.yaml")) and proc.poll() is None:
            time.sleep(0.2)
    finally:
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 0, out[-2000:]
    # /runs in the container is the mounted directory here; nothing went to the parameter file's runs/.
    bags = [p.parent for p in runs.glob("*/metadata.yaml")]
    assert len(bags) == 1 and list(bags[0].glob("*.mcap")), out[-2000:]
    assert not (work / "runs").exists()
    assert f"recording to {runs}" in out
