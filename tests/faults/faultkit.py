"""Fault-suite helpers (imported by the tests as ``faultkit``): malformed bag variants built
from real and written bags, subprocess runs of the CLI, process-tree checks by pid."""

from __future__ import annotations

import os
import shutil
import sqlite3
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
SRC = REPO / "src"


def shared_data() -> Path:
    env = os.environ.get("BALLCATCH_SHARED_DATA")
    candidates = [Path(env)] if env else [REPO.parent / "shared" / "data",
                                          REPO.parents[1] / "shared" / "data"]
    for c in candidates:
        if (c / "realsense_throws").is_dir():
            return c / "realsense_throws"
    pytest.fail(f"real ROS 2 bags not found under {candidates} (set BALLCATCH_SHARED_DATA to "
                "the folder holding realsense_throws/)")


def cli_env(**extra: str) -> dict[str, str]:
    """The environment for ``python -m ballcatch`` from this tree's sources."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(SRC) + os.pathsep + env.get("PYTHONPATH", "")
    env.update(extra)
    return env


def run_cli(*args: str, timeout: float = 120.0, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "ballcatch", *args], capture_output=True,
                          text=True, env=kw.pop("env", None) or cli_env(), timeout=timeout, **kw)


def assert_one_line_error(r: subprocess.CompletedProcess, *needles: str) -> str:
    """Exit code 2, exactly one line on stderr, no traceback; the line contains ``needles``."""
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert "Traceback" not in r.stderr and len(lines) == 1, r.stderr[-2000:]
    for n in needles:
        assert n in lines[0], (n, lines[0])
    return lines[0]


# ----------------------------------------------------------------------------- bag variants


def write_small_bags(folder: Path) -> dict[str, Path]:
    """A ROS 1 bag and a ROS 2 MCAP bag holding 40 PointStamped and 40 JointState messages."""
    from ballcatch.io.bags import BagFormat, BagWriter

    folder.mkdir(parents=True, exist_ok=True)
    t = 1_700_000_000.0 + np.arange(40) / 30.0
    p = np.c_[np.linspace(0, 1, 40), np.linspace(4, 0, 40), 1 + np.sin(np.linspace(0, 3, 40))]
    out = {}
    for name, fmt in (("ros1.bag", BagFormat.ROS1), ("mcap", BagFormat.ROS2_MCAP)):
        with BagWriter(folder / name, fmt) as bag:
            bag.write_points("/ballCord", t, p)
            bag.write_joint_states("/joint_states", t, ["a", "b", "c"], np.zeros((40, 3)))
        out[name] = folder / name
    return out


def _copy_ros2(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    for f in dst.rglob("*"):
        f.chmod(0o644)
    dst.chmod(0o755)
    return dst


def _db3(bag: Path) -> Path:
    return next(bag.glob("*.db3"))


def _mcap(bag: Path) -> Path:
    return next(bag.glob("*.mcap"))


def _mutate(path: Path, fn: Callable[[bytes], bytes]) -> None:
    path.write_bytes(fn(path.read_bytes()))


def _corrupt_middle(b: bytes) -> bytes:
    rng = np.random.default_rng(17)
    a = np.frombuffer(b, np.uint8).copy()
    lo, hi = len(a) // 4, 3 * len(a) // 4
    idx = rng.integers(lo, hi, size=max(64, len(a) // 20))
    a[idx] = rng.integers(0, 256, size=idx.size)
    return a.tobytes()


def _huge_ros1_lengths(b: bytes) -> bytes:
    """Every record header length after the file header set to 0x7fffffff."""
    a = bytearray(b)
    start = len(b"#ROSBAG V2.0\n")
    a[start:start + 4] = (0x7FFFFFF0).to_bytes(4, "little")
    return bytes(a)


def _retype(bag: Path, new_type: str) -> None:
    """Declare the ball topic's type as ``new_type`` in metadata and in the db3."""
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace("geometry_msgs/msg/PoseStamped", new_type))
    with sqlite3.connect(_db3(bag)) as db:
        db.execute("UPDATE topics SET type=? WHERE type='geometry_msgs/msg/PoseStamped'",
                   (new_type,))


def _truncate_payloads(bag: Path) -> None:
    with sqlite3.connect(_db3(bag)) as db:
        db.execute("UPDATE messages SET data=substr(data, 1, 20)")


def _huge_string_lengths(bag: Path) -> None:
    """The frame_id's CDR length field (after the 4-byte encapsulation and the 8-byte stamp)
    set to 0x7fffffff in every message."""
    with sqlite3.connect(_db3(bag)) as db:
        rows = db.execute("SELECT id, data FROM messages").fetchall()
        for i, data in rows:
            d = bytearray(data)
            d[12:16] = (0x7FFFFFFF).to_bytes(4, "little")
            db.execute("UPDATE messages SET data=? WHERE id=?", (bytes(d), i))


