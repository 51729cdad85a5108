"""Interactive HSV threshold tuning (SPEC §10.1) on a recorded frame: a local web page.

Standard library only (``http.server``), bound to 127.0.0.1. The page has six
sliders (H low/high 0-180, S and V low/high 0-255). On every change it asks the
server for the cleaned mask (``/mask.png``) and the frame with the detections
drawn on it (``/overlay.png``), both computed per request by the colour detector,
and for the counts (``/stats.json``). *Save* posts the bounds to ``/save``, which
writes the preset JSON (``{"name", "h": [lo, hi], "s": [..], "v": [..]}``) to the
file given at start-up; ``ballcatch detect --hsv FILE`` reads it back.
"""

from __future__ import annotations

import json
import threading
from dataclasses import replace
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import parse_qs, urlparse

import cv2
import numpy as np

from ballcatch.perception.camera import Camera, CameraIntrinsics, default_cam2world
from ballcatch.perception.color import ColorDetector
from ballcatch.perception.hsv import HSVRange, save_preset

_KEYS = ("h1", "h2", "s1", "s2", "v1", "v2")

PAGE = """<!doctype html>
<html><head><meta charset="utf-8"><title>ballcatch HSV tuning</title>
<style>
 body { font-family: sans-serif; margin: 1em; }
 .row { display: flex; gap: 1em; flex-wrap: wrap; }
 img { max-width: 48vw; border: 1px solid #888; }
 label { display: inline-block; width: 4em; }
 input[type=range] { width: 22em; vertical-align: middle; }
 output { display: inline-block; width: 3em; text-align: right; }
</style></head>
<body>
<h2>HSV thresholds (OpenCV units: H 0-180, S and V 0-255)</h2>
<div id="sliders"></div>
<p><button id="save">Save preset</button> <span id="status"></span></p>
<p>mask pixels: <span id="count">?</span>; blobs: <span id="blobs">?</span>;
 best: <span id="best">-</span></p>
<div class="row"><img id="mask" alt="mask"><img id="overlay" alt="overlay"></div>
<script>
const init = __INIT__;
const spec = [["h1","H low",180],["h2","H high",180],["s1","S low",255],["s2","S high",255],
              ["v1","V low",255],["v2","V high",255]];
const box = document.getElementById("sliders");
for (const [k, label, max] of spec) {
  const div = document.createElement("div");
  div.innerHTML = `<label for="${k}">${label}</label>` +
    `<input type="range" id="${k}" min="0" max="${max}" value="${init[k]}">` +
    `<output id="${k}_out">${init[k]}</output>`;
  box.appendChild(div);
}
function query() {
  return spec.map(([k]) => `${k}=${document.getElementById(k).value}`).join("&");
}
let seq = 0;
function refresh() {
  const q = query();
  for (const [k] of spec) document.getElementById(k + "_out").textContent =
    document.getElementById(k).value;
  const n = ++seq;
  document.getElementById("mask").src = "/mask.png?" + q + "&n=" + n;
  document.getElementById("overlay").src = "/overlay.png?" + q + "&n=" + n;
  fetch("/stats.json?" + q).then(r => r.json()).then(s => {
    if (n !== seq) return;
    document.getElementById("count").textContent = s.mask_pixels;
    document.getElementById("blobs").textContent = s.blobs;
    document.getElementById("best").textContent = s.best ?
      `(${s.best.pixel[0].toFixed(1)}, ${s.best.pixel[1].toFixed(1)}) area ${s.best.area}` : "-";
    document.body.dataset.seq = String(n);
  });
}
for (const [k] of spec) document.getElementById(k).addEventListener("input", refresh);
document.getElementById("save").addEventListener("click", () => {
  const body = {};
  for (const [k] of spec) body[k] = Number(document.getElementById(k).value);
  fetch("/save", {method: "POST", headers: {"Content-Type": "application/json"},
                  body: JSON.stringify(body)})
    .then(r => r.json()).then(s => {
      document.getElementById("status").textContent = s.error ? ("error: " + s.error)
        : ("saved " + s.saved);
    });
});
refresh();
</script></body></html>
"""


