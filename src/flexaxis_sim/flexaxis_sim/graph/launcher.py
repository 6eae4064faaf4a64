"""Start planner, axis and monitor as three processes, and stop them cleanly.

This is what ``flexaxis launch``, ``flexaxis demo`` and the graph tests use in a pip
install, where there is no ``ros2 launch``. Every node reads the same YAML parameter
file; extra ``--ros-args`` go to all three.

The nodes never outlive the launcher, however it ends: each is started with a
parent-death signal (Linux ``prctl(PR_SET_PDEATHSIG, SIGTERM)``), so a launcher killed
with SIGKILL still takes its nodes down (they finish their files on SIGTERM).
:meth:`Graph.check_alive` names a node that exited, with its exit status and the last
lines of its log, so a caller can stop at once instead of waiting for a time-out.
"""

from __future__ import annotations

import ctypes
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import yaml

from flexaxis_msgs_py.checks import brief
from flexaxis_sim.bag.bounded_yaml import load_bounded_yaml

NODES = {
    "axis": "flexaxis_sim.nodes.axis_node",
    "planner": "flexaxis_planner.ros.node",
    "monitor": "flexaxis_sim.nodes.monitor_node",
}


PR_SET_PDEATHSIG = 1
LOG_TAIL_LINES = 15


class NodeExited(RuntimeError):
    """A node of the graph exited while it should be running; the text names it, its status and log."""


def _die_with_parent(parent_pid: int) -> None:
    """In the child before exec: SIGTERM when the parent dies; exit at once if it already has."""
    libc = ctypes.CDLL(None, use_errno=True)
    if libc.prctl(PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0) != 0:
        return  # not Linux: the launcher's own stop is the only guard
    if os.getppid() != parent_pid:
        os._exit(1)


def default_params_file() -> Path:
    """The shipped parameter file (src/flexaxis_sim/config/flexaxis.yaml, or its installed copy)."""
    here = Path(__file__).resolve().parent
    for candidate in (here.parents[1] / "config" / "flexaxis.yaml",):
        if candidate.is_file():
            return candidate
    from ament_index_python.packages import get_package_share_directory

    return Path(get_package_share_directory("flexaxis_sim")) / "config" / "flexaxis.yaml"


def split_overrides(ros_args: Sequence[str]) -> tuple[dict[str, str], list[str]]:
    """Take the ``-p NAME:=VALUE`` pairs out of ROS arguments; each VALUE is kept as its text.

    The text is what rcl parses (its YAML rules, not PyYAML's: ``1.0e6`` is a number to rcl, a
    string to PyYAML), so it is never typed here: :func:`merged_params_file` writes it as it came.
    """
    overrides: dict[str, str] = {}
    rest: list[str] = []
    args = list(ros_args)
    i = 0
    while i < len(args):
        if args[i] in ("-p", "--param") and i + 1 < len(args) and ":=" in args[i + 1]:
            name, value = args[i + 1].split(":=", 1)
            overrides[name] = value
            i += 2
        else:
            rest.append(args[i])
            i += 1
    return overrides, rest


_RCL_NOT_STRINGS = re.compile(r"^(y|Y|yes|Yes|YES|n|N|no|No|NO|true|True|TRUE|false|False|FALSE|on|On|ON|off|Off|OFF"
                              r"|[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?|[-+]?\.(inf|Inf|INF)|\.(nan|NaN|NAN))$")


class RclQuotingDumper(yaml.SafeDumper):
    """Writes a parameter file rcl reads as written: strings rcl would take for something else (a bare ``y`` is
    a boolean to rcl, not to PyYAML) double-quoted."""


def _string(dumper: yaml.SafeDumper, text: str) -> yaml.ScalarNode:
    return dumper.represent_scalar("tag:yaml.org,2002:str", text, style='"' if _RCL_NOT_STRINGS.match(text) else None)


RclQuotingDumper.add_representer(str, _string)


