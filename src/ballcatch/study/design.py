"""The study's factorial design (SPEC §9): factors, levels, cells, groups, seeds.

A *cell* is one combination of factor levels; it holds one trial per throw of
its landing grid. A cell's id is a hash of its canonical levels (factor names
and level values, :func:`cell_id`), never a position in a registry: registering
a new strategy or estimator, or selecting another subset of the factorial,
leaves every cell's id — and its trials' seeds — unchanged. Trial ``i`` of cell
``c`` in a study with seed ``s`` has the noise seed
``ballcatch.rng.derive_seed(s, k, i)`` with ``k`` = :attr:`Cell.seed_id`, the hash of the
cell's *condition* only (:data:`CONDITION_FACTORS`: what changes the measurements — rate,
noise, grid, drag; not strategy, timing, estimator, motion, pose, limits or world): every
series measured in the same condition sees the same noise per throw (common random
numbers), and any trial can be re-run alone from its recorded seed.
Cells are *ordered* (tables, reports) by their position in the factorial over the
valid levels (:attr:`Cell.order`), which is display only.

Cells sharing (strategy, timing, rate, estimator, motion, drag) share a
:class:`~ballcatch.sim.SimConfig` and are simulated together in one
``simulate_batch`` call (a *group*).
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field

import numpy as np

from ballcatch.estimation import ESTIMATORS
from ballcatch.perception.measurement import FRAME_RATES, NOISE_LEVELS
from ballcatch.rng import derive_seed
from ballcatch.sim.motion import MOTIONS
from ballcatch.strategies import STRATEGIES, TIMINGS
from ballcatch.study.conditions import BY_CONDITION
from ballcatch.throws.drag import BALLS

#: Factor names, in display order (most significant first).
FACTORS: tuple[str, ...] = ("strategy", "timing", "rate", "noise", "pose", "limits", "grid",
                            "estimator", "motion", "drag", "world")

#: Factors that are part of the SimConfig (with strategy, timing and rate: the group key).
GROUP_FACTORS: tuple[str, ...] = ("strategy", "timing", "rate", "estimator", "motion", "drag",
                                  "world")

#: Factors that change what the camera measures (the *condition*): a trial's noise seed
#: derives from these levels only (:func:`condition_id`), so strategies, estimators,
#: timings, motions, poses, limits and worlds compared in one condition get the same draws.
#: A new factor that changes the throws or the perception (a throw file, a camera) belongs here.
CONDITION_FACTORS: tuple[str, ...] = ("rate", "noise", "grid", "drag")

#: Levels of the drag factor: the drag-free parabola, then every ball preset.
DRAG_LEVELS: tuple[str, ...] = ("none", *BALLS)

#: Levels of the world factor: the kinematic world, or MuJoCo physics (``ballcatch.physics``).
WORLD_LEVELS: tuple[str, ...] = ("kinematic", "mujoco")

#: Factors whose levels are numbers (parsed as floats and compared by value).
NUMERIC_FACTORS = frozenset({"rate", "noise"})

#: Number of throws of the study's landing grid (15 x 21).
GRID_THROWS = 315


def valid_levels() -> dict[str, tuple]:
    """Every level each factor may take. Strategies come from the registry (new ones append)."""
    return {
        "strategy": tuple(STRATEGIES),
        "timing": tuple(TIMINGS),
        "rate": tuple(float(r) for r in FRAME_RATES),
        "noise": tuple(float(n) for n in NOISE_LEVELS),
        "pose": ("standard", "manipulability"),
        "limits": ("cyton", "relaxed"),
        "grid": ("centred", "shifted"),
        "estimator": (*ESTIMATORS, BY_CONDITION),
        "motion": tuple(MOTIONS),
        "drag": DRAG_LEVELS,
        "world": WORLD_LEVELS,
    }


#: The default study: the full factorial of SPEC §9 (320 cells, 100,800 trials).
DEFAULT_LEVELS: dict[str, tuple] = {
    "strategy": ("fixed-height", "closest-point"),
    "timing": ("wait", "at-once"),
    "rate": (30.0, 120.0),
    "noise": (0.0, 0.01, 0.025, 0.05, 0.1),
    "pose": ("standard", "manipulability"),
    "limits": ("cyton", "relaxed"),
    "grid": ("centred", "shifted"),
    "estimator": ("ls",),
    "motion": ("velocity",),
    "drag": ("none",),
    "world": ("kinematic",),
}

#: ``--quick``: a small subset for a fast look (16 cells, 5,040 trials).
QUICK_LEVELS: dict[str, tuple] = {
    **DEFAULT_LEVELS,
    "noise": (0.0, 0.025),
    "pose": ("standard",),
    "limits": ("cyton",),
    "grid": ("centred",),
}

#: ``--preset compare`` (issue 8): the newer strategies and estimators, with and without drag
#: (``by-condition``: the estimator each condition's rule picks, issue 15).
#: Timing is a factor of the whole design, so every strategy runs both timings.
COMPARE_LEVELS: dict[str, tuple] = {
    **DEFAULT_LEVELS,
    "strategy": ("fixed-height", "closest-point", "time-aware", "uncertain"),
    "timing": ("wait", "at-once"),
    "estimator": ("ls", "kf", BY_CONDITION),
    "noise": (0.0, 0.01, 0.025),
    "rate": (30.0, 120.0),
    "pose": ("standard",),
    "limits": ("cyton",),
    "grid": ("centred",),
    "drag": ("none", "tennis"),
}

#: ``--preset control`` (issue 7): how the arm follows the target (velocity vs planners).
CONTROL_LEVELS: dict[str, tuple] = {
    **DEFAULT_LEVELS,
    "strategy": ("closest-point", "time-aware"),
    "timing": ("at-once",),
    "motion": ("velocity", "trapezoid", "ruckig"),
    "noise": (0.0, 0.01),
    "rate": (30.0, 120.0),
    "pose": ("standard",),
    "limits": ("cyton",),
    "grid": ("centred",),
}

#: ``--preset source`` (issue 14): the source study's setup, for its findings (the report's
#: findings section reads the frame-instant catch rule): both strategies and timings at
#: 30 and 120 Hz, every noise level, both start poses, Cyton limits, centred grid (80 cells).
SOURCE_LEVELS: dict[str, tuple] = {
    **DEFAULT_LEVELS,
    "limits": ("cyton",),
    "grid": ("centred",),
}

#: Named starting points for ``ballcatch study --preset`` (``--factors`` still overrides).
PRESETS: dict[str, dict[str, tuple]] = {
    "default": DEFAULT_LEVELS, "quick": QUICK_LEVELS, "compare": COMPARE_LEVELS,
    "control": CONTROL_LEVELS, "source": SOURCE_LEVELS,
}


def format_level(factor: str, value) -> str:
    """A level as the user types it (``30``, ``0.025``, ``closest-point``)."""
    return f"{value:g}" if factor in NUMERIC_FACTORS else str(value)


@dataclass(frozen=True)
class Cell:
    """One combination of factor levels, with its stable id (:func:`cell_id`) and its
    display position ``order`` in the factorial over the valid levels."""

    cell_id: int
    strategy: str
    timing: str
    rate: float
    noise: float
    pose: str
    limits: str
    grid: str
    estimator: str = "ls"
    motion: str = "velocity"
    drag: str = "none"
    world: str = "kinematic"

    @property
    def order(self) -> int:
        """Position in the full factorial over the valid levels (mixed radix, display only)."""
        return cell_order(self.levels())

    @property
    def group(self) -> tuple:
        """The (strategy, timing, rate, estimator, motion, drag, world) key: one batch call."""
        return tuple(getattr(self, f) for f in GROUP_FACTORS)

    @property
    def seed_id(self) -> int:
        """The id the trial seeds derive from: the cell's condition's
        (:func:`condition_id`), so every cell of one condition — any strategy, timing,
        estimator, motion, pose, limits or world — sees the same noise per throw."""
        return condition_id(self.levels())

    def levels(self) -> dict:
        return {f: getattr(self, f) for f in FACTORS}

    def label(self) -> str:
        return " ".join(f"{f}={format_level(f, getattr(self, f))}" for f in FACTORS)


def canonical_levels(levels: dict) -> dict:
    """The levels that identify a cell: factor name -> level as the user types it. The
    kinematic world is left out, so cells of designs from before the world factor keep
    their ids (and seeds)."""
    return {f: format_level(f, levels[f]) for f in FACTORS
            if not (f == "world" and levels.get(f, "kinematic") == "kinematic")}


def cell_id(levels: dict) -> int:
    """The stable id of the cell with these levels: the first 63 bits of the SHA-256 of
    its canonical levels (names and values; :func:`canonical_levels`)."""
    text = json.dumps(canonical_levels(levels), sort_keys=True, separators=(",", ":"))
    return int.from_bytes(hashlib.sha256(text.encode("utf-8")).digest()[:8], "big") >> 1


def condition_levels(levels: dict) -> dict:
    """The levels a trial's noise seed derives from (:data:`CONDITION_FACTORS`), as typed."""
    return {"condition": {f: format_level(f, levels[f]) for f in CONDITION_FACTORS}}


