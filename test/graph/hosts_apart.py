"""Two stand-in hosts for graph tests: two Linux network namespaces joined by a veth pair.

Both namespaces are made by the test, and both ends of the pair are created inside them
(``ip -n A link add ... peer ... netns B``), so nothing is ever added to the machine's own
namespace and DDS cannot reach its interfaces. Each end gets a link-local address and a multicast
route (DDS discovery), nothing else. Names are unique per run; everything is removed on exit, even
when the test fails. Fast-DDS is held to UDPv4 so that traffic crosses the pair instead of shared
memory.
"""

from __future__ import annotations

import os
import secrets
import shutil
import subprocess
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass


@dataclass(frozen=True)
class Host:
    """One namespace: its name, its end of the pair and that end's address."""

    namespace: str
    interface: str
    address: str

    def command(self, argv: Sequence[str]) -> list[str]:
        """``argv`` run inside this host's namespace."""
        return ["ip", "netns", "exec", self.namespace, *argv]

    def counters(self) -> dict[str, int]:
        """Bytes through this host's end of the pair: {'rx': ..., 'tx': ...}."""
        base = f"/sys/class/net/{self.interface}/statistics"
        out = subprocess.run(self.command(["cat", f"{base}/rx_bytes", f"{base}/tx_bytes"]), capture_output=True,
                             text=True, check=True).stdout.split()
        return {"rx": int(out[0]), "tx": int(out[1])}


def _ip(*args: str) -> None:
    subprocess.run(["ip", *args], check=True, capture_output=True, text=True)


def namespaces_unavailable() -> str | None:
    """Why two namespaces cannot be made here (no ip tool, no CAP_NET_ADMIN), or None."""
    if shutil.which("ip") is None:
        return "the ip tool (iproute2) is not installed"
    probe = f"fxprobe{os.getpid() % 100000}"
    result = subprocess.run(["ip", "netns", "add", probe], capture_output=True, text=True)
    if result.returncode != 0:
        return f"network namespaces are not allowed here (needs CAP_NET_ADMIN): {result.stderr.strip()}"
    subprocess.run(["ip", "netns", "del", probe], capture_output=True)
    return None


@contextmanager
def two_hosts() -> Iterator[tuple[Host, Host]]:
    """Two namespaces joined by a veth pair with 169.254.x.1 and .2; removed on exit."""
    tag = secrets.token_hex(3)
    octet = 1 + int(tag[:2], 16) % 250
    a = Host(f"fxa{tag}", f"fxa{tag}", f"169.254.{octet}.1")
    b = Host(f"fxb{tag}", f"fxb{tag}", f"169.254.{octet}.2")
    made: list[str] = []
    try:
        for host in (a, b):
            _ip("netns", "add", host.namespace)
            made.append(host.namespace)
        _ip("-n", a.namespace, "link", "add", a.interface, "type", "veth", "peer", "name", b.interface,
            "netns", b.namespace)
        for host in (a, b):
            _ip("-n", host.namespace, "addr", "add", f"{host.address}/24", "dev", host.interface)
            _ip("-n", host.namespace, "link", "set", "lo", "up")
            _ip("-n", host.namespace, "link", "set", host.interface, "up")
            _ip("-n", host.namespace, "route", "add", "224.0.0.0/4", "dev", host.interface)
        yield a, b
    finally:
        for namespace in made:  # deleting a namespace kills its end of the pair, and with it the other
            subprocess.run(["ip", "netns", "del", namespace], capture_output=True)


def network_environment(domain_id: int) -> dict[str, str]:
    """The environment of a node on a real network: same domain, discovery beyond LOCALHOST, UDP only."""
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_STATIC_PEERS",
                                                            "ROS_LOCALHOST_ONLY")}
    env.update(ROS_DOMAIN_ID=str(domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="SUBNET",
               FASTDDS_BUILTIN_TRANSPORTS="UDPv4")
    return env
