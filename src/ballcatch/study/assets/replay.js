/* ballcatch study report: interactive 3D replay of selected trials.
 *
 * Plain JavaScript + <canvas>, no library, works offline. Reads the JSON in
 * <script id="replay-data" type="application/json">: the arm's link lengths and,
 * per trial, the logged frames (t, q, measured ball, ball, prediction
 * coefficients, catch point). The arm is drawn from forward kinematics of the
 * logged joint angles (SPEC §3.2):
 *   r = L2 sin q2 + L3 sin(q2 + q3)
 *   x = sin q1 r,  y = -cos q1 r,  z = L1 + L2 cos q2 + L3 cos(q2 + q3)
 * World frame = robot base, z up, metres. Drag to rotate, wheel to zoom.
 */
"use strict";

function armPoints(arm, q) {
  // Base, shoulder, elbow, end-effector (world frame, m) of joint vector q (rad).
  var s1 = Math.sin(q[0]), c1 = Math.cos(q[0]);
  var re = arm.L2 * Math.sin(q[1]);
  var ze = arm.L1 + arm.L2 * Math.cos(q[1]);
  var r = re + arm.L3 * Math.sin(q[1] + q[2]);
  var z = ze + arm.L3 * Math.cos(q[1] + q[2]);
  return [[0, 0, 0], [0, 0, arm.L1], [s1 * re, -c1 * re, ze], [s1 * r, -c1 * r, z]];
}

function predictedPath(coef, tRef, tFrom, tMax, n) {
  // Points of the predicted ball path x_a(tau) = c0 + c1 tau + c2 tau^2, tau = t - tRef,
  // from tFrom until it reaches the floor (z < 0) or tMax.
  var pts = [];
  for (var i = 0; i <= n; i++) {
    var t = tFrom + (tMax - tFrom) * i / n, tau = t - tRef, p = [];
    for (var a = 0; a < 3; a++) p.push(coef[a][0] + tau * (coef[a][1] + tau * coef[a][2]));
    pts.push(p);
    if (p[2] < 0) break;
  }
  return pts;
}

function ballAt(trial, t) {
  // True ball centre at time t (drag-free projectile of the trial's throw).
  var p0 = trial.p0, v = trial.v, g = trial.g;
  return [p0[0] + v[0] * t, p0[1] + v[1] * t, p0[2] + v[2] * t - 0.5 * g * t * t];
}

function Viewer(canvas, data, ui) {
  this.canvas = canvas;
  this.ctx = canvas.getContext("2d");
  this.data = data;
  this.ui = ui;
  this.yaw = -0.55;
  this.pitch = 0.42;
  this.zoom = 1.0;
  this.trial = 0;
  this.frame = 0;
  this.playing = null;
  this.target = [0, 1.2, 0.35];
}

Viewer.prototype.project = function (p) {
  // Orbit camera about this.target: yaw about z, pitch about the view's x axis; perspective.
  var x = p[0] - this.target[0], y = p[1] - this.target[1], z = p[2] - this.target[2];
  var cy = Math.cos(this.yaw), sy = Math.sin(this.yaw);
  var xr = cy * x - sy * y, yr = sy * x + cy * y;
  var cp = Math.cos(this.pitch), sp = Math.sin(this.pitch);
  var depth = cp * yr + sp * z, up = -sp * yr + cp * z;
  var dist = 6.0;
  var f = (this.canvas.width * 0.55 * this.zoom) / Math.max(0.5, dist + depth) * 2.2;
  return [this.canvas.width / 2 + xr * f, this.canvas.height * 0.58 - up * f, dist + depth];
};

Viewer.prototype.line = function (pts, color, width, dash) {
  var g = this.ctx;
  if (pts.length < 2) return;
  g.beginPath();
  g.strokeStyle = color;
  g.lineWidth = width;
  g.setLineDash(dash || []);
  for (var i = 0; i < pts.length; i++) {
    var s = this.project(pts[i]);
    if (i === 0) g.moveTo(s[0], s[1]); else g.lineTo(s[0], s[1]);
  }
  g.stroke();
  g.setLineDash([]);
};

Viewer.prototype.dot = function (p, color, radius) {
  var s = this.project(p), g = this.ctx;
  g.beginPath();
  g.fillStyle = color;
  g.arc(s[0], s[1], radius, 0, 2 * Math.PI);
  g.fill();
};