class TunerState:
    """The frame, the detector settings and where Save writes (shared by request threads)."""

    def __init__(self, bgr: np.ndarray, hsv: HSVRange, preset_out: Path | None,
                 detector: ColorDetector | None = None, camera: Camera | None = None) -> None:
        self.bgr = bgr
        self.hsv = hsv
        self.preset_out = preset_out
        self.detector = detector or ColorDetector()
        h, w = bgr.shape[:2]
        self.camera = camera or Camera(CameraIntrinsics(w, h, 525.0 * w / 640, 525.0 * w / 640,
                                                        (w - 1) / 2, (h - 1) / 2),
                                       default_cam2world())
        self.lock = threading.Lock()

    def hsv_from_query(self, query: dict) -> HSVRange:
        values = []
        current = self.hsv.as_list()
        for k, default in zip(_KEYS, current, strict=True):
            raw = query.get(k, [str(default)])[0]
            try:
                values.append(int(float(raw)))
            except ValueError:
                raise ValueError(f"bound {k} is not a number: {raw!r}") from None
        h1, h2, s1, s2, v1, v2 = values
        # sliders may cross: order S and V bounds; H crossing means wrap-around (red)
        return HSVRange(h1, h2, min(s1, s2), max(s1, s2), min(v1, v2), max(v1, v2))

    def detector_for(self, hsv: HSVRange) -> ColorDetector:
        return replace(self.detector, hsv=hsv)

    def mask_png(self, hsv: HSVRange) -> bytes:
        mask = self.detector_for(hsv).mask(self.bgr)
        return _png(mask)

    def overlay_png(self, hsv: HSVRange) -> bytes:
        det = self.detector_for(hsv)
        img = self.bgr.copy()
        mask = det.mask(self.bgr)
        contours, _ = cv2.findContours(mask, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE)
        cv2.drawContours(img, contours, -1, (0, 255, 255), 1)
        for k, d in enumerate(det.detect(self.bgr, None, self.camera)):
            u, v = d.pixel
            a, b = d.axes if d.axes else (5.0, 5.0)
            colour = (0, 255, 0) if k == 0 else (0, 128, 255)
            cv2.ellipse(img, (int(round(u)), int(round(v))), (max(1, int(round(a))),
                        max(1, int(round(b)))), float(np.degrees(d.orientation or 0.0)), 0, 360,
                        colour, 2)
            cv2.drawMarker(img, (int(round(u)), int(round(v))), colour, cv2.MARKER_CROSS, 8, 1)
        return _png(img)

    def stats(self, hsv: HSVRange) -> dict:
        det = self.detector_for(hsv)
        mask = det.mask(self.bgr)
        dets = det.detect(self.bgr, None, self.camera)
        best = dets[0].as_dict() if dets else None
        return {"hsv": hsv.as_dict(), "mask_pixels": int(np.count_nonzero(mask)),
                "blobs": len(dets), "best": best}

    def save(self, body: dict) -> Path:
        if self.preset_out is None:
            raise ValueError("no --preset-out file was given at start-up")
        q = {k: [str(body[k])] for k in _KEYS if k in body}
        if len(q) != 6:
            raise ValueError(f"save needs the six bounds {', '.join(_KEYS)}")
        hsv = self.hsv_from_query(q)
        with self.lock:
            save_preset(self.preset_out, hsv, name=str(body.get("name", "custom")))
            self.hsv = hsv
        return self.preset_out


def _png(img: np.ndarray) -> bytes:
    ok, buf = cv2.imencode(".png", img)
    if not ok:
        raise ValueError("PNG encoding failed")
    return buf.tobytes()


def make_handler(state: TunerState):
    class Handler(BaseHTTPRequestHandler):
        server_version = "ballcatch-hsv-tune"

        def log_message(self, format, *args):  # noqa: A002 - silence the default access log
            pass

        def _send(self, status: int, body: bytes, ctype: str) -> None:
            self.send_response(status)
            self.send_header("Content-Type", ctype)
            self.send_header("Content-Length", str(len(body)))
            self.send_header("Cache-Control", "no-store")
            self.end_headers()
            self.wfile.write(body)

        def _json(self, status: int, obj) -> None:
            self._send(status, json.dumps(obj).encode(), "application/json")

        def do_GET(self) -> None:  # noqa: N802 - http.server API
            url = urlparse(self.path)
            query = parse_qs(url.query)
            try:
                if url.path in ("/", "/index.html"):
                    init = dict(zip(_KEYS, state.hsv.as_list(), strict=True))
                    page = PAGE.replace("__INIT__", json.dumps(init))
                    self._send(HTTPStatus.OK, page.encode(), "text/html; charset=utf-8")
                elif url.path == "/frame.png":
                    self._send(HTTPStatus.OK, _png(state.bgr), "image/png")
                elif url.path == "/mask.png":
                    self._send(HTTPStatus.OK, state.mask_png(state.hsv_from_query(query)),
                               "image/png")
                elif url.path == "/overlay.png":
                    self._send(HTTPStatus.OK, state.overlay_png(state.hsv_from_query(query)),
                               "image/png")
                elif url.path == "/stats.json":
                    self._json(HTTPStatus.OK, state.stats(state.hsv_from_query(query)))
                else:
                    self._json(HTTPStatus.NOT_FOUND, {"error": f"no such page {url.path}"})
            except ValueError as exc:
                self._json(HTTPStatus.BAD_REQUEST, {"error": str(exc)})

        def do_POST(self) -> None:  # noqa: N802
            url = urlparse(self.path)
            if url.path != "/save":
                self._json(HTTPStatus.NOT_FOUND, {"error": f"no such page {url.path}"})
                return
            try:
                n = int(self.headers.get("Content-Length", "0"))
                body = json.loads(self.rfile.read(n) or b"{}")
                if not isinstance(body, dict):
                    raise ValueError("body must be a JSON object")
                path = state.save(body)
                self._json(HTTPStatus.OK, {"saved": str(path), "hsv": state.hsv.as_dict()})
            except (ValueError, json.JSONDecodeError) as exc:
                self._json(HTTPStatus.BAD_REQUEST, {"error": str(exc)})

    return Handler


def make_server(state: TunerState, port: int = 0) -> ThreadingHTTPServer:
    """An HTTP server on 127.0.0.1:``port`` (0 = any free port; see ``server_address``)."""
    server = ThreadingHTTPServer(("127.0.0.1", port), make_handler(state))
    server.daemon_threads = True
    return server
