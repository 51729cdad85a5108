"""Progress output: a redrawn bar on a terminal, plain log lines otherwise."""

import io

from ballcatch.study.progress import Progress


class _Tty(io.StringIO):
    def isatty(self):
        return True


def test_terminal_gets_a_bar_redrawn_in_place():
    s = _Tty()
    p = Progress(s)
    p.start(2, 10)
    p.advance(1, 5)
    p.advance(1, 5)
    p.finish()
    p.log("done")
    out = s.getvalue()
    assert out.count("\r[") == 3 and "[###############...............] 1/2 cells" in out
    assert out.endswith("(100%), 0.0 s\x1b[K\nstudy: done\n")


def test_pipe_gets_log_lines_at_most_every_few_seconds_and_the_last_one():
    s = io.StringIO()
    p = Progress(s, log_every=3600)
    p.start(3, 30)
    p.advance(1, 10)  # within log_every of the start line: not logged
    p.advance(2, 20)  # the last one: always logged
    p.finish()
    lines = s.getvalue().splitlines()
    assert lines == ["study: 0/3 cells, 0/30 trials (0%), 0.0 s",
                     "study: 3/3 cells, 30/30 trials (100%), 0.0 s"]
    assert "\r" not in s.getvalue()