def make_bag_variants(real_bag: Path, folder: Path) -> dict[str, Path]:
    """The malformed bags of issue 17 item 4 (and a few more): {name: path}."""
    small = write_small_bags(folder / "good")
    v: dict[str, Path] = {}

    def ros1(name: str, fn) -> None:
        v[name] = folder / f"{name}.bag"
        v[name].write_bytes(fn(small["ros1.bag"].read_bytes()))

    def ros2(name: str, fn, src: Path = real_bag) -> None:
        v[name] = _copy_ros2(src, folder / name)
        fn(v[name])

    ros1("ros1-empty", lambda b: b"")
    ros1("ros1-magic-only", lambda b: b[:13])
    ros1("ros1-truncated-header", lambda b: b[:40])
    ros1("ros1-truncated-half", lambda b: b[: len(b) // 2])
    ros1("ros1-truncated-end", lambda b: b[:-30])
    ros1("ros1-corrupted", _corrupt_middle)
    ros1("ros1-huge-length", _huge_ros1_lengths)
    ros1("ros1-wrong-magic", lambda b: b"#ROSBAG V9.9\n" + b[13:])
    ros1("ros1-text", lambda b: b"this is not a bag\n" * 100)
    ros2("db3-missing", lambda d: _db3(d).unlink())
    ros2("db3-empty", lambda d: _db3(d).write_bytes(b""))
    ros2("db3-truncated", lambda d: _mutate(_db3(d), lambda b: b[: len(b) // 3]))
    ros2("db3-corrupted", lambda d: _mutate(_db3(d), _corrupt_middle))
    ros2("db3-not-sqlite", lambda d: _db3(d).write_bytes(os.urandom(4096)))
    ros2("metadata-garbage", lambda d: (d / "metadata.yaml").write_text("{garbage"))
    ros2("metadata-empty", lambda d: (d / "metadata.yaml").write_text(""))
    ros2("metadata-binary", lambda d: (d / "metadata.yaml").write_bytes(os.urandom(512)))
    ros2("metadata-no-topics", lambda d: (d / "metadata.yaml").write_text(
        "rosbag2_bagfile_information:\n  version: 5\n  storage_identifier: sqlite3\n"))
    ros2("metadata-version-99", lambda d: _mutate(
        d / "metadata.yaml", lambda b: b.replace(b"version: 5", b"version: 99")))
    ros2("metadata-unknown-storage", lambda d: _mutate(
        d / "metadata.yaml", lambda b: b.replace(b"sqlite3", b"leveldb")))
    ros2("type-mismatch-point", lambda d: _retype(d, "geometry_msgs/msg/PointStamped"))
    ros2("type-mismatch-jointstate", lambda d: _retype(d, "sensor_msgs/msg/JointState"))
    ros2("type-unknown", lambda d: _retype(d, "nobody_msgs/msg/Nothing"))
    ros2("payload-truncated", _truncate_payloads)
    ros2("payload-huge-string", _huge_string_lengths)
    ros2("mcap-truncated", lambda d: _mutate(_mcap(d), lambda b: b[: len(b) // 2]),
         small["mcap"])
    ros2("mcap-corrupted", lambda d: _mutate(_mcap(d), _corrupt_middle), small["mcap"])
    ros2("mcap-empty", lambda d: _mcap(d).write_bytes(b""), small["mcap"])
    return v


# ----------------------------------------------------------------------------- process trees


def _stat(pid: int) -> list[str] | None:
    """Fields of /proc/PID/stat after the command name (state first), or None if gone."""
    try:
        text = Path(f"/proc/{pid}/stat").read_text(errors="replace")
    except OSError:
        return None
    return text[text.rfind(")") + 2:].split()


def alive(pids: dict[int, str]) -> dict[int, str]:
    """The processes of ``{pid: start time}`` still running (not zombies, not reused pids)."""
    out = {}
    for pid, start in pids.items():
        f = _stat(pid)
        if f is not None and f[0] not in ("Z", "X") and f[19] == start:
            out[pid] = start
    return out


def cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode().strip()
    except OSError:
        return "?"


def process_tree(root: int) -> dict[int, str]:
    """Every live descendant of ``root``: ``{pid: start time}`` (by parent pid, from /proc)."""
    kids: dict[int, list[int]] = {}
    for d in Path("/proc").iterdir():
        if d.name.isdigit():
            f = _stat(int(d.name))
            if f is not None and f[0] not in ("Z", "X"):
                kids.setdefault(int(f[1]), []).append(int(d.name))
    out: dict[int, str] = {}
    todo = [root]
    while todo:
        for c in kids.get(todo.pop(), []):
            f = _stat(c)
            if f is not None and c not in out:
                out[c] = f[19]
                todo.append(c)
    return out


def wait_for_tree(proc: subprocess.Popen, predicate, timeout: float) -> dict[int, str]:
    """Poll ``proc``'s tree until ``predicate({pid: cmdline})`` holds; the tree then."""
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.communicate(timeout=10)[1][-3000:]
        tree = process_tree(proc.pid)
        if predicate({p: cmdline(p) for p in tree}):
            return tree
        time.sleep(0.2)
    raise AssertionError(f"tree of {proc.pid} never matched: "
                         f"{[cmdline(p) for p in process_tree(proc.pid)]}")


def survivors_after(proc: subprocess.Popen, tree: dict[int, str], sig: int,
                    within: float = 5.0) -> tuple[dict[int, str], float]:
    """Send ``sig`` to ``proc``; wait up to ``within`` s for it and all of ``tree`` to go.
    Returns the survivors (with command lines) and the time everything took."""
    import time

    t0 = time.monotonic()
    proc.send_signal(sig)
    everyone = dict(tree)
    everyone[proc.pid] = _stat(proc.pid)[19] if _stat(proc.pid) else ""
    while time.monotonic() - t0 < within:
        proc.poll()
        if not alive(everyone):
            break
        time.sleep(0.05)
    took = time.monotonic() - t0
    left = {p: f"[{describe(p)}] {cmdline(p)}" for p in alive(everyone)}
    return left, took


def describe(pid: int) -> str:
    """A live process's state letter and kernel wait channel (why a survivor is stuck)."""
    f = _stat(pid)
    try:
        wchan = Path(f"/proc/{pid}/wchan").read_text().strip() or "-"
    except OSError:
        wchan = "?"
    return f"{f[0] if f else '?'} {wchan}"
