"""The study's cost model (ETA and schedule): the measured ordering of what is slow."""

from ballcatch.study.cost import trial_ms
from ballcatch.study.design import Cell, cell_id
from ballcatch.study.execute import make_tasks


def test_cost_follows_the_measured_order_of_strategies_estimators_and_hosts():
    # measured on this machine (study/cost.py): uncertain >> time-aware > closest-point
    for rate in (30.0, 120.0):
        assert trial_ms("uncertain", rate) > 5 * trial_ms("time-aware", rate)
        assert trial_ms("time-aware", rate) > 3 * trial_ms("closest-point", rate)
        assert trial_ms("closest-point", rate, estimator="auto") > 20 * trial_ms(
            "closest-point", rate, estimator="kf")
        assert trial_ms("closest-point", rate, estimator="ekf-drag-adapt+gate") > trial_ms(
            "closest-point", rate, estimator="kf")
    assert trial_ms("uncertain", 120.0) > 3 * trial_ms("uncertain", 30.0)
    assert trial_ms("closest-point", 30.0, motion="quintic") > 5 * trial_ms(
        "closest-point", 30.0, motion="trapezoid")
    assert trial_ms("closest-point", 30.0, world="mujoco") > 50 * trial_ms("closest-point", 30.0)


def _cell(strategy, rate, estimator):
    levels = dict(strategy=strategy, timing="at-once", rate=rate, noise=0.01, pose="standard",
                  limits="cyton", grid="centred", estimator=estimator, motion="velocity",
                  drag="none", world="kinematic")
    return Cell(cell_id(levels), **levels)


def test_tasks_run_slowest_first_by_the_cost_model():
    cells = [_cell("closest-point", 120.0, "ls"), _cell("uncertain", 30.0, "kf"),
             _cell("time-aware", 120.0, "kf"), _cell("closest-point", 30.0, "auto")]
    order = [(t.strategy, t.rate, t.estimator) for t in make_tasks(cells, 0, None)]
    # uncertain at 30 Hz (17 ms a trial) before closest-point/auto (18 ms at 30 Hz is close:
    # both before time-aware at 120 Hz, 5.6 ms) before closest-point/ls at 120 Hz (0.6 ms)
    assert order[2:] == [("time-aware", 120.0, "kf"), ("closest-point", 120.0, "ls")]
    assert {order[0][0], order[1][0]} == {"uncertain", "closest-point"}
