"""The offline pipeline over recorded bags (no ROS): ball points -> throws -> our frame ->
estimator, strategy, controller and arm at every sample -> a report and an output bag.

Input: a ROS 1 or ROS 2 bag (:mod:`ballcatch.io.bags`) holding ball points
(``geometry_msgs/PointStamped`` or ``PoseStamped``: ``/ballCord``, the real
RealSense recordings' ``/kinova/ball/init_pose``, or ``topic=``) or camera
frames (``sensor_msgs/Image`` + organised ``PointCloud2``, detected with
:mod:`ballcatch.perception`'s detectors).

Per bag:

1. :func:`ballcatch.io.throws_from_bags.segment_stream` cuts the stream into
   throws (sequential RANSAC on free quadratics) and rejects outliers.
2. Each throw is brought into our convention (SPEC §2: gravity along -z, the
   thrower on +y): a proper rotation that is a signed permutation of the axes
   maps the segment's detected gravity direction to -z and, of the four such
   rotations, the one that turns the flight's horizontal direction closest to
   -y (identity when gravity is already -z). The origin is kept (the recording
   robot's base) unless ``offset`` moves it. The rotation is reported per throw.
3. Prediction residuals: the estimator fitted on the first half of the throw's
   kept samples predicts the second half; per sample the 3-D error (m).
4. The frame pipeline (:mod:`ballcatch.pipeline`, the same call as the simulator's) at
   the sample instants: estimator update, strategy target, velocity control
   (the configured controller; the joint-space command when the strategy gives a
   joint goal), the command held until the next sample or ``command_timeout`` s
   (then the arm holds), positions clamped. The arm starts at ``q0`` for each
   throw. Fed the simulator's own frames it reproduces its joint commands.

Output bag (optional, ROS 1 ``.bag`` or ROS 2): ``/ballCord`` (the throws' kept
samples, our frame, PointStamped), ``/catch_point`` (PoseStamped, where the
strategy has one), ``/prediction`` (PointStamped: the position predicted for
each next sample from the samples before it) and ``/joint_states`` (the 7
Cyton joints at every sample), all stamped with the input's header stamps.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ballcatch.control.velocity import integrate
from ballcatch.estimation.flights import fit_flight
from ballcatch.io.bags import (
    POINT_TYPES,
    POSE_STAMPED,
    BagFormat,
    BagWriter,
    bag_topics,
    read_points,
)
from ballcatch.io.throws_from_bags import Segmentation, SegmentationParams, segment_stream
from ballcatch.pipeline import CommandKind, Component, PipelineConfig, initial, on_frame
from ballcatch.robot.arm import STANDARD_POSE, to_cyton_joints
from ballcatch.sim.motion import PlannerMotion

IMAGE = "sensor_msgs/msg/Image"
CLOUD = "sensor_msgs/msg/PointCloud2"
#: The Cyton's 7 joint names (as in the URDF, ballcatch.ros.robot_description).
JOINT_NAMES = ("shoulder_roll", "shoulder_pitch", "shoulder_yaw", "elbow_pitch", "wrist_yaw",
               "wrist_pitch", "wrist_roll")


@dataclass(frozen=True)
class ReplayParams:
    """What the offline pipeline runs: ``pipeline`` (estimator, strategy with its
    parameters, controller, motion, arm, and the clock whose rate the strategy is tuned
    for: the control law's dt = 1/rate; :class:`~ballcatch.pipeline.PipelineConfig`), the
    start pose ``q0`` ``(3,)`` rad, the command timeout (s), the segmentation thresholds,
    ``frame`` (``auto``: rotate each throw into our convention; ``as-is``: the bag is in our
    frame already), ``offset`` ``(3,)`` m added after the rotation (where the recording's
    origin is in our frame), the detector for camera topics and the camera pose
    ``cam2world`` ``(4, 4)`` (None: the default Kinect pose)."""

    pipeline: PipelineConfig = field(default_factory=PipelineConfig)
    q0: tuple[float, ...] = tuple(float(x) for x in STANDARD_POSE)
    command_timeout: float = 0.1
    segmentation: SegmentationParams = field(default_factory=SegmentationParams)
    frame: str = "auto"
    offset: tuple[float, ...] = (0.0, 0.0, 0.0)
    detector: str = "fused"
    cam2world: tuple | None = None

    def __post_init__(self) -> None:
        if len(self.offset) != 3 or not all(math.isfinite(x) for x in self.offset):
            raise ValueError(f"offset must be 3 finite numbers (m), got {self.offset!r}")
        if self.frame not in ("auto", "as-is"):
            raise ValueError(f"frame must be 'auto' or 'as-is', got {self.frame!r}")
        v = self.command_timeout
        if not (math.isfinite(v) and v > 0):
            raise ValueError(f"command_timeout must be > 0, got {v!r}")


@dataclass(frozen=True)
class Residuals:
    """Errors (m) of the prediction fitted on the first ``n_fit`` samples at the times of
    the other ``n_test`` samples, ``horizon`` s ahead at most."""

    n_fit: int
    n_test: int
    median: float
    rms: float
    max: float
    horizon: float


@dataclass(frozen=True)
class ThrowReplay:
    """One throw of a bag. Times: ``t0`` the first kept sample's stamp (s), ``duration`` s.
    ``gravity``: detected direction in the bag's frame (e.g. ``+z``); ``rotation``
    ``(3, 3)``: bag frame -> ours. ``catch_points``: samples with a catch point;
    ``moved``: samples the arm moved after; ``final_q`` ``(3,)`` rad."""

    index: int
    t0: float
    duration: float
    n_samples: int
    n_rejected: int
    gravity: str
    rotation: np.ndarray
    fit_rms: float
    ballistic_rms: float
    residuals: Residuals | None
    catch_points: int
    moved: int
    final_q: np.ndarray

    def as_dict(self) -> dict:
        r = self.residuals
        return {
            "index": self.index, "t0": self.t0, "duration_s": self.duration,
            "samples": self.n_samples, "rejected": self.n_rejected, "gravity": self.gravity,
            "rotation": self.rotation.tolist(), "fit_rms_m": self.fit_rms,
            "ballistic_rms_m": self.ballistic_rms,
            "residuals": None if r is None else {
                "n_fit": r.n_fit, "n_test": r.n_test, "median_m": r.median, "rms_m": r.rms,
                "max_m": r.max, "horizon_s": r.horizon},
            "catch_points": self.catch_points, "moved": self.moved,
            "final_q_rad": self.final_q.tolist(),
        }


@dataclass(frozen=True)
class BagReplay:
    """The replay of one bag: samples read, throws, samples rejected as outliers (in no
    segment), static and other segments, per-throw results; ``note`` when the bag has no
    usable stream (e.g. no messages)."""

    bag: str
    source: str
    topic: str
    n_samples: int
    n_outliers: int
    n_static: int
    n_other: int
    throws: tuple[ThrowReplay, ...]
    note: str = ""
    out: str | None = None

    @property
    def n_throws(self) -> int:
        return len(self.throws)

    def as_dict(self) -> dict:
        return {"bag": self.bag, "source": self.source, "topic": self.topic,
                "samples": self.n_samples, "throws": self.n_throws,
                "outliers": self.n_outliers, "static_segments": self.n_static,
                "other_segments": self.n_other, "note": self.note, "out": self.out,
                "per_throw": [t.as_dict() for t in self.throws]}


# --------------------------------------------------------------------------- frames


def _proper_signed_permutations() -> list[np.ndarray]:
    out = []
    for perm in itertools.permutations(range(3)):
        for signs in itertools.product((1.0, -1.0), repeat=3):
            m = np.zeros((3, 3))
            for row, (col, s) in enumerate(zip(perm, signs, strict=True)):
                m[row, col] = s
            if np.linalg.det(m) > 0:
                out.append(m)
    return out


_ROTATIONS = _proper_signed_permutations()  # the 24 rotations of the cube


def gravity_rotation(axis: int, sign: int, velocity: np.ndarray) -> np.ndarray:
    """Rotation ``(3, 3)`` (bag frame -> ours) taking gravity ``sign``·e_axis to -z.

    Identity when gravity is already -z; otherwise the signed permutation (one of
    four) that also turns ``velocity`` ``(3,)`` (m/s, bag frame)'s horizontal part
    closest to -y (the ball flies towards the robot).
    """
    g = np.zeros(3)
    g[axis] = float(sign)
    if axis == 2 and sign < 0:
        return np.eye(3)
    cands = [r for r in _ROTATIONS if np.allclose(r @ g, [0.0, 0.0, -1.0])]
    return max(cands, key=lambda r: -(r @ np.asarray(velocity, float))[1])


# --------------------------------------------------------------------------- residuals


def prediction_residuals(t: np.ndarray, positions: np.ndarray,
                         estimator: str | Component = "ls") -> Residuals | None:
    """Fit ``estimator`` (a registered name or a component with parameters) on the first half
    of the samples (t ``(M,)`` s, positions ``(M, 3)``
    m, our frame), predict the second half; None with fewer than 3 samples to fit."""
    m = t.shape[0]
    n_fit = m // 2
    if n_fit < 3 or m - n_fit < 1:
        return None
    est = Component.of(estimator)
    pred = fit_flight(t[:n_fit], positions[:n_fit], est.name, **est.kwargs())
    if not bool(pred.ok[0]):
        return None
    p = pred.positions(t[None, n_fit:])[0]
    err = np.linalg.norm(p - positions[n_fit:], axis=1)
    return Residuals(n_fit=n_fit, n_test=m - n_fit, median=float(np.median(err)),
                     rms=float(np.sqrt(np.mean(err**2))), max=float(err.max()),
                     horizon=float(t[-1] - t[n_fit - 1]))


# --------------------------------------------------------------------------- the chain


@dataclass(frozen=True, eq=False)
class ChainLog:
    """Per sample of one throw: joints ``q`` ``(M, 3)`` rad (at the sample, before its
    command) and the command ``qd`` ``(M, 3)`` rad/s; ``catch`` ``(M, 3)`` m and ``has_catch``
    ``(M,)``; ``prediction`` ``(M, 3)`` m: the position predicted for sample k from the
    samples before it, valid where ``has_prediction``; ``status`` ``(M,)``."""

    q: np.ndarray
    qd: np.ndarray
    catch: np.ndarray
    has_catch: np.ndarray
    prediction: np.ndarray
    has_prediction: np.ndarray
    status: np.ndarray


def run_chain(t: np.ndarray, positions: np.ndarray, params: ReplayParams) -> ChainLog:
    """The frame pipeline (:func:`ballcatch.pipeline.on_frame`, N = 1) at the sample instants
    ``t`` ``(M,)`` s (increasing) over ball points ``positions`` ``(M, 3)`` m (our frame).

    Velocity motion: the arm integrates each command until the next sample or until
    ``command_timeout`` s have passed (then it holds), joints clamped at their limits. A
    planner motion plays the planner towards the latest joint goal at the clock's physics
    step (:class:`ballcatch.sim.motion.PlannerMotion`, the simulator's).
    """
    cfg = params.pipeline
    q = np.asarray(params.q0, float)[None].copy()
    state = initial(cfg, 1, q)
    arm = _ReplayArm(cfg, q, params.command_timeout)
    m = t.shape[0]
    out = {k: np.zeros((m, 3)) for k in ("q", "qd", "catch", "prediction")}
    has_catch, has_pred = np.zeros(m, bool), np.zeros(m, bool)
    status = np.zeros(m, np.int8)
    for k in range(m):
        if k:
            arm.advance(float(t[k - 1]), float(t[k]))
        pred_prev = state.estimator.prediction()
        if bool(pred_prev.ok[0]):
            out["prediction"][k] = pred_prev.positions(t[k : k + 1])[0]
            has_pred[k] = True
        state, cmd = on_frame(state, float(t[k]), positions[k : k + 1], np.array([True]),
                              arm.q)
        status[k] = int(cmd.target.status[0])
        out["q"][k], out["qd"][k] = arm.q[0], arm.take(float(t[k]), cmd)[0]
        if bool(cmd.target.has_catch_point[0]):
            out["catch"][k] = cmd.target.catch_point[0]
            has_catch[k] = True
    return ChainLog(q=out["q"], qd=out["qd"], catch=out["catch"], has_catch=has_catch,
                    prediction=out["prediction"], has_prediction=has_pred, status=status)


class _ReplayArm:
    """The replay's simulated arm (one trial): velocity commands with a timeout, or a planner."""

    def __init__(self, cfg: PipelineConfig, q: np.ndarray, timeout: float):
        self.arm, self.step, self.timeout = cfg.arm, cfg.clock.step, timeout
        self.q, self.qd = q, np.zeros((1, 3))
        self.expiry = -math.inf
        self.planner = None if cfg.motion == "velocity" else \
            PlannerMotion(cfg.motion, cfg.arm, cfg.arm.max_speed[None], cfg.clock.step)
        self.goal, self.go = q.copy(), np.zeros(1, bool)
        self.qd_plan, self.qdd_plan = np.zeros((1, 3)), np.zeros((1, 3))

    def take(self, t: float, cmd) -> np.ndarray:
        """Apply this sample's command; returns the joint velocity logged for it (rad/s)."""
        if self.planner is not None:
            self.goal, self.go = cmd.q_goal, cmd.kind == CommandKind.GOAL
            return self.qd_plan
        self.qd = cmd.qd
        if cmd.kind[0] == CommandKind.VELOCITY:
            self.expiry = t + self.timeout
        return self.qd

    def advance(self, t0: float, t1: float) -> None:
        if self.planner is None:
            self.q = integrate(self.arm, self.q, self.qd, max(0.0, min(t1, self.expiry) - t0))
            return
        steps = int(round((t1 - t0) / self.step))
        if steps > 0:
            path, self.qd_plan, self.qdd_plan = self.planner.run(
                self.q, self.qd_plan, self.qdd_plan, self.goal, self.go, steps)
            self.q = path[-1][None] if path[-1].ndim == 1 else path[-1]


# --------------------------------------------------------------------------- bags


def _camera_topics(topics: dict) -> tuple[str, str] | None:
    images = sorted(n for n, (mt, c) in topics.items() if mt == IMAGE and c)
    clouds = sorted(n for n, (mt, c) in topics.items() if mt == CLOUD and c)
    return (images[0], clouds[0]) if images and clouds else None


def read_camera_points(path: str | Path, image_topic: str, cloud_topic: str,
                       params: ReplayParams) -> tuple[np.ndarray, np.ndarray]:
    """Detect the ball in a bag's camera frames (image and cloud with equal stamps):
    ``(stamp_ns (N,), positions (N, 3) m world)`` of the frames with a detection."""
    from rosbags.rosbag1 import Reader as Ros1Reader
    from rosbags.rosbag2 import Reader as Ros2Reader
    from rosbags.typesys import Stores, get_typestore

    from ballcatch.io.bags import detect_format
    from ballcatch.io.rgbd_msgs import cloud_depth, cloud_to_xyz, image_to_bgr
    from ballcatch.perception.camera import KINECT_V1, Camera, check_rigid, default_cam2world
    from ballcatch.perception.camera_loop import locate_ball
    from ballcatch.perception.detectors import make_detector

    fmt = detect_format(path)
    types = get_typestore(Stores.ROS2_HUMBLE if fmt.is_ros2 else Stores.ROS1_NOETIC)
    decode = types.deserialize_cdr if fmt.is_ros2 else types.deserialize_ros1
    reader = Ros2Reader(Path(path)) if fmt.is_ros2 else Ros1Reader(Path(path))
    pose = default_cam2world() if params.cam2world is None else \
        check_rigid(np.asarray(params.cam2world, float), "cam2world")
    detector = make_detector(params.detector)
    images: dict[int, Any] = {}
    clouds: dict[int, Any] = {}
    stamps, points = [], []
    cameras: dict[tuple[int, int], Camera] = {}
    with reader:
        conns = [c for c in reader.connections if c.topic in (image_topic, cloud_topic)]
        for conn, _, raw in reader.messages(connections=conns):
            msg: Any = decode(raw, conn.msgtype)
            ns = int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)
            (images if conn.topic == image_topic else clouds)[ns] = msg
            if ns not in images or ns not in clouds:
                continue
            img, cloud = images.pop(ns), clouds.pop(ns)
            bgr = image_to_bgr(img.encoding, img.height, img.width, img.step, img.data)
            xyz = cloud_to_xyz(cloud.height, cloud.width, cloud.fields, cloud.point_step,
                               cloud.row_step, cloud.data, cloud.is_bigendian)
            cam = cameras.get(bgr.shape[:2])
            if cam is None:
                cam = cameras[bgr.shape[:2]] = Camera(KINECT_V1.scaled(img.width / 640.0), pose)
            p, _ = locate_ball(bgr, cloud_depth(xyz), cam, detector)
            if p is not None:
                stamps.append(ns)
                points.append(p)
    return np.asarray(stamps, np.int64), np.asarray(points, float).reshape(-1, 3)


def output_format(out: str | Path, fmt: str | None = None) -> BagFormat:
    """The output bag's format: ``fmt`` if given, else ROS 1 for ``.bag``, else ROS 2 sqlite3."""
    if fmt is not None:
        return BagFormat(fmt)
    return BagFormat.ROS1 if str(out).endswith(".bag") else BagFormat.ROS2_SQLITE3


def replay_stream(stamp_ns: np.ndarray, positions: np.ndarray, params: ReplayParams | None = None,
                  ) -> tuple[tuple[ThrowReplay, ...], dict, Segmentation]:
    """Segment a ball-point stream (stamps ``(N,)`` int ns, positions ``(N, 3)`` m, bag frame)
    and replay every throw. Returns the throws, the arrays for an output bag (ns stamps),
    and the segmentation."""
    params = params or ReplayParams()
    stamp_ns = np.asarray(stamp_ns, np.int64)
    positions = np.asarray(positions, float).reshape(-1, 3)
    base = int(stamp_ns.min()) if stamp_ns.size else 0
    t = (stamp_ns - base) * 1e-9  # seconds since the first sample: exact to the ns
    seg = segment_stream(t, positions, params.segmentation)
    throws = []
    arrays: dict[str, list] = {k: [] for k in ("ball_ns", "ball", "catch_ns", "catch", "pred_ns",
                                               "pred", "q_ns", "q", "qd")}
    for i, s in enumerate(seg.throws):
        idx = s.indices[np.argsort(t[s.indices], kind="stable")]
        rot = np.eye(3) if params.frame == "as-is" else \
            gravity_rotation(s.gravity_axis, s.gravity_sign, s.coeffs[1])
        p = positions[idx] @ rot.T + np.asarray(params.offset, float)
        ti = t[idx]
        ns = stamp_ns[idx]
        log = run_chain(ti, p, params)
        moved = int(np.sum(np.any(log.qd != 0, axis=1)))
        throws.append(ThrowReplay(
            index=i, t0=float(ns[0]) * 1e-9, duration=float(ti[-1] - ti[0]),
            n_samples=int(idx.size), n_rejected=int(s.rejected.size),
            gravity=f"{'+' if s.gravity_sign > 0 else '-'}{'xyz'[s.gravity_axis]}", rotation=rot,
            fit_rms=float(s.rms), ballistic_rms=float(s.ballistic_rms),
            residuals=prediction_residuals(ti, p, params.pipeline.estimator),
            catch_points=int(log.has_catch.sum()), moved=moved, final_q=log.q[-1].copy()))
        arrays["ball_ns"].append(ns)
        arrays["ball"].append(p)
        arrays["catch_ns"].append(ns[log.has_catch])
        arrays["catch"].append(log.catch[log.has_catch])
        arrays["pred_ns"].append(ns[log.has_prediction])
        arrays["pred"].append(log.prediction[log.has_prediction])
        arrays["q_ns"].append(ns)
        arrays["q"].append(log.q)
        arrays["qd"].append(log.qd)
    cat = {k: (np.concatenate(v) if v else
               np.zeros((0,) if k.endswith("_ns") else (0, 3), np.int64 if k.endswith("_ns")
                        else float)) for k, v in arrays.items()}
    return tuple(throws), cat, seg


def write_replay_bag(out: str | Path, arrays: dict, fmt: BagFormat, frame_id: str = "world"
                     ) -> None:
    """Write the replay's topics (see the module docstring) to a new bag."""
    with BagWriter(out, fmt) as bag:
        bag.write_points("/ballCord", arrays["ball_ns"], arrays["ball"], frame_id=frame_id)
        bag.write_points("/catch_point", arrays["catch_ns"], arrays["catch"], frame_id=frame_id,
                         msgtype=POSE_STAMPED)
        bag.write_points("/prediction", arrays["pred_ns"], arrays["pred"], frame_id=frame_id)
        bag.write_joint_states("/joint_states", arrays["q_ns"], JOINT_NAMES,
                               to_cyton_joints(arrays["q"]).reshape(-1, 7),
                               to_cyton_joints(arrays["qd"]).reshape(-1, 7))


def replay_bag(path: str | Path, *, topic: str | None = None, params: ReplayParams | None = None,
               out: str | Path | None = None, out_format: str | None = None) -> BagReplay:
    """Replay one bag (see the module docstring); with ``out``, write the output bag."""
    params = params or ReplayParams()
    path = Path(path)
    topics = bag_topics(path)
    point_topics = {n for n, (mt, _) in topics.items() if mt in POINT_TYPES}
    camera = _camera_topics(topics)
    note = ""
    if topic is not None and topics.get(topic, ("", 0))[0] in (IMAGE, CLOUD):
        raise ValueError(f"{path}: {topic!r} is a camera topic; give a ball-point topic or none")
    if topic is None and camera is not None and not any(topics[n][1] for n in point_topics):
        source, name = "camera", f"{camera[0]} + {camera[1]}"
        stamp_ns, positions = read_camera_points(path, camera[0], camera[1], params)
    else:
        try:
            stream = read_points(path, topic)
        except ValueError as e:
            if topic is not None:
                raise
            stream, note = None, str(e)
        source = "points"
        name = "" if stream is None else stream.topic
        stamp_ns = np.zeros(0, np.int64) if stream is None else stream.stamp_ns
        positions = np.zeros((0, 3)) if stream is None else stream.positions
    if stamp_ns.size == 0 and not note:
        note = "no messages"
    throws, arrays, seg = replay_stream(stamp_ns, positions, params)
    if out is not None:
        write_replay_bag(out, arrays, output_format(out, out_format))
    return BagReplay(bag=path.name, source=source, topic=name, n_samples=int(stamp_ns.size),
                     n_outliers=int(seg.outliers.size), n_static=len(seg.static),
                     n_other=len(seg.other), throws=throws, note=note,
                     out=None if out is None else str(out))


def find_bags(paths: list[str | Path]) -> list[Path]:
    """Bags among ``paths``: a ``.bag`` file, a ROS 2 bag folder, or a folder of bags (sorted)."""
    found: list[Path] = []
    for p in map(Path, paths):
        if (p / "metadata.yaml").is_file() or (p.is_file() and p.suffix == ".bag"):
            found.append(p)
        elif p.is_dir():
            inner = sorted(q for q in p.iterdir() if (q / "metadata.yaml").is_file()
                           or (q.is_file() and q.suffix == ".bag"))
            if not inner:
                raise ValueError(f"{str(p)!r} holds no bags (.bag files or ROS 2 bag folders)")
            found.extend(inner)
        else:
            raise ValueError(f"no bag at {str(p)!r}")
    return found