Viewer.prototype.draw = function () {
  var g = this.ctx, W = this.canvas.width, H = this.canvas.height;
  var tr = this.data.trials[this.trial], arm = this.data.arm;
  var k = Math.min(this.frame, tr.t.length - 1), t = tr.t[k];
  g.fillStyle = "#ffffff";
  g.fillRect(0, 0, W, H);
  // Floor grid (z = 0), 0.5 m spacing, and the reach circle on the floor.
  for (var gx = -1.5; gx <= 1.5001; gx += 0.5) this.line([[gx, -1.5, 0], [gx, 4.5, 0]], "#e3e3e3", 1);
  for (var gy = -1.5; gy <= 4.5001; gy += 0.5) this.line([[-1.5, gy, 0], [1.5, gy, 0]], "#e3e3e3", 1);
  var circ = [], reach = Math.sqrt(Math.max(0, Math.pow(arm.L2 + arm.L3, 2) - arm.L1 * arm.L1));
  for (var i = 0; i <= 64; i++) {
    var a = 2 * Math.PI * i / 64;
    circ.push([reach * Math.cos(a), reach * Math.sin(a), 0]);
  }
  this.line(circ, "#b0b0d0", 1, [4, 4]);
  this.line([[0, 0, 0], [0.3, 0, 0]], "#d62728", 2);
  this.line([[0, 0, 0], [0, 0.3, 0]], "#2ca02c", 2);
  this.line([[0, 0, 0], [0, 0, 0.3]], "#1f77b4", 2);
  // True ball path (whole flight) and the part flown so far.
  var path = [], sofar = [], tEnd = tr.end_time;
  for (var j = 0; j <= 100; j++) path.push(ballAt(tr, tEnd * j / 100));
  for (var j2 = 0; j2 <= 60; j2++) sofar.push(ballAt(tr, t * j2 / 60));
  this.line(path, "#cccccc", 1);
  this.line(sofar, "#888888", 2);
  // Measurements seen so far.
  for (var m = 0; m <= k; m++) if (tr.valid[m]) this.dot(tr.measured[m], "#9467bd", 2);
  // Predicted path from this frame's coefficients.
  if (tr.pred_ok[k]) {
    this.line(predictedPath(tr.coef[k], tr.t_ref[k], t, t + 1.5, 60), "#ff7f0e", 2, [6, 4]);
  }
  // End-effector trail and the arm from FK of the logged q.
  var trail = [];
  for (var e = 0; e <= k; e++) trail.push(armPoints(arm, tr.q[e])[3]);
  this.line(trail, "#17becf", 1.5);
  var pts = armPoints(arm, tr.q[k]);
  this.line(pts, "#333333", 6);
  for (var n = 0; n < pts.length; n++) this.dot(pts[n], n === 3 ? "#17becf" : "#333333", n === 3 ? 5 : 4);
  // Catch point chosen by the strategy, and the actual catch.
  if (tr.has_catch_point[k]) this.dot(tr.catch_point[k], "#2ca02c", 6);
  if (tr.caught && t >= tr.catch_time) this.dot(tr.catch_ball, "#ffd700", 8);
  this.dot(ballAt(tr, t), "#d62728", 7);
  // Text overlay.
  g.fillStyle = "#222222";
  g.font = "13px sans-serif";
  var d = Math.hypot(pts[3][0] - ballAt(tr, t)[0], pts[3][1] - ballAt(tr, t)[1], pts[3][2] - ballAt(tr, t)[2]);
  g.fillText(tr.label, 10, 18);
  g.fillText("t = " + t.toFixed(3) + " s   frame " + k + "/" + (tr.t.length - 1) +
             "   status " + this.data.status_names[tr.status[k]] +
             "   ball-hand " + (100 * d).toFixed(1) + " cm", 10, 36);
  g.fillText(tr.caught ? ("caught at " + tr.catch_time.toFixed(3) + " s") :
             ("missed: closest " + (100 * tr.min_distance).toFixed(1) + " cm"), 10, 54);
  var legend = [["ball", "#d62728"], ["measured", "#9467bd"], ["predicted", "#ff7f0e"],
                ["catch point", "#2ca02c"], ["end-effector", "#17becf"], ["caught here", "#ffd700"]];
  for (var l = 0; l < legend.length; l++) {
    g.fillStyle = legend[l][1];
    g.fillRect(W - 120, 10 + 16 * l, 10, 10);
    g.fillStyle = "#222222";
    g.fillText(legend[l][0], W - 105, 19 + 16 * l);
  }
  if (this.ui.slider) this.ui.slider.value = String(k);
};