def dump_params(data: dict[str, Any]) -> str:
    """A parameter file's text from plain data (node -> {ros__parameters: {...}}), as rcl will read it."""
    return yaml.dump(data, Dumper=RclQuotingDumper)


def read_params_file(path: Path) -> dict[str, Any]:
    """A ROS parameter file: a mapping of node names to ``{ros__parameters: {...}}``; ValueError says what is wrong."""
    try:
        data = load_bounded_yaml(path.read_bytes())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}" if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ValueError(f"--params {path.name} is not a safe YAML parameter file{where}: {brief(str(problem), 200)}") from None
    data = data or {}
    if not isinstance(data, dict):
        raise ValueError(f"--params {path.name} must map node names to parameters, got a YAML {type(data).__name__}")
    for node, section in data.items():
        if not isinstance(section, dict) or not isinstance(section.get("ros__parameters", {}), dict):
            raise ValueError(f"--params {path.name}: section {brief(str(node), 80)!r} must be a mapping with a "
                             "'ros__parameters' mapping")
    return data


_STR = "tag:yaml.org,2002:str"
_MAP = "tag:yaml.org,2002:map"


def _entry(mapping: yaml.MappingNode, key: str) -> yaml.Node | None:
    return next((value for k, value in mapping.value if k.value == key), None)


def _parameters(root: yaml.MappingNode, node: str) -> yaml.MappingNode:
    """The ``ros__parameters`` mapping of section ``node`` (both made if missing)."""
    section = _entry(root, node)
    if section is None:
        section = yaml.MappingNode(_MAP, [])
        root.value.append((yaml.ScalarNode(_STR, node), section))
    parameters = _entry(section, "ros__parameters")
    if parameters is None:
        parameters = yaml.MappingNode(_MAP, [])
        section.value.append((yaml.ScalarNode(_STR, "ros__parameters"), parameters))
    return parameters


def _value_node(name: str, text: str) -> yaml.Node:
    """The override's text as a YAML node that serializes back to the same text (rcl types it)."""
    try:
        node = yaml.compose(text, Loader=yaml.SafeLoader) if text.strip() else None
    except yaml.YAMLError as exc:
        raise ValueError(f"-p {brief(name, 80)}:={brief(text, 80)} is not a YAML value: "
                         f"{brief(str(getattr(exc, 'problem', exc)), 120)}") from None
    return node if node is not None else yaml.ScalarNode(_STR, text, style="'")


def merged_params_file(base: Path | None, common: dict[str, str], per_node: dict[str, dict[str, str]]) -> Path:
    """A parameter file: ``base`` with overrides (their text, from :func:`split_overrides`) for all nodes and
    for single nodes.

    rcl lets a node's section of a --params-file win over ``-p``, so overrides are written into the file.
    Nothing passes through PyYAML's typing: the base file is composed (each scalar keeps its text and
    quoting) and every value is written back as it was written, so rcl reads the merged file as it
    would read the base file and the ``-p`` overrides themselves.
    """
    if base is not None:
        read_params_file(base)  # its errors, and its bounds (size, aliases), before it is composed
        root = yaml.compose(base.read_text(), Loader=yaml.SafeLoader)
    else:
        root = None
    if root is None:
        root = yaml.MappingNode(_MAP, [])
    if common:
        for _, section in root.value:  # a node's own section would win over the common value
            parameters = _entry(section, "ros__parameters")
            if parameters is not None:
                parameters.value = [(k, v) for k, v in parameters.value if k.value not in common]
        _set_all(_parameters(root, "/**"), common)
    for node, values in per_node.items():
        _set_all(_parameters(root, node), values)
    handle = tempfile.NamedTemporaryFile("w", prefix="flexaxis_params_", suffix=".yaml", delete=False)
    with handle:
        yaml.serialize(root, handle, Dumper=yaml.SafeDumper)
    return Path(handle.name)


