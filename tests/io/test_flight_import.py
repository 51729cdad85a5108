"""``ballcatch throws import``: readers, segmentation -> flights, fitted gravity, the real bags."""

import json

import numpy as np
import pytest

from ballcatch.cli.main import main
from ballcatch.estimation.frame import align_to_minus_z
from ballcatch.io.flight_sources import read_track
from ballcatch.io.flights import import_tracks
from ballcatch.throws.hand import HandThrow
from ballcatch.throws.recorded import RecordedFlights

G_REC = 9.81 * np.array([0.02, -0.9995, 0.0]) / np.linalg.norm([0.02, -0.9995, 0.0])


def _stream(seed=5, rate=200.0):
    """Two throws in a frame with gravity along -y (tilted ~1 deg), the ball resting between."""
    rng = np.random.default_rng(seed)
    rot = align_to_minus_z(G_REC).T  # ours -> recording
    ts, ps = [], []
    start = 1.7e9
    for v in ([0.3, -5.5, 3.5], [-0.4, -6.0, 3.0]):
        th = HandThrow(t_r=start + 0.3, p_r=np.array([0.0, 3.0, 1.5]), v_r=np.array(v),
                       gravity=np.array([0.0, 0.0, -9.81]), k=0.03)
        t = start + np.arange(int(0.95 * rate)) / rate  # rest, push, release, 0.65 s flight
        ts.append(t)
        ps.append(th.ball(t) @ rot.T)
        rest = start + 1.0 + np.arange(int(0.5 * rate)) / rate
        ts.append(rest)
        ps.append(np.tile(ps[-1][-1] + [0.0, -0.1, 0.0], (rest.size, 1)))
        start += 2.0
    t = np.concatenate(ts) + np.abs(rng.normal(0, 5e-4, sum(map(len, ts))))
    p = np.concatenate(ps) + rng.normal(0, 0.0015, (t.size, 3))
    p[40] += [0.5, 0.0, 0.0]  # an outlier
    return np.sort(t), p


def test_csv_npz_readers(tmp_path):
    t, p = _stream()
    sec, nsec = np.floor(t), np.round((t - np.floor(t)) * 1e9)
    with open(tmp_path / "a.csv", "w") as fh:
        fh.write("timestamp_sec,timestamp_nanosec,frame_id,position_x,position_y,position_z\n")
        for a, b, q in zip(sec, nsec, p, strict=True):
            fh.write(f"{int(a)},{int(b)},world,{float(q[0])!r},{float(q[1])!r},{float(q[2])!r}\n")
    np.savetxt(tmp_path / "b.csv", np.column_stack((1e3 * (t - 1.7e9), p)), delimiter=",")
    np.savez(tmp_path / "c.npz", t=t, xyz=p)
    a = read_track(tmp_path / "a.csv")
    b = read_track(tmp_path / "b.csv", columns="0,1,2,3", time_scale=1e-3)
    c = read_track(tmp_path / "c.npz")
    np.testing.assert_allclose(a.t, t, atol=2e-9, rtol=0)
    np.testing.assert_allclose(b.t + 1.7e9, t, atol=1e-6, rtol=0)
    np.testing.assert_array_equal(c.xyz, p)
    np.testing.assert_allclose(a.xyz, p, rtol=1e-15)
    with pytest.raises(ValueError, match="no column"):
        read_track(tmp_path / "a.csv", columns="t,x,y,z")
    (tmp_path / "d.xyz").write_text("1 2 3\n")
    with pytest.raises(ValueError, match="unknown format"):
        read_track(tmp_path / "d.xyz")
    with pytest.raises(ValueError, match="no such file"):
        read_track(tmp_path / "missing.csv")