def condition_id(levels: dict) -> int:
    """The seed key of a condition: the first 63 bits of the SHA-256 of
    :func:`condition_levels` (never equal to a cell id's text, so no collision by design)."""
    text = json.dumps(condition_levels(levels), sort_keys=True, separators=(",", ":"))
    return int.from_bytes(hashlib.sha256(text.encode("utf-8")).digest()[:8], "big") >> 1


def cell_order(levels: dict) -> int:
    """Mixed-radix position of the levels over :func:`valid_levels` (display order only)."""
    valid = valid_levels()
    pos = 0
    for f in FACTORS:
        pos = pos * len(valid[f]) + valid[f].index(levels[f])
    return pos


def trial_seeds(study_seed: int, cid: int, throw_index: np.ndarray) -> np.ndarray:
    """``(n,)`` uint64 noise seeds of the trials ``throw_index`` ``(n,)`` of the cells whose
    :attr:`Cell.seed_id` is ``cid``."""
    return derive_seed(int(study_seed), int(cid), np.asarray(throw_index, dtype=np.int64))


@dataclass(frozen=True)
class StudyDesign:
    """Which cells and throws a study runs, and its seed.

    ``levels``: (factor, selected levels) pairs in :data:`FACTORS` order.
    ``throws``: indices into the 315-throw landing grid (None: all of them).
    """

    levels: tuple[tuple[str, tuple], ...] = tuple(DEFAULT_LEVELS.items())
    seed: int = 0
    throws: tuple[int, ...] | None = None
    meta: dict = field(default_factory=dict, compare=False)

    def __post_init__(self) -> None:
        lv = dict(self.levels)
        valid = valid_levels()
        if set(lv) != set(FACTORS):
            raise ValueError(f"a design needs levels for every factor: {', '.join(FACTORS)}")
        norm = []
        for f in FACTORS:
            vals = tuple(_canonical(f, v, valid[f]) for v in lv[f])
            if not vals:
                raise ValueError(f"factor {f} has no level selected")
            # Keep the canonical order and drop duplicates: the design is a set.
            vals = tuple(v for v in valid[f] if v in vals)
            norm.append((f, vals))
        object.__setattr__(self, "levels", tuple(norm))
        if not isinstance(self.seed, (int, np.integer)) or not 0 <= int(self.seed) < 2**63:
            raise ValueError(f"study seed must be an integer in [0, 2^63), got {self.seed!r}")
        object.__setattr__(self, "seed", int(self.seed))
        if self.throws is not None:
            t = tuple(sorted({int(i) for i in self.throws}))
            if not t or t[0] < 0 or t[-1] >= GRID_THROWS:
                raise ValueError(f"throw indices must be in [0, {GRID_THROWS - 1}], "
                                 f"got {self.throws!r}")
            object.__setattr__(self, "throws", t)

    def level(self, factor: str) -> tuple:
        return dict(self.levels)[factor]

    @property
    def throw_indices(self) -> np.ndarray:
        return np.arange(GRID_THROWS) if self.throws is None else np.array(self.throws)

    def cells(self) -> list[Cell]:
        """Every cell of the design, in factorial (display) order."""
        lv = dict(self.levels)
        combos = [()]
        for f in FACTORS:
            combos = [c + (v,) for c in combos for v in lv[f]]
        cells = [Cell(cell_id(dict(zip(FACTORS, c, strict=True))), *c) for c in combos]
        return cells

    @property
    def n_cells(self) -> int:
        return int(np.prod([len(v) for _, v in self.levels]))

    @property
    def n_trials(self) -> int:
        return self.n_cells * len(self.throw_indices)

    def groups(self, cells: list[Cell] | None = None) -> dict[tuple, list[Cell]]:
        """Cells grouped by :data:`GROUP_FACTORS`, in factorial order."""
        out: dict[tuple, list[Cell]] = {}
        for c in self.cells() if cells is None else cells:
            out.setdefault(c.group, []).append(c)
        return out

    def to_json(self) -> dict:
        return {"levels": {f: list(v) for f, v in self.levels}, "seed": self.seed,
                "throws": None if self.throws is None else list(self.throws)}

    @classmethod
    def from_json(cls, d: dict) -> StudyDesign:
        # Manifests written before a factor existed hold its default level.
        return cls(levels=tuple((f, tuple(d["levels"].get(f, DEFAULT_LEVELS[f])))
                                for f in FACTORS), seed=d["seed"],
                   throws=None if d.get("throws") is None else tuple(d["throws"]))

    def fingerprint(self) -> str:
        return json.dumps(self.to_json(), sort_keys=True)