def _set_all(parameters: yaml.MappingNode, values: dict[str, str]) -> None:
    kept = [(k, v) for k, v in parameters.value if k.value not in values]
    parameters.value = kept + [(yaml.ScalarNode(_STR, name), _value_node(name, text)) for name, text in values.items()]


@dataclass
class Graph:
    """The three node processes; a context manager that always stops them."""

    params_file: Path | None = None
    ros_args: Sequence[str] = ()
    node_args: dict[str, Sequence[str]] = field(default_factory=dict)
    nodes: Sequence[str] = tuple(NODES)
    env: dict[str, str] | None = None
    log_dir: Path | None = None
    command_prefix: Sequence[str] = ()  # e.g. ``ip netns exec NAME``: the nodes run inside it
    processes: dict[str, subprocess.Popen] = field(default_factory=dict)
    _rest: list[str] = field(default_factory=list)
    merged_params: Path | None = None  # the parameter file the nodes read (removed by stop)

    def command(self, name: str, params_file: Path) -> list[str]:
        return [*self.command_prefix, sys.executable, "-m", NODES[name], "--ros-args", "--params-file", str(params_file),
                *self._rest]

    def start(self) -> Graph:
        common, self._rest = split_overrides(self.ros_args)
        per_node = {name: split_overrides(self.node_args.get(name, ()))[0] for name in self.nodes}
        self.merged_params = merged_params_file(self.params_file, common, per_node)
        for name in self.nodes:
            self.start_node(name)
        return self

    def start_node(self, name: str) -> subprocess.Popen:
        """Start (or start again, after it exited) one node, with the graph's parameter file."""
        env = dict(os.environ if self.env is None else self.env)
        env.setdefault("PYTHONUNBUFFERED", "1")
        parent = os.getpid()
        out = None
        if self.log_dir is not None:
            self.log_dir.mkdir(parents=True, exist_ok=True)
            out = open(self.log_dir / f"{name}.log", "a")
        self.processes[name] = subprocess.Popen(
            self.command(name, self.merged_params), env=env, stdout=out, stderr=subprocess.STDOUT if out else None,
            start_new_session=True, preexec_fn=lambda: _die_with_parent(parent),
        )
        return self.processes[name]

    def check_alive(self) -> None:
        """Raise :class:`NodeExited` if any node has exited (name, exit status, last log lines)."""
        for name, proc in self.processes.items():
            if proc.poll() is not None:
                raise NodeExited(f"node {name} (pid {proc.pid}) exited with status {proc.returncode}" + self.log_tail(name))

    def log_tail(self, name: str, lines: int = LOG_TAIL_LINES) -> str:
        """The last lines of a node's log, as text to append to a message ('' without a log)."""
        path = None if self.log_dir is None else self.log_dir / f"{name}.log"
        if path is None or not path.is_file():
            return ""
        tail = path.read_text(errors="replace").splitlines()[-lines:]
        return f"; last lines of {path}:\n" + "\n".join(f"  {line}" for line in tail)

    def stop(self, sig: int = signal.SIGINT, timeout_s: float = 10.0) -> dict[str, int]:
        """Signal every node (monitor last, so it records the others to the end); returns exit codes."""
        order = [n for n in ("planner", "axis", "monitor") if n in self.processes]
        for name in order:
            if self.processes[name].poll() is None:
                self.processes[name].send_signal(sig)
                if name != "monitor":
                    time.sleep(0.05)
        codes = {}
        deadline = time.monotonic() + timeout_s
        for name in order:
            proc = self.processes[name]
            try:
                proc.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
            codes[name] = proc.returncode
        if self.merged_params is not None:  # the merged parameter file lives as long as the graph
            self.merged_params.unlink(missing_ok=True)
        return codes

    def __enter__(self) -> Graph:
        return self.start()

    def __exit__(self, *exc: object) -> None:
        self.stop()