def test_import_fits_gravity_and_aligns():
    from ballcatch.io.flight_sources import Track

    t, p = _stream()
    rec, quality, reports = import_tracks([Track(t, p, "s")])
    assert len(rec) == 2 and reports[0].n_flights == 2
    g = reports[0].gravity
    assert np.degrees(np.arccos(g @ G_REC / 9.81**2)) < 1.0  # fitted, not snapped to -y
    np.testing.assert_allclose(rec.rotation[0] @ g, [0.0, 0.0, -9.81], atol=1e-9)
    for q in quality:
        assert q.gravity_axis == "-y" and q.rate == pytest.approx(200.0, rel=0.05)
        assert q.k == pytest.approx(0.03, rel=0.3) and q.residual_m < 0.005
        assert q.n_release >= 0
    # aligned samples: the fitted vertical acceleration is about -g
    ti, xi = rec.flight(0)
    tau = ti - ti[0]
    acc = np.linalg.lstsq(np.stack((np.ones_like(tau), tau, 0.5 * tau**2), 1), xi, rcond=None)[0][2]
    assert acc[2] == pytest.approx(-9.81, abs=1.5) and abs(acc[1]) < 1.5 + abs(acc[0])
    np.testing.assert_allclose(rec.recorded(0), p[np.searchsorted(t, ti)], atol=1e-9)


def test_every_shared_bag_imports(realsense_bags, tmp_path, capsys):
    # the command line, default pooling (each file its own gravity fit)
    out = tmp_path / "real.npz"
    assert main(["throws", "import", *map(str, realsense_bags.values()), "--out", str(out),
                 "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    files = {f["source"]: f for f in d["files"]}
    assert len(files) == 23 and files["ball_tracking_data"]["n_samples"] == 0  # the empty bag
    rec = RecordedFlights.load(out)
    assert len(rec) == len(d["flights"]) >= 10
    assert {q["gravity_axis"] for q in d["flights"]} == {"-y", "+z"}  # shared/data/README.md
    assert all(q["residual_m"] < 0.15 for q in d["flights"])
    for i in range(len(rec)):  # our frame: the fitted gravity is -z
        np.testing.assert_allclose(rec.rotation[i] @ rec.gravity[i], [0, 0, -9.81], atol=1e-9)


def test_cli_import(tmp_path, capsys):
    t, p = _stream()
    np.savez(tmp_path / "s.npz", t=t, xyz=p)
    out = tmp_path / "set.npz"
    assert main(["throws", "import", str(tmp_path / "s.npz"), "--out", str(out)]) == 0
    assert len(RecordedFlights.load(out)) == 2
    assert "s.npz#1" in capsys.readouterr().out
    # the imported set drives the simulator and a replay study end to end
    assert main(["simulate", "--throws", str(out), "--flight", "1", "--json"]) == 0
    sim = json.loads(capsys.readouterr().out)
    assert sim["perception"].startswith("recorded samples") and sim["rate_hz"] > 190
    assert sim["frames"] >= 100  # 0.65 s at ~200 Hz
    assert main(["throws", "study", str(out), "--estimators", "kf,auto", "--json"]) == 0
    rows = json.loads(capsys.readouterr().out)
    # default strategies: the source's baseline and our two best, each with every estimator
    assert [(r["strategy"], r["estimator"]) for r in rows] == [
        (s, e) for s in ("closest-point", "time-aware", "uncertain") for e in ("kf", "auto")]
    assert all(r["n_flights"] == 2 and 0 < r["median_distance"] < 1.0 for r in rows)
    assert all(r["n_caught"] <= r["n_feasible_delayed"] <= r["n_feasible"] for r in rows)
    assert main(["simulate", "--throws", str(out), "--flight", "5"]) == 2
    assert "out of range" in capsys.readouterr().err
    assert main(["throws", "import", str(tmp_path / "none.csv"), "--out", str(out)]) == 2
    np.savez(tmp_path / "still.npz", t=np.arange(50.0), xyz=np.zeros((50, 3)))
    for pool in ("file", "all", "cluster"):  # a file without flights beside one with flights
        assert main(["throws", "import", str(tmp_path / "still.npz"), str(tmp_path / "s.npz"),
                     "--gravity-pool", pool, "--out", str(out)]) == 0
        assert len(RecordedFlights.load(out)) == 2
        assert "still.npz: 50 samples, 0 segments, 0 flights\n" in capsys.readouterr().out
    out2 = tmp_path / "empty.npz"
    assert main(["throws", "import", str(tmp_path / "still.npz"), "--out", str(out2)]) == 2
    assert "no flights" in capsys.readouterr().err and not out2.exists()