Viewer.prototype.select = function (index) {
  this.trial = index;
  this.frame = 0;
  var n = this.data.trials[index].t.length;
  if (this.ui.slider) { this.ui.slider.max = String(n - 1); this.ui.slider.value = "0"; }
  this.draw();
};

Viewer.prototype.play = function () {
  var self = this;
  if (this.playing !== null) { clearInterval(this.playing); this.playing = null; return; }
  var tr = this.data.trials[this.trial];
  if (this.frame >= tr.t.length - 1) this.frame = 0;
  var dtMs = 1000 * (tr.t.length > 1 ? tr.t[1] - tr.t[0] : 0.033) * 2;  // half speed
  this.playing = setInterval(function () {
    if (self.frame >= self.data.trials[self.trial].t.length - 1) {
      clearInterval(self.playing); self.playing = null; return;
    }
    self.frame += 1;
    self.draw();
  }, Math.max(15, dtMs));
};

Viewer.prototype.attach = function () {
  var self = this, drag = null;
  this.canvas.addEventListener("mousedown", function (ev) { drag = [ev.clientX, ev.clientY]; });
  window.addEventListener("mouseup", function () { drag = null; });
  window.addEventListener("mousemove", function (ev) {
    if (drag === null) return;
    self.yaw += (ev.clientX - drag[0]) * 0.01;
    self.pitch = Math.max(-1.5, Math.min(1.5, self.pitch + (ev.clientY - drag[1]) * 0.01));
    drag = [ev.clientX, ev.clientY];
    self.draw();
  });
  this.canvas.addEventListener("wheel", function (ev) {
    ev.preventDefault();
    self.zoom = Math.max(0.3, Math.min(6, self.zoom * (ev.deltaY < 0 ? 1.1 : 1 / 1.1)));
    self.draw();
  }, { passive: false });
  if (this.ui.slider) this.ui.slider.addEventListener("input", function () {
    self.frame = parseInt(self.ui.slider.value, 10); self.draw();
  });
  if (this.ui.play) this.ui.play.addEventListener("click", function () { self.play(); });
  if (this.ui.select) this.ui.select.addEventListener("change", function () {
    self.select(parseInt(self.ui.select.value, 10));
  });
};

function inkPixels(canvas) {
  // Count non-white pixels (a self-check the report's tests read from the DOM).
  var img = canvas.getContext("2d").getImageData(0, 0, canvas.width, canvas.height).data, n = 0;
  for (var i = 0; i < img.length; i += 4) if (img[i] < 250 || img[i + 1] < 250 || img[i + 2] < 250) n++;
  return n;
}

function startReplay() {
  var el = document.getElementById("replay-data");
  var canvas = document.getElementById("replay-canvas");
  if (!el || !canvas) return;
  var data = JSON.parse(el.textContent);
  if (!data.trials.length) return;
  var select = document.getElementById("replay-trial");
  for (var i = 0; i < data.trials.length; i++) {
    var opt = document.createElement("option");
    opt.value = String(i);
    opt.textContent = data.trials[i].label;
    select.appendChild(opt);
  }
  var viewer = new Viewer(canvas, data, {
    slider: document.getElementById("replay-frame"),
    play: document.getElementById("replay-play"),
    select: select
  });
  viewer.attach();
  viewer.select(0);
  // Show the last frame first: the whole story at a glance.
  viewer.frame = data.trials[0].t.length - 1;
  viewer.draw();
  document.body.setAttribute("data-replay-frames", String(data.trials[0].t.length));
  document.body.setAttribute("data-replay-pixels", String(inkPixels(canvas)));
  window.ballcatchViewer = viewer;
}

if (typeof module !== "undefined" && module.exports) {
  module.exports = { armPoints: armPoints, predictedPath: predictedPath, ballAt: ballAt };
}
