"""Run the node graph: start roscore (if needed) and the nodes, throw, collect, shut down.

:class:`LiveGraph` is what ``ballcatch ros demo``, the ROS tests and
``benchmarks/bench_ros.py`` use::

    with LiveGraph(GraphConfig(strategy="closest-point"), workdir) as graph:
        outcome = graph.throw(p0, v, q0=STANDARD_POSE)
        outcome.result["caught"], graph.latency_summary()

Processes are started directly (``sys.executable -m ballcatch.ros.nodes.<role>``
with ``_param:=value`` private parameters, :func:`node_params`) or through
``roslaunch`` (``launch=True``, the package in ``ballcatch/ros/launch/``), each
in its own session, and stopped by id on exit (SIGINT, then SIGTERM, then
SIGKILL). The in-process rospy node (one per process; reused when the caller
already has one) sends throw requests and listens to results, latency reports,
heartbeats and joint states.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from types import TracebackType

import numpy as np

from ballcatch.ros import processes
from ballcatch.ros.graph_config import (  # noqa: F401 (re-exported)
    READY_TIMEOUT,
    ROLES,
    GraphConfig,
    launch_args,
    launch_package_path,
    launch_package_search_path,
    node_command,
    node_params,
    with_updates,
)
from ballcatch.ros.steps import latency_summary

#: How many times a graph restarts an RViz that died on its own while the graph started.
MAX_RVIZ_RESTARTS = 1


class GraphError(RuntimeError):
    """The graph did not come up, or a throw did not finish."""


@dataclass
class ThrowOutcome:
    """One throw on the live graph: the monitor's ``result`` (dict), the throw's ``truth``
    (dict: t_release_ns, t_end, p0, v), the arm's joint states during it: ``t`` ``(T,)``
    s since release, ``q`` ``(T, 3)`` rad, ``qd`` ``(T, 3)`` rad/s, and the latency records."""

    result: dict
    truth: dict
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    latencies: list[dict] = field(default_factory=list)

    def q_at(self, t_rel: np.ndarray) -> np.ndarray:
        """Joints ``(K, 3)`` at times ``t_rel`` ``(K,)`` s since release (linear between states)."""
        t = np.asarray(t_rel, float)
        return np.stack([np.interp(t, self.t, self.q[:, j]) for j in range(3)], axis=-1)


class _Collector:
    """The in-process node's subscriptions (thread-safe buffers)."""

    def __init__(self, arm_node: str) -> None:
        import rospy
        from sensor_msgs.msg import JointState
        from std_msgs.msg import String

        from ballcatch.ros.topics import (
            CATCH_RESULT,
            JOINT_STATES,
            LATENCY,
            STATUS,
            THROW_REQUEST,
            THROW_TRUTH,
        )

        self.arm_node = arm_node
        self.lock = threading.Condition()
        self.status: dict[str, dict] = {}
        self.results: dict[int, dict] = {}
        self.truths: dict[int, dict] = {}
        self.latencies: list[dict] = []
        self.states: list[tuple[float, list, list]] = []
        self.foreign_states = 0
        self.pub_request = rospy.Publisher(THROW_REQUEST, String, queue_size=10)
        self._subs = [
            rospy.Subscriber(STATUS, String, self._on_status, queue_size=100),
            rospy.Subscriber(CATCH_RESULT, String, self._on_result, queue_size=20),
            rospy.Subscriber(THROW_TRUTH, String, self._on_truth, queue_size=20),
            rospy.Subscriber(LATENCY, String, self._on_latency, queue_size=1000,
                             tcp_nodelay=True),
            rospy.Subscriber(JOINT_STATES, JointState, self._on_state, queue_size=1000,
                             tcp_nodelay=True),
        ]

    def close(self) -> None:
        for s in self._subs:
            s.unregister()
        self.pub_request.unregister()

    def _on_status(self, msg) -> None:
        try:
            d = json.loads(msg.data)
            role = str(d["role"])
        except (ValueError, KeyError, TypeError):
            return
        with self.lock:
            self.status[role] = d
            self.lock.notify_all()

    @staticmethod
    def _by_id(msg) -> tuple[int, dict] | None:
        """A JSON message with an integer ``id``, or None for garbage."""
        try:
            d = json.loads(msg.data)
            return int(d["id"]), d
        except (ValueError, KeyError, TypeError):
            return None

    def _on_result(self, msg) -> None:
        got = self._by_id(msg)
        if got is not None:
            with self.lock:
                self.results[got[0]] = got[1]
                self.lock.notify_all()

    def _on_truth(self, msg) -> None:
        got = self._by_id(msg)
        if got is not None:
            with self.lock:
                self.truths[got[0]] = got[1]

    def _on_latency(self, msg) -> None:
        try:
            d = json.loads(msg.data)
            if not isinstance(d, dict):
                return
            d["stamp_ns"] = int(d["stamp_ns"])
        except (ValueError, KeyError, TypeError):
            return  # not a node's report
        with self.lock:
            self.latencies.append(d)

    def _on_state(self, msg) -> None:
        from ballcatch.ros.nodes.common import catching

        caller = getattr(msg, "_connection_header", {}).get("callerid", "")
        q, qd = catching(msg, "position"), catching(msg, "velocity")
        with self.lock:
            if caller != self.arm_node or q is None:
                self.foreign_states += 1
                return
            self.states.append((msg.header.stamp.secs * 1_000_000_000 + msg.header.stamp.nsecs,
                                q.tolist(), (qd if qd is not None else np.zeros(3)).tolist()))

    def wait(self, predicate, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        with self.lock:
            while not predicate():
                left = deadline - time.monotonic()
                if left <= 0:
                    return False
                self.lock.wait(min(left, 0.1))
        return True


class LiveGraph:
    """The node graph of ``cfg`` for the lifetime of a ``with`` block.

    ``workdir``: logs (``<role>.log``) and, when no master answers at
    ``ROS_MASTER_URI``, the own roscore's ROS_HOME (on a free port).
    ``launch``: start the nodes through roslaunch instead of one by one.
    """

    def __init__(self, cfg: GraphConfig, workdir: str | Path, *, launch: bool = False,
                 ready_timeout: float = READY_TIMEOUT) -> None:
        self.cfg = cfg
        self.workdir = Path(workdir)
        self.launch = launch
        self.ready_timeout = ready_timeout
        self.core: processes.RosCore | None = None
        self.env: dict[str, str] = {}
        self.procs: dict[str, subprocess.Popen] = {}
        self.extra: dict[str, subprocess.Popen] = {}
        self._rviz_starts = 0
        self.collector: _Collector | None = None
        self._next_id = int(time.time() * 1000) % 1_000_000_000
        self._saved_sim_time: object = None

    # ------------------------------------------------------------------ life cycle
    def __enter__(self) -> LiveGraph:
        try:
            self._start()
        except BaseException:
            self.__exit__(None, None, None)
            raise
        return self

    def _start(self) -> None:
        self.workdir.mkdir(parents=True, exist_ok=True)
        import rospy

        if rospy.core.is_initialized():
            import rosgraph

            uri = rosgraph.get_master_uri()
            if not processes.master_online(uri):
                raise GraphError(
                    f"this process's rospy node belongs to the master {uri}, which is gone "
                    "(rospy allows one node per process): start a roscore for several graphs "
                    "in one process, or run one graph with its own roscore per process")
        uri = os.environ.get("ROS_MASTER_URI", "")
        if uri and processes.master_online(uri):
            self.env = processes.ros_env(uri, os.environ.get("ROS_HOME", str(self.workdir)))
        else:
            self.core = processes.RosCore(self.workdir / "ros_home").__enter__()
            self.env = dict(self.core.env)
        self.master_uri = self.env["ROS_MASTER_URI"]
        self._init_rospy()
        import rospy

        from ballcatch.ros.robot_description import cyton_urdf
        from ballcatch.ros.topics import ROBOT_DESCRIPTION

        self._saved_sim_time = rospy.get_param("/use_sim_time", None)
        processes.set_param(self.master_uri, "/use_sim_time", bool(self.cfg.clock))
        processes.set_param(self.master_uri, ROBOT_DESCRIPTION, cyton_urdf())
        self.collector = _Collector("/planning")
        if self.launch:
            self._start_launch()
        else:
            for role in self.cfg.roles:
                self.start_node(role)
        if self.cfg.robot_state_publisher and not self.launch:  # the launch files start one
            self.extra["robot_state_publisher"] = processes.start(
                processes.robot_state_publisher_cmd(), self.env,
                self.workdir / "robot_state_publisher.log")
        if self.cfg.rviz:
            self._start_rviz()
        self.wait_ready()

    def _start_rviz(self) -> None:
        n = self._rviz_starts
        log = self.workdir / ("rviz.log" if n == 0 else f"rviz.{n}.log")
        self.extra["rviz"] = processes.start(
            processes.rviz_cmd(processes.rviz_config_path()), self.env, log)
        self._rviz_starts += 1

    def _revive_viewer(self) -> bool:
        """Restart RViz once if it died on its own while the graph waits for its nodes (at
        startup, after a node restart): it is a viewer, and under Xvfb with software OpenGL
        it has been seen to segfault (exit -11) at startup about once in 30 graph starts.
        A second death is reported (GraphError). Returns whether it was restarted."""
        proc = self.extra.get("rviz")
        if proc is None or proc.poll() is None or self._rviz_starts > MAX_RVIZ_RESTARTS:
            return False
        if any(name != "rviz" for name in self.dead()):
            return False
        processes.stop(self.extra.pop("rviz"))
        self._start_rviz()
        return True

    def _init_rospy(self) -> None:
        import rospy

        if rospy.core.is_initialized():
            return
        for k in ("ROS_MASTER_URI", "ROS_IP", "ROS_HOME", "ROS_LOG_DIR"):
            os.environ[k] = self.env[k]
        os.environ.pop("ROS_HOSTNAME", None)
        rospy.init_node("ballcatch_runner", anonymous=True, disable_signals=True)

    def _start_launch(self) -> None:
        pkg = launch_package_path()
        env = dict(self.env, ROS_PACKAGE_PATH=launch_package_search_path(),
                   BALLCATCH_PYTHON=sys.executable)
        file = "prospective.launch" if self.cfg.target_kind == "velocity" \
            else "predictive.launch"
        args = launch_args(self.cfg)
        cmd = ["roslaunch", "--wait", str(pkg / file), *[f"{k}:={v}" for k, v in args.items()]]
        self.extra["roslaunch"] = processes.start(cmd, env, self.workdir / "roslaunch.log")

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        for name in list(self.extra)[::-1]:
            processes.stop(self.extra.pop(name))
        for role in list(self.procs)[::-1]:
            processes.stop(self.procs.pop(role))
        if self.collector is not None:
            self.collector.close()
            self.collector = None
        if self.core is not None:
            self.core.__exit__(None, None, None)
            self.core = None
        elif self.master_uri_if_any():
            try:
                value = False if self._saved_sim_time is None else self._saved_sim_time
                processes.set_param(self.master_uri, "/use_sim_time", value)
            except (OSError, processes.RosProcessError):
                pass

    def master_uri_if_any(self) -> bool:
        return bool(getattr(self, "master_uri", ""))

    # ------------------------------------------------------------------ nodes
    def start_node(self, role: str) -> subprocess.Popen:
        params = node_params(self.cfg)[role]
        proc = processes.start(node_command(role, params), self.env, self.workdir / f"{role}.log")
        self.procs[role] = proc
        return proc

    def kill_node(self, role: str, sig: int = signal.SIGKILL) -> None:
        """Kill a node (its own process group, by id) and reap it."""
        proc = self.procs.pop(role)
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            pass
        try:
            proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            processes.stop(proc)

    def restart_node(self, role: str, wait: bool = True) -> None:
        if role in self.procs:
            self.kill_node(role)
        proc = self.start_node(role)
        if wait:
            self.wait_ready(pids={role: proc.pid})

    def pids(self) -> dict[str, int]:
        return {r: p.pid for r, p in self.procs.items()} | {n: p.pid for n, p in self.extra.items()}

    def dead(self) -> dict[str, int]:
        """Nodes that exited on their own: ``{role: return code}``."""
        out = {r: p.poll() for r, p in self.procs.items() if p.poll() is not None}
        out.update({n: p.poll() for n, p in self.extra.items() if p.poll() is not None})
        return out

    def _edges_ok(self, pids: dict[str, int] | None) -> bool:
        st = self.collector.status  # under the collector's lock
        cfg = self.cfg
        need = {r: {} for r in cfg.roles}
        cam = cfg.source == "camera"
        need["ball_source"] = {"rgb": 1, "cloud": 1} if cam else {"ball": 1}
        if cam:
            need["vision"] = {"ball": 1}
        # the IK node listens to what the strategy's targets are: points or joint goals
        need["estimation"] = {"joint_goal": 1} if cfg.target_kind == "joints" \
            else {"catch_point": 1}
        need["ik"] = {"command": 1} if cfg.motion == "velocity" else {"goal": 1}
        # estimation, ik, catch_monitor, ball_source, this process (+ robot_state_publisher)
        need["planning"] = {"joint_states": 5 + int(cfg.robot_state_publisher)}
        need["catch_monitor"] = {"catch_result": 1}
        for role, want in need.items():
            s = st.get(role)
            if s is None:
                return False
            if pids and role in pids and s.get("pid") != pids[role]:
                return False
            if pids is None and role in self.procs and s.get("pid") != self.procs[role].pid:
                return False
            conn = s.get("connections", {})
            if any(conn.get(k, 0) < n for k, n in want.items()):
                return False
        return self.collector.pub_request.get_num_connections() > 0

    def wait_ready(self, timeout: float | None = None, pids: dict[str, int] | None = None) -> None:
        """Wait until every node's heartbeat shows its outputs connected."""
        timeout = self.ready_timeout if timeout is None else timeout
        deadline = time.monotonic() + timeout
        while True:
            ok = self.collector.wait(lambda: self._edges_ok(pids) or bool(self.dead()),
                                     max(deadline - time.monotonic(), 0.0))
            if not self._revive_viewer():
                break
        if self.dead():
            raise GraphError(f"nodes exited: {self.dead()}; logs in {self.workdir}\n"
                             + self.log_tail())
        if not ok:
            beats = {r: s.get("connections") for r, s in self.collector.status.items()}
            raise GraphError(f"graph not ready after {timeout:g} s; heartbeats: {beats}; "
                             f"logs in {self.workdir}\n" + self.log_tail())

    def log_tail(self, chars: int = 1500) -> str:
        out = []
        for log in sorted(self.workdir.glob("*.log")):
            text = log.read_text(errors="replace")
            if text.strip():
                out.append(f"--- {log.name}\n{text[-chars:]}")
        return "\n".join(out)

    # ------------------------------------------------------------------ throws
    def request(self, p0, v, *, seed: int = 0, noise: float = 0.0, drop: float = 0.0,
                q0=None) -> int:
        """Send a throw request; returns its id."""
        from std_msgs.msg import String

        from ballcatch.ros.steps import ThrowRequest

        self._next_id += 1
        req = ThrowRequest(p0=np.asarray(p0, float), v=np.asarray(v, float),
                           throw_id=self._next_id, seed=seed, noise=noise, drop=drop,
                           q0=None if q0 is None else np.asarray(q0, float))
        self.collector.pub_request.publish(String(data=req.to_json()))
        return req.throw_id

    def wait_result(self, throw_id: int, timeout: float = 60.0) -> ThrowOutcome:
        c = self.collector
        if not c.wait(lambda: throw_id in c.results, timeout):
            raise GraphError(f"no catch result for throw {throw_id} within {timeout:g} s; "
                             f"dead nodes: {self.dead()}\n" + self.log_tail())
        with c.lock:
            result = dict(c.results[throw_id])
            truth = dict(c.truths.get(throw_id, {}))
            states = list(c.states)
            lat = list(c.latencies)
        if "t_release_ns" not in truth:
            raise GraphError(f"no throw truth received for throw {throw_id}")
        t0 = int(truth["t_release_ns"])
        t1 = t0 + int(round(float(truth["t_end"]) * 1e9))
        # the result may overtake the last joint states and reports (other connections)
        c.wait(lambda: bool(c.states) and c.states[-1][0] >= t1, 10.0)
        from ballcatch.ros.steps import throw_frames

        steps = throw_frames(truth["p0"], truth["v"], self.cfg.rate).steps
        last = t0 + int(steps[-1]) * 1_000_000
        first_role = "vision" if self.cfg.source == "camera" else "estimation"
        c.wait(lambda: any(r.get("role") == first_role and r.get("stamp_ns", 0) >= last
                           for r in c.latencies[-50:]), 5.0)
        with c.lock:
            states = list(c.states)
            lat = list(c.latencies)
        margin = 200_000_000
        rows = [s for s in states if t0 - margin <= s[0] <= t1 + margin]
        t = np.array([(r[0] - t0) * 1e-9 for r in rows])
        q = np.array([r[1] for r in rows]).reshape(-1, 3)
        qd = np.array([r[2] for r in rows]).reshape(-1, 3)
        lo, hi = t0 - 10_000_000, t1 + 10_000_000
        lat = [r for r in lat if lo <= int(r.get("stamp_ns", -1)) <= hi]
        return ThrowOutcome(result=result, truth=truth, t=t, q=q, qd=qd, latencies=lat)

    def throw(self, p0, v, *, seed: int = 0, noise: float = 0.0, drop: float = 0.0, q0=None,
              timeout: float = 60.0) -> ThrowOutcome:
        """Throw and wait for the catch monitor's result."""
        return self.wait_result(self.request(p0, v, seed=seed, noise=noise, drop=drop, q0=q0),
                                timeout)

    def latency_summary(self) -> dict[str, dict]:
        with self.collector.lock:
            return latency_summary(self.collector.latencies)

    def arm_states(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Every joint state of the arm received so far: stamps ``(T,)`` int ns, ``q (T, 3)``,
        ``qd (T, 3)``."""
        with self.collector.lock:
            rows = list(self.collector.states)
        return (np.array([r[0] for r in rows], dtype=np.int64),
                np.array([r[1] for r in rows]).reshape(-1, 3),
                np.array([r[2] for r in rows]).reshape(-1, 3))
