"""``ballcatch throws``: the study's throw set and its ranges of phi, theta, v0."""

from __future__ import annotations

from ballcatch.cli.common import UsageError, finite_float, print_json
from ballcatch.throws import GRID_Y_RANGES, landing_grid


def register(sub) -> None:
    p = sub.add_parser("throws", help="print the landing-grid throw set and its ranges",
                       description="The 15 x 21 landing grid (SPEC §4): start (0, 4, 0), flight "
                       "time 1 s, landing at z = 0 with x in [-0.7, 0.7] and y in the given "
                       "range; prints the count and the ranges of phi, theta (deg) and v0 (m/s).")
    p.add_argument("--y-range", nargs=2, type=finite_float, metavar=("LO", "HI"),
                   default=GRID_Y_RANGES["centred"],
                   help="landing y range in m (default -1 1; the shifted set is -0.7 1.3)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=run)


def run(args) -> int:
    lo, hi = args.y_range
    if not lo < hi:
        raise UsageError(f"--y-range needs LO < HI, got {lo:g} {hi:g}")
    ts = landing_grid((lo, hi))
    r = ts.ranges()
    r["y_range_m"] = [lo, hi]
    r["x_range_m"] = list(ts.meta["x_range"])
    r["grid"] = [ts.meta["nx"], ts.meta["ny"]]
    if args.json:
        print_json(r)
        return 0
    print(f"{r['count']} throws: {r['grid'][0]} x {r['grid'][1]} landing grid, "
          f"x in [{r['x_range_m'][0]:g}, {r['x_range_m'][1]:g}] m, y in [{lo:g}, {hi:g}] m, flight time 1 s")
    print(f"  phi   (heading)   [{r['phi_deg'][0]:7.3f}, {r['phi_deg'][1]:7.3f}] deg")
    print(f"  theta (elevation) [{r['theta_deg'][0]:7.3f}, {r['theta_deg'][1]:7.3f}] deg")
    print(f"  v0    (speed)     [{r['v0_m_s'][0]:7.3f}, {r['v0_m_s'][1]:7.3f}] m/s")
    return 0
