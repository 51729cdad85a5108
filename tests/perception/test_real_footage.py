"""Issue 18's acceptance on the shared real videos: thresholds suggested by the tuner from
the recorded boxes (one frame per video), then the tracker over every frame, scored by
the footage README's rule against labels made independently of ballcatch."""

import numpy as np
import pytest

from ballcatch.io.frame_sources import read_video
from ballcatch.perception.camera import Camera, default_cam2world
from ballcatch.perception.color import ColorDetector
from ballcatch.perception.footage import STRONG_BLUR, TUNING_BOXES, load_labels, score_footage
from ballcatch.perception.hsv_suggest import suggest_hsv
from ballcatch.perception.intrinsics_table import IntrinsicsTable
from ballcatch.perception.tracker import TrackerDetector


def _run(folder, name, tracker: bool):
    frames = [f for f in read_video(folder / f"{name}.mp4")]
    boxes = TUNING_BOXES[name]
    sug = suggest_hsv([frames[i].bgr for i in boxes], list(boxes.values()))
    h, w = frames[0].bgr.shape[:2]
    cam = Camera(IntrinsicsTable().for_size(w, h)[0], default_cam2world())
    track = TrackerDetector(hsv=sug.hsv, ref_hsv=sug.ref).start()
    colour = ColorDetector(hsv=sug.hsv)
    best, n, dets_by_frame = {}, {}, {}
    for f in frames:
        dets = (track.detect(f.bgr, None, cam, f.time) if tracker
                else colour.detect(f.bgr, None, cam))
        best[f.index] = dets[0].pixel if dets else None
        n[f.index] = len(dets)
        dets_by_frame[f.index] = dets
    labels = load_labels(folder / f"labels_{name}.json")
    return score_footage(best, n, labels, STRONG_BLUR.get(name, ())), dets_by_frame, labels


@pytest.mark.slow
def test_thrown_ball_found_through_motion_blur(real_footage):
    s, dets, labels = _run(real_footage, "ball_throw", tracker=True)
    assert s.ball_frames == 20 and s.strong_frames == 8 and s.none_frames == 38
    assert s.found >= 18 and s.strong_found >= 6 and s.false_detections <= 1
    assert s.median_error_px < 5.0
    # the strongly blurred frames are found as streaks, elongated along the flight (v)
    streaks = [dets[i][0] for i in STRONG_BLUR["ball_throw"] if dets[i]
               and np.hypot(dets[i][0].pixel[0] - labels[i]["u"],
                            dets[i][0].pixel[1] - labels[i]["v"]) <= 22]
    assert sum("streak" in d.flags for d in streaks) >= 5
    assert all(abs(np.sin(d.orientation)) > 0.9 for d in streaks if "streak" in d.flags)
    # the old single-frame colour detector with the same thresholds misses the streaks
    old, _, _ = _run(real_footage, "ball_throw", tracker=False)
    assert old.strong_found <= 2 < s.strong_found


@pytest.mark.slow
def test_hand_held_ball_found_despite_fingers(real_footage):
    s, dets, labels = _run(real_footage, "ball_hand", tracker=True)
    assert s.ball_frames == 35 and s.none_frames == 6
    assert s.found >= 33 and s.false_detections == 0 and s.median_error_px < 4.0
    # no detection at all on the ball-free frames
    assert all(not dets[i] for i, lab in labels.items() if lab["status"] == "none")
    # the frames not found are balls cut by the image edge: no detection at all (the fitted
    # centre lies outside the image, e.g. frame 825) or one flagged edge_clipped
    missed = [i for i, lab in labels.items() if lab["status"] == "ball" and (
        not dets[i] or np.hypot(dets[i][0].pixel[0] - lab["u"], dets[i][0].pixel[1] - lab["v"])
        > max(lab["r"], 8))]
    assert all(not dets[i] or "edge_clipped" in dets[i][0].flags for i in missed)
    assert all(min(lab["u"], 639 - lab["u"], lab["v"], 479 - lab["v"]) < 1.5 * lab["r"]
               for i, lab in labels.items() if i in missed)
