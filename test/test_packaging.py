"""Installation: the ament index knows gnc_nodes and gnc_msgs, and every node executable
sits in lib/gnc_nodes where `ros2 run` looks (ROS 2's own ament_index_python does the lookup)."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest
from ament_index_python.packages import get_package_prefix, get_packages_with_prefixes

from setup_nodes import NODES  # repo root: pytest pythonpath


@pytest.fixture(autouse=True)
def ament_prefix(monkeypatch):
    """The virtualenv is the ament prefix (what a ROS workspace puts on AMENT_PREFIX_PATH)."""
    monkeypatch.setenv("AMENT_PREFIX_PATH", os.environ.get("AMENT_PREFIX_PATH") or sys.prefix)


def test_ament_index_lists_both_packages():
    packages = get_packages_with_prefixes()
    assert "gnc_nodes" in packages and "gnc_msgs" in packages
    prefix = Path(get_package_prefix("gnc_nodes"))
    assert (prefix / "share" / "gnc_nodes" / "package.xml").is_file()


def test_every_node_is_an_executable_in_lib_gnc_nodes():
    lib = Path(get_package_prefix("gnc_nodes")) / "lib" / "gnc_nodes"
    found = sorted(p.name for p in lib.iterdir() if os.access(p, os.X_OK))
    assert found == sorted(NODES)


def test_node_executable_takes_ros_arguments_and_rejects_bad_parameters():
    """`-p` parameters reach the node; an invalid one gives a specific error and exit code 1."""
    exe = Path(get_package_prefix("gnc_nodes")) / "lib" / "gnc_nodes" / "lidar"
    proc = subprocess.run([str(exe), "--ros-args", "-p", "rate_hz:=-1.0"], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 1
    assert "rate_hz > 0" in proc.stderr
