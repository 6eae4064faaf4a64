"""What the README says of DDS Security: the pip wheels' rmw_fastrtps_cpp is built without it (Fast DDS without
-DSECURITY=ON), so SROS2 cannot be used with them. Should a later wheel have it, this test fails: the README's
"What the domain can and cannot guarantee" is then to be rewritten, and SROS2 tested."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ENCLAVE_FILES = ("identity_ca.cert.pem", "cert.pem", "key.pem", "permissions_ca.cert.pem", "governance.p7s",
                 "permissions.p7s")
PROBE = """
import rclpy
from rclpy.node import Node
rclpy.init(args=["--ros-args", "--enclave", "/flexaxis/probe"])
try:
    Node("security_probe")
    print("NODE CREATED")
except Exception as exc:
    print("REFUSED:", exc)
"""


def test_the_wheels_middleware_has_no_dds_security(tmp_path: Path):
    # a keystore laid out as `ros2 security create_enclave` makes it (sros2 is not on the wheel index; the files'
    # contents are never read: the middleware refuses before it opens them)
    enclave = tmp_path / "keystore" / "enclaves" / "flexaxis" / "probe"
    enclave.mkdir(parents=True)
    for name in ENCLAVE_FILES:
        (enclave / name).write_text("")
    env = {**os.environ, "ROS_SECURITY_ENABLE": "true", "ROS_SECURITY_STRATEGY": "Enforce",
           "ROS_SECURITY_KEYSTORE": str(tmp_path / "keystore"), "RMW_IMPLEMENTATION": "rmw_fastrtps_cpp"}
    result = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=60)
    out = result.stdout + result.stderr
    assert "NODE CREATED" not in out, out
    assert "This Fast DDS version doesn't have the security libraries" in out, out
