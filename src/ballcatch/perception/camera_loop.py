"""Camera in the loop (issue 5 part 9): true ball position -> synthetic RGB-D frame ->
detector -> measured ball point in the world frame, one call per camera frame.

The simulator holds one :class:`CameraInTheLoop` per study cell (the renderer caches
the static scene per camera) and calls :meth:`CameraInTheLoop.observe` at each frame
with the trial's generator; ``None`` means "no measurement this frame" (the ball is
out of view/range or the detector missed it), which the estimator treats as a
dropped frame.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ballcatch.perception.camera import Camera
from ballcatch.perception.detection import Detection, Detector
from ballcatch.perception.synthetic import NOMINAL_LIGHT, Frame, LightingState, SyntheticKinect


def locate_ball(bgr: np.ndarray | None, depth_m: np.ndarray | None, camera: Camera,
                detector: Detector) -> tuple[np.ndarray | None, Detection | None]:
    """Ball centre ``(3,)`` (m, world) in one frame, and the detection; ``(None, None)`` when
    no detection has a 3-D point. Never NaN."""
    for det in detector.detect(bgr, depth_m, camera):
        if det.point_cam is not None and np.all(np.isfinite(det.point_cam)):
            return camera.to_world(det.point_cam), det
    return None, None


@dataclass(frozen=True, eq=False)
class Observation:
    """One frame through the camera: measured world point ``(3,)`` m or ``None``, the
    detection, and the rendered frame (with its ground truth)."""

    point_world: np.ndarray | None
    detection: Detection | None
    frame: Frame


class CameraInTheLoop:
    """Render -> detect -> world point, per frame. ``renderer`` fixes camera, scene, noise."""

    def __init__(self, renderer: SyntheticKinect, detector: Detector) -> None:
        self.renderer = renderer
        self.detector = detector

    @property
    def camera(self) -> Camera:
        return self.renderer.camera

    def observe(self, ball_in_world: np.ndarray, rng: np.random.Generator, *,
                time: float = 0.0, velocity: np.ndarray | None = None,
                light: LightingState = NOMINAL_LIGHT) -> Observation:
        """Measure a ball at ``ball_in_world`` ``(3,)`` (m, world), moving at ``velocity``
        ``(3,)`` (m/s, world; for motion blur), at ``time`` (s, for the light flicker)."""
        p = np.asarray(ball_in_world, dtype=float).reshape(1, 3)
        v = None if velocity is None else np.asarray(velocity, dtype=float).reshape(1, 3)
        frame = self.renderer.render(p, rng, time=time, velocities=v, light=light)
        point, det = locate_ball(frame.bgr, frame.depth_m, self.camera, self.detector)
        return Observation(point, det, frame)

    def observe_many(self, balls_in_world: np.ndarray, times: np.ndarray,
                     rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
        """A whole trajectory ``(T, 3)`` at ``times`` ``(T,)``: returns ``(points (T, 3) m world,
        valid (T,) bool)``; invalid rows are zeros (not NaN). Lighting drawn once."""
        balls = np.asarray(balls_in_world, dtype=float)
        points = np.zeros_like(balls)
        valid = np.zeros(balls.shape[0], dtype=bool)
        for i, frame in enumerate(self.renderer.render_sequence(balls, times, rng)):
            p, _ = locate_ball(frame.bgr, frame.depth_m, self.camera, self.detector)
            if p is not None:
                points[i] = p
                valid[i] = True
        return points, valid


def camera_measurements(loop: CameraInTheLoop, seeds: np.ndarray):
    """A measurement source for :func:`ballcatch.sim.simulate_batch` (``measurements=``).

    Each frame of each trial is rendered by ``loop``'s synthetic Kinect and
    passed through its detector; the measured world point replaces the noise
    model, and a frame without a detection is a dropped frame. The renderer's
    randomness for trial ``i`` frame ``k`` comes from
    ``np.random.default_rng([seeds[i], k])``, so a trial gives the same frames
    alone or in a batch. Returns ``f(k, t, truth (N, 3)) -> (points (N, 3), valid (N,))``.
    """
    seeds = np.asarray(seeds, dtype=np.uint64)

    def measure_frame(k: int, t: float, truth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points = np.zeros_like(truth)
        valid = np.zeros(truth.shape[0], dtype=bool)
        for i in range(truth.shape[0]):
            rng = np.random.default_rng([int(seeds[i]), int(k)])
            obs = loop.observe(truth[i], rng, time=t)
            if obs.point_world is not None:
                points[i], valid[i] = obs.point_world, True
        return points, valid

    return measure_frame
