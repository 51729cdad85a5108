"""A real roscore for the ROS tests (one per session, on a free port), and an in-process node.

The ROS tests are never skipped: without Debian's ROS 1 packages (and the .pth
of scripts/setup-ros.sh) they fail with the message below.
"""

from __future__ import annotations

import os

import pytest

try:
    import rospy  # noqa: F401
    import tf2_ros  # noqa: F401
    from sensor_msgs.msg import JointState  # noqa: F401

    ROS_IMPORT_ERROR: Exception | None = None
except ImportError as e:  # reported by the fixtures, never a skip
    ROS_IMPORT_ERROR = e

HOW_TO = ("ROS 1 is not importable from this interpreter: run `bash scripts/setup-ros.sh` "
          "(as root it apt-installs Debian's ros-core, python3-rospy, ... and writes the .pth "
          "that appends /usr/lib/python3/dist-packages to sys.path)")


def pytest_configure(config):
    # Debian's rospy (1.15) still calls threading's camelCase aliases
    config.addinivalue_line("filterwarnings", "ignore:notifyAll:DeprecationWarning")
    config.addinivalue_line("filterwarnings", "ignore:isAlive:DeprecationWarning")


def require_ros() -> None:
    if ROS_IMPORT_ERROR is not None:
        pytest.fail(f"{HOW_TO}: {ROS_IMPORT_ERROR}", pytrace=False)


@pytest.fixture(autouse=True)
def _ros_marked_tests_need_ros(request):
    if request.node.get_closest_marker("ros") is not None:
        require_ros()


@pytest.fixture(scope="session")
def roscore(tmp_path_factory):
    """A running roscore; the test process's environment points at it while it runs."""
    require_ros()
    from ballcatch.ros.processes import RosCore

    home = tmp_path_factory.mktemp("ros_home")
    saved = {k: os.environ.get(k) for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOME",
                                            "ROS_LOG_DIR", "ROS_HOSTNAME")}
    with RosCore(home) as core:
        for k in saved:
            os.environ.pop(k, None)
        os.environ.update({k: core.env[k] for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOME",
                                                    "ROS_LOG_DIR")})
        try:
            yield core
        finally:
            for k, v in saved.items():
                if v is None:
                    os.environ.pop(k, None)
                else:
                    os.environ[k] = v


@pytest.fixture(scope="session")
def rosnode(roscore):
    """rospy initialised once in the test process (rospy allows one node per process)."""
    import rospy

    rospy.init_node("ballcatch_tests", anonymous=True, disable_signals=True)
    yield rospy
    rospy.signal_shutdown("tests done")
