"""The README's commands run as printed from a fresh clone.

Every ``flexarm ...`` line of the README's shell blocks and every inline ``flexarm ...``
span is parsed by the real parser; the cheap ones run in-process in an empty folder holding
the repository's tracked ``examples/`` (what a fresh clone has), and must exit 0 within the
contract; the long ones (reproduce, sweep) are parsed and their files checked. Inline spans
with ALL-CAPS placeholders (``ARM.yaml``, ``RECORD.csv``) and the command table's option
templates are checked against the parser's option names.
"""

import re
import shlex
import shutil
import subprocess

import pytest

from flexarm.cli import build_parser
from tests._cli_harness import REPO, check_contract, run

README = (REPO / "README.md").read_text(encoding="utf-8")
RUN = {"link", "modes", "simulate", "identify", "model", "view", "experiment"}
PARSE_ONLY = {"reproduce", "sweep", "calibrate", "bench"}
PLACEHOLDER = re.compile(r"\b[A-Z][A-Z0-9_]{1,}\b")


def _shell_commands() -> list[str]:
    out = []
    for block in re.findall(r"```([a-z]*)\n(.*?)```", README, flags=re.S):
        lang, body = block
        if lang not in ("", "sh", "bash", "console", "shell"):
            continue
        for line in body.splitlines():
            line = line.strip().removeprefix("$ ")
            if line.startswith("flexarm "):
                out.append(line)
    return out


def _inline_commands() -> list[str]:
    prose = "\n".join(ln for ln in README.splitlines() if not ln.startswith("|"))
    prose = re.sub(r"```.*?```", "", prose, flags=re.S)
    return [c for c in re.findall(r"`(flexarm [^`]+)`", prose)]


def _table_rows() -> list[str]:
    return [re.search(r"`(flexarm [^`]+)`", ln).group(1).replace("\\|", "|")
            for ln in README.splitlines() if ln.startswith("| `flexarm ")]


SHELL = _shell_commands()
INLINE = _inline_commands()
TABLE = _table_rows()
SUB = build_parser()._subparsers._group_actions[0].choices


def test_the_readme_has_commands_to_check():
    assert len(SHELL) >= 5 and len(TABLE) == 11 and len(INLINE) >= 3


def _options(cmd: str) -> set[str]:
    return {o for a in SUB[cmd]._actions for o in a.option_strings}


@pytest.mark.parametrize("row", TABLE, ids=[r.split()[1] for r in TABLE])
def test_command_table_names_real_options(row):
    words = row.split()
    cmd = words[1]
    assert cmd in SUB, row
    named = set(re.findall(r"(--[a-z][a-z0-9-]*)", row))
    assert named <= _options(cmd), f"{row}: {sorted(named - _options(cmd))}"


@pytest.mark.parametrize("line", INLINE)
def test_inline_commands_parse(line):
    argv = shlex.split(line)[1:]
    if argv[0] == "COMMAND":
        return
    if PLACEHOLDER.search(line):
        named = {a for a in argv if a.startswith("--")}
        assert named <= _options(argv[0]), line
        return
    with pytest.raises(SystemExit) if "--help" in argv else _nothing():
        build_parser().parse_args(argv)


class _nothing:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


@pytest.fixture(scope="module")
def clone(tmp_path_factory):
    """An empty folder with the repository's tracked examples/ (a fresh clone's)."""
    root = tmp_path_factory.mktemp("clone")
    try:
        files = subprocess.run(["git", "ls-files", "examples"], cwd=REPO, capture_output=True,
                               text=True, check=True, timeout=30).stdout.split()
    except (OSError, subprocess.SubprocessError):
        files = [str(p.relative_to(REPO)) for p in (REPO / "examples").rglob("*")
                 if p.is_file()]
    for rel in files:
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy(REPO / rel, root / rel)
    return root


@pytest.mark.parametrize("line", SHELL)
def test_shell_commands_run_as_printed(clone, line, monkeypatch):
    argv = shlex.split(line, comments=True)[1:]
    monkeypatch.chdir(clone)
    if argv[0] in PARSE_ONLY:
        args = build_parser().parse_args(argv)
        robot = getattr(args, "robot", None)
        if robot and robot.endswith((".yaml", ".yml")):
            assert (clone / robot).is_file(), line
        return
    assert argv[0] in RUN, line
    r = run(argv, clone)
    check_contract(r)
    assert r.rc == 0, f"{line}\n{r.err}"
