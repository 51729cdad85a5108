"""The offline pipeline over bags (ballcatch.io.replay): real RealSense bags, synthetic bags
in foreign frames, camera topics, output bags in both ROS versions, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ballcatch.io.bags import BagFormat, BagWriter, read_joint_states, read_points
from ballcatch.io.replay import (
    JOINT_NAMES,
    ReplayParams,
    find_bags,
    gravity_rotation,
    prediction_residuals,
    replay_bag,
    replay_stream,
    run_chain,
)
from ballcatch.io.throws_from_bags import throws_in_bag
from ballcatch.robot import CYTON_3DOF, STANDARD_POSE
from ballcatch.ros.robot_description import joint_names
from ballcatch.sim import SimConfig, simulate_trial
from ballcatch.throws import G, position, throw_to

EPOCH_NS = 1_734_000_000_000_000_000  # a plausible recording time


@pytest.fixture(scope="module")
def real_replays(realsense_bags):
    return {name: replay_bag(path) for name, path in realsense_bags.items()}


def test_every_real_bag_replays_with_the_segmentations_throws_and_outliers(realsense_bags,
                                                                           real_replays):
    total = 0
    for name, path in realsense_bags.items():
        rep = real_replays[name]
        seg, report = throws_in_bag(path)
        assert rep.n_samples == report.n_samples
        assert rep.n_throws == report.n_throws
        assert rep.n_outliers == report.n_outliers == seg.outliers.size
        assert [t.n_rejected for t in rep.throws] == [t.n_rejected for t in report.throws]
        assert [t.n_samples for t in rep.throws] == [t.n_samples for t in report.throws]
        total += rep.n_throws
    assert total == 14  # docs/ros.md
    assert real_replays["ball_tracking_data"].n_samples == 0
    assert real_replays["ball_tracking_data"].note == "no messages"


def test_real_throws_are_rotated_into_our_frame(realsense_bags, real_replays):
    # bags 2-8 fall along +z (z down), 13-22 along -y; after the rotation gravity is -z
    for name, rep in real_replays.items():
        for t in rep.throws:
            r = t.rotation
            np.testing.assert_allclose(r @ r.T, np.eye(3), atol=0)
            assert np.linalg.det(r) == pytest.approx(1.0)
            n = int(name.rsplit("_", 1)[-1])
            assert t.gravity == ("+z" if 2 <= n <= 8 else "-y")
            g = {"+z": [0, 0, 1.0], "-y": [0, -1.0, 0]}[t.gravity]
            np.testing.assert_array_equal(r @ np.array(g), [0.0, 0.0, -1.0])
    # in our frame a free least-squares fit finds gravity along -z
    seg, _ = throws_in_bag(realsense_bags["ball_tracking_data_14"])
    throw = real_replays["ball_tracking_data_14"].throws[0]
    stream = read_points(realsense_bags["ball_tracking_data_14"])
    idx = seg.throws[0].indices
    p = stream.positions[idx] @ throw.rotation.T
    t = stream.t[idx] - stream.t[idx[0]]
    a = np.polyfit(t, p, 2)[0] * 2  # per axis
    assert -15.0 < a[2] < -7.0 and np.all(np.abs(a[:2]) < 3.0)


def test_real_prediction_residuals_are_finite_and_plausible(real_replays):
    meds = []
    for rep in real_replays.values():
        for t in rep.throws:
            r = t.residuals
            assert r is not None and r.n_fit >= 3 and r.n_fit + r.n_test == t.n_samples
            assert np.isfinite([r.median, r.rms, r.max]).all()
            assert 0 < r.median <= r.max < 0.6  # RealSense noise 3-7 cm, 0.1-0.35 s ahead
            meds.append(r.median)
    assert 0.03 < np.median(meds) < 0.2


@pytest.mark.parametrize("fmt,name", [(BagFormat.ROS1, "out.bag"),
                                      (BagFormat.ROS2_SQLITE3, "out_ros2"),
                                      (BagFormat.ROS2_MCAP, "out_mcap")])
def test_output_bag_of_a_real_bag(realsense_bags, tmp_path, fmt, name):
    path = realsense_bags["ball_tracking_data_19"]
    out = tmp_path / name
    rep = replay_bag(path, out=out, out_format=fmt.value)
    (throw,) = rep.throws
    ball = read_points(out, "/ballCord")
    seg, _ = throws_in_bag(path)
    src = read_points(path)
    idx = np.sort(seg.throws[0].indices)
    np.testing.assert_array_equal(ball.stamp_ns, src.stamp_ns[idx])
    np.testing.assert_allclose(ball.positions, src.positions[idx] @ throw.rotation.T, atol=0)
    js = read_joint_states(out)
    assert js.names == tuple(joint_names()) == JOINT_NAMES
    assert len(js) == throw.n_samples
    assert np.all(js.position >= -np.pi) and np.all(np.abs(js.velocity) <= 330 * np.pi / 180)
    q = js.position[:, [0, 1, 3]]
    assert np.all(q >= CYTON_3DOF.q_min) and np.all(q <= CYTON_3DOF.q_max)
    assert np.all(js.position[:, [2, 4, 5, 6]] == 0)
    assert len(read_points(out, "/catch_point")) == throw.catch_points
    # the prediction of sample k comes from samples 0..k-1: from the 4th sample on (3 to fit)
    assert len(read_points(out, "/prediction")) == throw.n_samples - 3


def foreign_bag(tmp_path, rotation, noise=0.01, seed=4, outliers=True):
    """A simulated throw's measurements (the simulator's frames) written in another frame
    (``rotation``: ours -> theirs) with outliers metres away between the frames."""
    th = throw_to((0.1, -0.1))
    rec = simulate_trial(SimConfig(), th.p0[0], th.v[0], q0=STANDARD_POSE, noise=noise,
                         seed=seed)
    ns = EPOCH_NS + np.round(rec.logs["t"] * 1e9).astype(np.int64)
    p = rec.logs["measured"] @ rotation.T
    if outliers:
        extra_ns = ns[[3, 9, 17]] + 5_000_000
        extra_p = np.array([[2.0, 1.0, -1.0], [-1.5, 2.5, 0.5], [0.5, -2.0, 3.0]])
        order = np.argsort(np.concatenate((ns, extra_ns)), kind="stable")
        ns = np.concatenate((ns, extra_ns))[order]
        p = np.concatenate((p, extra_p))[order]
    path = tmp_path / "foreign.bag"
    with BagWriter(path, BagFormat.ROS1) as bag:
        bag.write_points("/kinova/ball/init_pose", ns, p, frame_id="base_link",
                         msgtype="geometry_msgs/msg/PoseStamped")
    return path, rec


def test_replay_of_a_foreign_frame_bag_is_the_simulator(tmp_path):
    # theirs: z down (gravity +z), the ball flying along -y: a 180 deg turn about y
    ours_to_theirs = np.diag([-1.0, 1.0, -1.0])
    path, rec = foreign_bag(tmp_path, ours_to_theirs)
    rep = replay_bag(path, out=tmp_path / "out.bag")
    (throw,) = rep.throws
    assert throw.gravity == "+z" and rep.n_outliers == 3 and throw.n_samples == len(rec.logs["t"])
    np.testing.assert_array_equal(throw.rotation, ours_to_theirs.T)
    ball = read_points(tmp_path / "out.bag", "/ballCord")
    np.testing.assert_array_equal(ball.positions, rec.logs["measured"])  # exact: a permutation
    js = read_joint_states(tmp_path / "out.bag")
    np.testing.assert_allclose(js.position[:, [0, 1, 3]], rec.logs["q"], rtol=0, atol=1e-12)
    # times from ns stamps vs the simulator's steps x 1 ms: the law (p* - x)/dt amplifies 1e-16
    np.testing.assert_allclose(js.velocity[:, [0, 1, 3]], rec.logs["qdot"], rtol=0, atol=1e-10)
    assert throw.catch_points == int(rec.logs["has_catch_point"].sum())


def test_the_other_real_setup_gravity_minus_y(tmp_path):
    # theirs: y up against gravity (gravity -y), the ball flying along -z
    ours_to_theirs = np.array([[-1.0, 0, 0], [0, 0, 1.0], [0, 1.0, 0]])
    path, rec = foreign_bag(tmp_path, ours_to_theirs, outliers=False)
    (throw,) = replay_bag(path).throws
    assert throw.gravity == "-y"
    np.testing.assert_array_equal(throw.rotation, ours_to_theirs.T)


@pytest.mark.parametrize("axis", [0, 1, 2])
@pytest.mark.parametrize("sign", [-1, 1])
def test_gravity_rotation_properties(axis, sign):
    rng = np.random.default_rng(axis * 2 + (sign > 0))
    for _ in range(20):
        v = rng.normal(size=3)
        r = gravity_rotation(axis, sign, v)
        g = np.zeros(3)
        g[axis] = sign
        np.testing.assert_array_equal(r @ g, [0, 0, -1.0])
        assert np.linalg.det(r) == pytest.approx(1.0)
        if axis == 2 and sign < 0:
            np.testing.assert_array_equal(r, np.eye(3))
        else:  # among the 4 rotations about the new z axis, the flight goes most along -y
            for k in range(4):
                c, s = np.cos(k * np.pi / 2), np.sin(k * np.pi / 2)
                rz = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]]).round()
                assert -(r @ v)[1] >= -(rz @ r @ v)[1] - 1e-12


def test_prediction_residuals_reference_values():
    t = np.arange(20) / 30.0
    p = position(np.array([0.0, 4.0, 1.0]), np.array([0.2, -4.0, 3.0]), t)
    r = prediction_residuals(t, p, "ls")
    assert (r.n_fit, r.n_test) == (10, 10) and r.max < 1e-9
    assert r.horizon == pytest.approx(t[-1] - t[9])
    # a wrong g: the g-known fit (9.81) against a ball falling at 12 m/s^2 drifts by 1/2 da t^2
    p2 = p + np.array([0, 0, -0.5 * (12.0 - G)]) * t[:, None] ** 2
    r2 = prediction_residuals(t, p2, "ls-g")
    assert r2.max > 0.05
    assert prediction_residuals(t[:5], p[:5]) is None


def test_chain_handles_gaps_by_holding_after_the_timeout():
    th = throw_to((0.1, -0.1))
    t = np.concatenate((np.arange(10), np.arange(20, 25))) / 30.0  # a 0.33 s gap
    p = position(th.p0[0], th.v[0], t)
    log = run_chain(t, p, ReplayParams(command_timeout=0.1))
    k = 9  # the last sample before the gap: its command runs 0.1 s, then the arm holds
    moved = log.q[k + 1] - log.q[k]
    np.testing.assert_allclose(moved, log.qd[k] * 0.1, atol=1e-12)


def camera_bag(tmp_path, n_frames: int = 16):
    """A ROS 1 bag of synthetic Kinect frames (320 x 240) of a throw's second half."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    from ballcatch.io.rgbd_msgs import bgr_to_rgb8, xyz_to_cloud
    from ballcatch.perception.camera import KINECT_V1, Camera, default_cam2world, depth_to_cloud
    from ballcatch.perception.synthetic import SyntheticKinect

    ts = get_typestore(Stores.ROS1_NOETIC)
    T = ts.types
    cam = Camera(KINECT_V1.scaled(0.5), default_cam2world())
    renderer = SyntheticKinect(cam)
    th = throw_to((0.1, -0.1))
    times = 0.30 + np.arange(n_frames) / 30.0
    truth = position(th.p0[0], th.v[0], times)
    path = tmp_path / "camera.bag"
    with Writer(path) as w:
        ci = w.add_connection("/camera/rgb/image_color", "sensor_msgs/msg/Image", typestore=ts)
        cc = w.add_connection("/camera/depth/points", "sensor_msgs/msg/PointCloud2",
                              typestore=ts)
        for k, (t, p) in enumerate(zip(times, truth, strict=True)):
            frame = renderer.render(p, np.random.default_rng([1, k]), time=float(t))
            ns = EPOCH_NS + int(round(t * 1e9))
            stamp = T["builtin_interfaces/msg/Time"](sec=ns // 10**9, nanosec=ns % 10**9)
            header = T["std_msgs/msg/Header"](seq=k, stamp=stamp, frame_id="camera")
            h, wd, step, data = bgr_to_rgb8(frame.bgr)
            img = T["sensor_msgs/msg/Image"](header=header, height=h, width=wd, encoding="rgb8",
                                             is_bigendian=0, step=step,
                                             data=np.frombuffer(data, np.uint8))
            h, wd, fields, ps, rs, data = xyz_to_cloud(depth_to_cloud(cam.intrinsics,
                                                                      frame.depth_m))
            pf = [T["sensor_msgs/msg/PointField"](name=f.name, offset=f.offset,
                                                  datatype=f.datatype, count=f.count)
                  for f in fields]
            cloud = T["sensor_msgs/msg/PointCloud2"](header=header, height=h, width=wd,
                                                     fields=pf, is_bigendian=False,
                                                     point_step=ps, row_step=rs,
                                                     data=np.frombuffer(data, np.uint8),
                                                     is_dense=False)
            w.write(ci, ns, ts.serialize_ros1(img, "sensor_msgs/msg/Image"))
            w.write(cc, ns, ts.serialize_ros1(cloud, "sensor_msgs/msg/PointCloud2"))
    return path, times, truth


def test_camera_topics_are_detected_and_replayed(tmp_path):
    path, times, truth = camera_bag(tmp_path)
    rep = replay_bag(path, params=ReplayParams(frame="as-is"), out=tmp_path / "out.bag")
    assert rep.source == "camera" and rep.n_samples >= 12
    ball = read_points(tmp_path / "out.bag", "/ballCord")
    t = (ball.stamp_ns - EPOCH_NS) * 1e-9
    k = np.round((t - 0.30) * 30).astype(int)
    err = np.linalg.norm(ball.positions - truth[k], axis=1)
    assert rep.n_throws == 1 and np.median(err) < 0.01


def test_stream_without_throws_and_bad_topics(tmp_path):
    throws, arrays, seg = replay_stream(np.arange(5, dtype=np.int64) * 10**9,
                                        np.zeros((5, 3)))
    assert throws == () and arrays["q"].shape == (0, 3) and seg.outliers.size == 5
    path, _ = foreign_bag(tmp_path, np.eye(3), outliers=False)
    with pytest.raises(ValueError, match="no topic"):
        replay_bag(path, topic="/nope")
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(ValueError, match="holds no bags"):
        find_bags([empty])


def test_cli_replay_of_the_real_bags(realsense_root, capsys, tmp_path):
    from ballcatch.cli.main import main

    assert main(["replay", str(realsense_root), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["total"] == {"bags": 23, "samples": 801, "throws": 14,
                            "outliers": out["total"]["outliers"],
                            "rejected_in_throws": 7}
    assert out["total"]["outliers"] == sum(b["outliers"] for b in out["bags"])
    one = realsense_root / "ball_tracking_data_16"
    assert main(["replay", str(one), "--out", str(tmp_path / "o16"), "--format",
                 "ros2-sqlite3"]) == 0
    text = capsys.readouterr().out
    assert "ball_tracking_data_16" in text and (tmp_path / "o16" / "metadata.yaml").is_file()
    assert len(read_points(tmp_path / "o16", "/ballCord")) == 26
    assert main(["replay", str(tmp_path / "missing")]) == 2
    assert "no bag at" in capsys.readouterr().err
    assert main(["replay", str(realsense_root), "--out", str(tmp_path / "x.bag")]) == 2
    assert "one input bag" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exc:
        main(["replay", str(one), "--strategy", "nope"])
    assert exc.value.code == 2 and "unknown strategy" in capsys.readouterr().err
