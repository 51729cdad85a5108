"""Vision timings (medians over repeated runs) and, with --grid, detection quality.

    python3 benchmarks/bench_vision.py [--repeat 50] [--grid STEP] [--exposure S]

Prints: render ms/frame (synthetic Kinect, 640x480 RGB + depth), colour detector
ms/frame, point-cloud detector ms per full 640x480 organised cloud (and the
depth -> cloud conversion), fused ms/frame; targets colour <= 3 ms, cloud <= 15 ms.
With --grid STEP: every STEP-th throw of the 315-throw landing grid at 30 Hz, with
and without same-coloured distractors: detection rate, median 3-D error, false rate.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from ballcatch.perception.camera import depth_to_cloud
from ballcatch.perception.detectors import make_detector
from ballcatch.perception.evaluate import score
from ballcatch.perception.scene import scene_with_distractors
from ballcatch.perception.synthetic import SyntheticKinect
from ballcatch.throws import landing_grid, position


def median_ms(fn, repeat: int) -> float:
    fn()  # warm-up
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return 1e3 * float(np.median(ts))


def time_scene(label: str, scene, repeat: int) -> None:
    rng = np.random.default_rng(0)
    ball = np.array([0.1, 2.0, 0.9])
    kin = SyntheticKinect(scene=scene)
    cam = kin.camera
    frames = [kin.render(ball + rng.normal(0, 0.2, 3), rng) for _ in range(8)]
    clouds = [depth_to_cloud(cam.intrinsics, f.depth_m) for f in frames]
    counter = iter(range(10**9))

    def next_frame():
        return frames[next(counter) % len(frames)]

    print(f"[{label}]")
    print(f"  render          {median_ms(lambda: kin.render(ball, rng), repeat):7.2f} ms/frame")
    for name in ("color", "fused"):
        det = make_detector(name)

        def run(det=det):
            f = next_frame()
            det.detect(f.bgr, f.depth_m, cam)

        print(f"  {name:<15} {median_ms(run, repeat):7.2f} ms/frame")
    cloud_det = make_detector("cloud")
    ms_build = median_ms(lambda: depth_to_cloud(cam.intrinsics, frames[0].depth_m), repeat)
    ms = median_ms(lambda: cloud_det.detect_cloud(clouds[next(counter) % len(clouds)], cam),
                   repeat)
    print(f"  cloud           {ms:7.2f} ms per 640x480 organised cloud "
          f"(+ {ms_build:.2f} ms depth -> cloud)")


def timings(repeat: int) -> None:
    time_scene("plain scene", None, repeat)
    time_scene("with distractors", scene_with_distractors(), repeat)


def grid(step: int, exposure: float) -> None:
    throws = landing_grid()
    t = np.arange(31) / 30.0
    for label, scene in (("plain", None), ("distractors", scene_with_distractors())):
        kin = SyntheticKinect(scene=scene, exposure=exposure)
        rng = np.random.default_rng(7)
        frames = []
        t0 = time.perf_counter()
        for i in range(0, len(throws), step):
            frames.extend(kin.render_sequence(position(throws.p0[i], throws.v[i], t), t, rng))
        per = (time.perf_counter() - t0) / len(frames)
        print(f"[grid {label}, every {step}th throw, exposure {exposure * 1e3:.0f} ms] "
              f"{len(frames)} frames, render {per * 1e3:.1f} ms/frame "
              f"(full grid 315 x 31 frames: {per * 315 * 31 / 60:.1f} min)")
        for name in ("color", "cloud", "fused"):
            s = score(frames, make_detector(name), kin.camera)
            def mm(e):
                return "  -  " if e is None else f"{1e3 * e:5.1f}"

            print(f"  {name:<6} detection {100 * s.detection_rate:6.2f} % of {s.detectable} "
                  f"detectable, median error {mm(s.median_error())} mm "
                  f"(<= 3.5 m: {mm(s.median_error(3.5))} mm), false {100 * s.false_rate:5.2f} %")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=50)
    ap.add_argument("--grid", type=int, default=0, metavar="STEP")
    ap.add_argument("--exposure", type=float, default=0.0, help="motion blur shutter (s)")
    args = ap.parse_args()
    timings(args.repeat)
    if args.grid:
        grid(args.grid, args.exposure)


if __name__ == "__main__":
    main()
