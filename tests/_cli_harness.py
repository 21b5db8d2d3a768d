"""Run ``flexarm.cli.main(argv)`` in-process and check the command line's contract.

The contract (``flexarm/cli.py``): exit 0 or 2 (1 only for an internal failure, which no
input may cause); exit 2 is exactly one ``flexarm: error:`` line on stderr; exit 0 writes
only ``flexarm: warning:`` / ``flexarm: note:`` lines there; never a traceback; a failed
run leaves no file behind except one its message names (the partial log of a diverged
simulation).
"""

from __future__ import annotations

import contextlib
import io
import os
import shutil
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flexarm.cli import main

REPO = Path(__file__).resolve().parent.parent
PLANAR = (REPO / "src/flexarm/robot/presets/planar-2link.yaml").read_text(encoding="utf-8")


@dataclass
class Result:
    """What one in-process run printed and left behind."""

    argv: list[str]
    rc: int
    out: str
    err: str
    new: list[Path]

    @property
    def err_lines(self) -> list[str]:
        return [ln for ln in self.err.splitlines() if ln.strip()]

    @property
    def warnings(self) -> list[str]:
        return [ln for ln in self.err_lines if ln.startswith("flexarm: warning:")]


def _tree(root: Path) -> set[Path]:
    out = set()
    for dirpath, dirnames, filenames in os.walk(root):
        d = Path(dirpath)
        out.update(d / n for n in dirnames)
        out.update(d / n for n in filenames)
    return out


def run(argv: list[str], root: Path) -> Result:
    """``main(argv)`` with stdout/stderr captured; ``new``: paths under ``root`` it created."""
    before = _tree(root)
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(list(argv))
    new = sorted(_tree(root) - before)
    return Result(list(argv), rc, out.getvalue(), err.getvalue(), new)


def check_contract(r: Result) -> None:
    """Assert the contract of the module docstring for one run."""
    where = f"flexarm {' '.join(r.argv)!r} -> {r.rc}\nstderr: {r.err[-2000:]}"
    assert r.rc in (0, 2), where
    assert "Traceback" not in r.err and "Traceback" not in r.out, where
    if r.rc == 2:
        assert len(r.err_lines) == 1, where
        assert r.err_lines[0].startswith("flexarm: error: "), where
        line = r.err_lines[0]
        kept = [p for p in r.new if p.is_file() and ("/".join(p.parts[-2:]) in line or any(
            f"{a}/" in line for a in p.parents))]
        left = [p for p in r.new if p not in kept
                and not (p.is_dir() and any(k.is_relative_to(p) for k in kept))]
        assert not left, f"{where}\nleft behind: {left}"
    else:
        for ln in r.err_lines:
            assert ln.startswith(("flexarm: warning: ", "flexarm: note: ")), where


def clean(r: Result) -> None:
    """Remove what a run created (deepest first), so that the next run sees the same tree."""
    for p in sorted(r.new, key=lambda q: len(q.parts), reverse=True):
        if p.is_dir() and not p.is_symlink():
            shutil.rmtree(p, ignore_errors=True)
        elif p.exists() or p.is_symlink():
            p.unlink()


def unwritable_dir() -> str | None:
    """A folder no probe file can be created in, for this user (root too): ``/sys`` on
    Linux, else a read-only folder when not root; None if there is none."""
    for cand in ("/sys", "/proc"):
        if os.path.isdir(cand):
            try:
                fd, p = tempfile.mkstemp(dir=cand)
            except OSError:
                return cand
            os.close(fd)
            os.unlink(p)
    return None


