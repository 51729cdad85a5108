"""Where the real recordings live (read-only, never copied into the repository)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]


def _realsense_root() -> Path:
    root = Path(os.environ.get("BALLCATCH_SHARED_DATA", REPO.parent / "shared" / "data"))
    return root / "realsense_throws"


@pytest.fixture(scope="session")
def realsense_root() -> Path:
    root = _realsense_root()
    if not root.is_dir():
        pytest.fail(f"real ROS 2 bags not found at {root} (set BALLCATCH_SHARED_DATA to the "
                    "folder holding realsense_throws/)")
    return root


@pytest.fixture(scope="session")
def realsense_bags(realsense_root: Path) -> dict[str, Path]:
    """{folder name: bag directory} of every real bag."""
    bags = {p.name: p for p in sorted(realsense_root.iterdir()) if (p / "metadata.yaml").is_file()}
    assert len(bags) == 23, f"expected the 23 bags of shared/data/README.md, found {len(bags)}"
    return bags
