"""Where the DaISy records are: FLEXARM_DAISY, ../shared/data/daisy, /work/shared/data/daisy."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent

#: name -> (inputs, outputs, customary order)
RECORDS = {
    "cd_player_arm": (["u1", "u2"], ["y1", "y2"], 8),
    "steam_generator": (["u1", "u2", "u3", "u4"], ["y1", "y2", "y3", "y4"], 9),
    "evaporator": (["u1", "u2", "u3"], ["y1", "y2", "y3"], 4),
    "cstr": (["u"], ["y1", "y2"], 5),
}


def daisy_dir() -> Path | None:
    for cand in (os.environ.get("FLEXARM_DAISY"), ROOT.parent / "shared" / "data" / "daisy",
                 Path("/work/shared/data/daisy")):
        if cand and (Path(cand) / "cd_player_arm.csv").is_file():
            return Path(cand)
    return None


def daisy_file(name: str) -> Path:
    d = daisy_dir()
    if d is None:
        pytest.skip("DaISy records not found (set FLEXARM_DAISY or provide "
                    "../shared/data/daisy)")
    return d / f"{name}.csv"
