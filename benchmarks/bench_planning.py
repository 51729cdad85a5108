"""Cost of one control step: Ruckig replanning vs differential-kinematics velocity control.

Both run for one 3-joint arm in the same loop, interleaved in blocks so they
see the same machine load; each call is timed alone (perf_counter_ns) and the
median is reported. The target moves every call, so Ruckig recalculates its
trajectory on every step (the worst case of online replanning).

    python3 benchmarks/bench_planning.py [--calls 5000] [--seed 0]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np
import ruckig

from ballcatch.planning import RuckigReplanner
from ballcatch.robot import CYTON_3DOF_REALISTIC, STANDARD_POSE, forward, inverse_jacobian

try:  # the lead's control module (SPEC §3.3); the formula written out is timed as well
    from ballcatch.control import VelocityController, integrate

    CONTROL = "ballcatch.control.VelocityController(jinv) + integrate"
except ImportError:  # pragma: no cover - only before ballcatch.control exists
    VelocityController = integrate = None
    CONTROL = "J^-1 + speed scaling + Euler (formula)"

ARM = CYTON_3DOF_REALISTIC
DT = 1.0 / 30.0


def velocity_step_formula(q, target):
    """q̇ = J⁻¹(q)·v_e, v_e = (p* − x_e)/Δt; k = min_i(q̇max_i/|q̇_i|) if over; Euler; clamp."""
    ve = (target - forward(ARM, q)) / DT
    qd = inverse_jacobian(ARM, q) @ ve
    ratio = np.max(np.abs(qd) / ARM.max_speed)
    if ratio > 1.0:
        qd = qd / ratio
    return np.clip(q + qd * DT, ARM.q_min, ARM.q_max)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=5000, help="timed calls per method (>= 1000)")
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    calls = max(args.calls, 1000)
    rng = np.random.default_rng(args.seed)

    # Ruckig: our wrapper and the bare library call, fed back their own output.
    rp = RuckigReplanner.from_arm(ARM, DT)
    rp_pred = RuckigReplanner(dofs=3, dt=DT, vmax=ARM.max_speed, amax=ARM.max_accel,
                              jmax=ARM.max_jerk, predict_target=True)
    pred_state = [STANDARD_POSE.copy(), np.zeros(3), np.zeros(3)]
    target_qd = rng.uniform(-0.3, 0.3, (calls + 400, 3)) * ARM.max_speed
    state = [STANDARD_POSE.copy(), np.zeros(3), np.zeros(3)]
    otg = ruckig.Ruckig(3, DT)
    inp, out = ruckig.InputParameter(3), ruckig.OutputParameter(3)
    inp.max_velocity, inp.max_acceleration = ARM.max_speed.tolist(), ARM.max_accel.tolist()
    inp.max_jerk = ARM.max_jerk.tolist()
    inp.current_position = STANDARD_POSE.tolist()
    inp.current_velocity = inp.current_acceleration = [0.0, 0.0, 0.0]
    targets_q = STANDARD_POSE + rng.uniform(-0.6, 0.6, (calls + 400, 3))

    # Velocity control: a target point moving around the arm's workspace.
    ctrl = VelocityController(method="jinv") if VelocityController else None
    q_vel = STANDARD_POSE[None, :].copy()
    p0 = forward(ARM, STANDARD_POSE)
    targets_p = p0 + rng.uniform(-0.15, 0.15, (calls + 400, 3))
    move = np.array([True])

    q_formula = STANDARD_POSE.copy()
    times = {"ruckig": [], "ruckig_raw": [], "ruckig_pred": [], "velocity": [], "formula": []}
    recalcs = 0

    def ruckig_step(k):
        nonlocal state
        q, qd, qdd, _ = rp.step(state[0], state[1], state[2], targets_q[k])
        state = [q, qd, qdd]

    def ruckig_pred(k):
        nonlocal pred_state
        q, qd, qdd, _ = rp_pred.step(*pred_state, targets_q[k], target_qd[k])
        pred_state = [q, qd, qdd]

    def ruckig_raw(k):
        nonlocal recalcs
        inp.target_position = targets_q[k].tolist()
        otg.update(inp, out)
        out.pass_to_input(inp)
        recalcs += out.new_calculation

    def velocity_step(k):
        nonlocal q_vel
        if ctrl is not None:
            qd = ctrl.command(ARM, q_vel, targets_p[k][None, :], move, DT, ARM.max_speed)
            q_vel = integrate(ARM, q_vel, qd, DT)
        else:
            q_vel = velocity_step_formula(q_vel[0], targets_p[k])[None, :]

    def formula_step(k):
        nonlocal q_formula
        q_formula = velocity_step_formula(q_formula, targets_p[k])

    funcs = {"ruckig": ruckig_step, "ruckig_raw": ruckig_raw, "ruckig_pred": ruckig_pred,
             "velocity": velocity_step, "formula": formula_step}
    for k in range(200):  # warm-up
        for f in funcs.values():
            f(k)
    recalcs = 0
    time_interleaved(funcs, times, calls)
    report(times, recalcs)


def time_interleaved(funcs: dict, times: dict, calls: int, block: int = 100) -> None:
    """Append each call's duration (ns) to ``times[name]``: blocks of ``block`` calls per
    method in turn (the same machine conditions for all), inputs 200 … 200 + calls."""
    clock = time.perf_counter_ns
    for start in range(200, 200 + calls, block):
        for name, f in funcs.items():
            ts = times[name]
            for k in range(start, start + block):
                t0 = clock()
                f(k)
                ts.append(clock() - t0)


def report(times: dict, recalcs: int) -> None:
    """Print the medians (µs), IQRs and ratios of the timed methods."""
    med = {k: statistics.median(v) / 1000.0 for k, v in times.items()}
    q1q3 = {k: np.percentile(np.array(v) / 1000.0, [25, 75]) for k, v in times.items()}
    n = len(times["ruckig"])
    print(f"one control step, 3 joints, dt = {DT:.4f} s, {n} timed calls each "
          f"(arm {ARM.name}; ruckig {ruckig.__version__}; numpy {np.__version__})")
    print(f"  ruckig recalculated on {recalcs}/{n} raw calls (moving target)")
    rows = [
        ("RuckigReplanner.step (ballcatch wrapper)", "ruckig"),
        ("ruckig.Ruckig.update (bare library)", "ruckig_raw"),
        ("RuckigReplanner.step, predict_target=True (moving target, intercept)", "ruckig_pred"),
        (f"velocity control: {CONTROL}", "velocity"),
        ("velocity control: J^-1 formula (robot.inverse_jacobian/forward, 1 arm)", "formula"),
    ]
    for label, key in rows:
        lo, hi = q1q3[key]
        print(f"  {label:<72} median {med[key]:8.2f} us  (IQR {lo:.2f}-{hi:.2f})")
    print(f"  ratio RuckigReplanner.step / velocity control: {med['ruckig'] / med['velocity']:.2f}")
    raw_ratio = med["ruckig_raw"] / med["velocity"]
    print(f"  ratio bare ruckig update / velocity control:  {raw_ratio:.2f}")
    print(f"  ratio RuckigReplanner.step / J^-1 formula:     {med['ruckig'] / med['formula']:.2f}")
    print(f"  control period budget at 30 Hz: {DT * 1e6:.0f} us; at 120 Hz: {1e6 / 120:.0f} us")


if __name__ == "__main__":
    main()