def make_workspace(root: Path) -> dict[str, str]:
    """Fixture files of the contract tests under ``root``; returns name -> absolute path."""
    root.mkdir(parents=True, exist_ok=True)
    f = {}

    def put(name: str, data: bytes | str) -> str:
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        (p.write_bytes if isinstance(data, bytes) else p.write_text)(data)
        f[name] = str(p)
        return str(p)

    put("afile", "just a file\n")
    (root / "adir").mkdir(exist_ok=True)
    f["adir"] = str(root / "adir")
    rng = np.random.default_rng(0)
    put("binary.yaml", bytes(rng.integers(0, 256, 2000, dtype=np.uint8)))
    put("planar.yaml", PLANAR)
    import yaml

    d = yaml.safe_load(PLANAR)
    thirteen = dict(d, joints=[d["joints"][0]] * 13, home=[0.0] * 13)
    put("thirteen.yaml", yaml.safe_dump(thirteen))
    huge = yaml.safe_load(PLANAR)
    huge["joints"][0]["link"]["length"] = 1e30
    put("length1e30.yaml", yaml.safe_dump(huge))
    far = yaml.safe_load(PLANAR)  # a 6e7 m forearm: M(q) singular to working precision
    far["joints"][1]["link"]["length"] = 61644191.0
    put("far-elbow.yaml", yaml.safe_dump(far))
    stiff = yaml.safe_load(PLANAR)
    for j in stiff["joints"]:
        j["link"]["section"]["EI_in"] = j["link"]["section"]["EI_out"] = 1e5
    put("stiff.yaml", yaml.safe_dump(stiff))
    for j in stiff["joints"]:  # first bending mode about 22 MHz: explicit steps of ~10 ns
        j["link"]["section"]["EI_in"] = j["link"]["section"]["EI_out"] = 1e14
    put("vstiff.yaml", yaml.safe_dump(stiff))
    limited = yaml.safe_load(PLANAR)
    for j in limited["joints"]:
        j["motor"] = {"torque_limit": 5.0}
    put("limited.yaml", yaml.safe_dump(limited))
    buckle = yaml.safe_load(PLANAR)  # gravity pushing the hanging arm up: it buckles
    buckle["gravity"] = [0.0, 5000.0, 0.0]
    put("buckle.yaml", yaml.safe_dump(buckle))
    damp = yaml.safe_load(PLANAR)
    damp["joints"][0]["link"]["damping"] = [1.5, "x"]
    put("damping.yaml", yaml.safe_dump(damp))
    put("nan.csv", "t,u1,u2\n0,1,nan\n1,2,3\n")
    put("inf.csv", "t,u1,u2\n0,1,inf\n1,2,3\n")
    put("text.csv", "t,u1,u2\n0,1,abc\n1,2,3\n")
    put("empty.csv", "")
    t = np.arange(600) * 0.01
    u = rng.standard_normal(600)
    y = np.convolve(u, [0.0, 0.5, 0.3], "full")[:600] + 0.01 * rng.standard_normal(600)
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack([t, u, y]), delimiter=",", header="t,u1,y1", comments="")
    put("record.csv", buf.getvalue())
    u2 = 0.05 * rng.standard_normal((300, 2))
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack([t[:300], u2]), delimiter=",", header="time,tau_a,tau_b",
               comments="")
    put("torques.csv", buf.getvalue())
    np.savez(root / "torques.npz", time=t[:300], u=u2, y=u2,
             input_names=np.array(["u1", "u2"]), output_names=np.array(["y1", "y2"]))
    f["torques.npz"] = str(root / "torques.npz")
    put("spec.yaml", "robot: planar-2link\nrun: modes\nparameters:\n"
                     "  joints[1].link.payload.mass: {values: [0.1, 0.2]}\n")
    put("targets.yaml", (REPO / "examples/dma_link_targets.yaml").read_text())
    return f


def make_model_and_log(root: Path, f: dict[str, str]) -> None:
    """A saved identified model and a simulation log (made with the CLI itself)."""
    r = run(["identify", f["record.csv"], "--inputs", "u1", "--outputs", "y1", "--order", "2",
             "--save", str(root / "model.npz"), "--json"], root)
    assert r.rc == 0, r.err
    f["model.npz"] = str(root / "model.npz")
    r = run(["simulate", "--robot", "planar-2link", "--duration", "0.1", "--out",
             str(root / "log"), "--json"], root)
    assert r.rc == 0, r.err
    f["log.csv"] = str(root / "log" / "simulation.csv")
