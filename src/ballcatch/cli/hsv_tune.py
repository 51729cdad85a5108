"""``ballcatch hsv-tune``: tune the colour thresholds on a frame in a local web page."""

from __future__ import annotations

from pathlib import Path

from ballcatch.cli.common import UsageError, nonnegative_int, writable_output


def register(sub) -> None:
    p = sub.add_parser(
        "hsv-tune", help="tune HSV thresholds on a frame with sliders (local web page)",
        description="Serve a page on http://127.0.0.1:PORT/ with sliders for the six HSV "
        "bounds, the live mask and the detection overlay; Save writes the preset JSON.")
    p.add_argument("frame", metavar="FRAME", help="colour image to tune on")
    p.add_argument("--port", type=nonnegative_int, default=8765,
                   help="port on 127.0.0.1 (default 8765; 0 = any free port)")
    p.add_argument("--preset-out", default="hsv_preset.json", metavar="FILE",
                   help="where Save writes the preset (default hsv_preset.json)")
    p.add_argument("--hsv", default="blue", metavar="PRESET|H1,H2,S1,S2,V1,V2",
                   help="starting thresholds (default blue)")
    p.set_defaults(func=run)


def run(args) -> int:
    from ballcatch.perception.frames_io import read_bgr
    from ballcatch.perception.hsv import HSVRange, load_preset
    from ballcatch.perception.hsv_tuner import TunerState, make_server

    if args.port > 65535:
        raise UsageError(f"--port must be <= 65535, got {args.port}")
    try:
        bgr = read_bgr(args.frame)
        hsv = load_preset(args.hsv) if Path(args.hsv).is_file() else HSVRange.parse(args.hsv)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    out = writable_output(args.preset_out)
    try:
        server = make_server(TunerState(bgr, hsv, out), args.port)
    except OSError as exc:
        raise UsageError(f"cannot listen on 127.0.0.1:{args.port}: {exc.strerror or exc}") from None
    host, port = server.server_address[:2]
    print(f"HSV tuning for {args.frame} at http://{host}:{port}/ (Ctrl-C to stop); "
          f"Save writes {out}", flush=True)
    try:
        server.serve_forever()
    finally:
        server.server_close()
    return 0