def _canonical(factor: str, value, valid: tuple):
    """The canonical level equal to ``value``, or a ValueError listing the valid ones."""
    if factor in NUMERIC_FACTORS:
        try:
            x = float(value)
        except (TypeError, ValueError):
            x = None
        for v in valid:
            if x is not None and abs(x - v) <= 1e-12 * max(1.0, abs(v)):
                return v
    elif value in valid:
        return value
    shown = value if isinstance(value, str) else format_level(factor, value)
    raise ValueError(f"unknown {factor} {shown!r}; "
                     f"valid: {', '.join(format_level(factor, v) for v in valid)}")


def parse_factors(tokens: list[str], base: dict[str, tuple] | None = None) -> dict[str, tuple]:
    """Apply ``FACTOR=V1,V2`` tokens to ``base`` levels (default: :data:`DEFAULT_LEVELS`).

    Raises ValueError (one line, listing the valid names or values) on bad input.
    """
    levels = dict(DEFAULT_LEVELS if base is None else base)
    valid = valid_levels()
    seen = set()
    for tok in tokens:
        name, sep, values = tok.partition("=")
        name = name.strip()
        if not sep or not name:
            raise ValueError("factor restrictions look like FACTOR=V1,V2 (e.g. noise=0,0.01), "
                             f"got {tok!r}")
        if name not in valid:
            raise ValueError(f"unknown factor {name!r}; valid: {', '.join(FACTORS)}")
        if name in seen:
            raise ValueError(f"factor {name} given twice")
        seen.add(name)
        parts = [p.strip() for p in values.split(",") if p.strip()]
        if not parts:
            raise ValueError(f"factor {name} needs at least one value; valid: "
                             f"{', '.join(format_level(name, v) for v in valid[name])}")
        chosen = []
        for p in parts:
            v = _canonical(name, p, valid[name])
            if v not in chosen:
                chosen.append(v)
        levels[name] = tuple(v for v in valid[name] if v in chosen)
    return levels
