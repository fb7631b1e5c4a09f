"""Every command a user can type from the README and the docs pages runs, in the order a user would type it, from a
clean temporary folder, and exits 0 (issue 21). Excepted, each with its reason: installs, the two quick-start
commands and full benchmark runs (CI runs those itself), and the commands that need a real device."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "mjcf" / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

#: Commands not run here, by a pattern on the command, with the reason.
EXCEPTED = {
    r"^pip install ": "an install line (CI installs the extras itself)",
    r"^bash run\.sh (main|test)\b": "a quick-start command (CI runs both itself)",
    r"^bash run\.sh docs\b": "the site's build (CI runs it itself, before the tests that check the site)",
    r"python -m benchmarks$": "a full benchmark run (minutes; CI runs the smoke run, tests/test_startup.py)",
    r"^phantom-description run --backend openhaptics\b": "needs a Premium 1.5 and OpenHaptics' libHD (the same path "
                                                          "runs against the emulated libHD: tests/test_hardware.py)",
}


#: What a page assumes the user already has, made the way another page makes it (page name -> commands run first).
PREREQUISITES = {
    "visualisation.md": ["phantom-description teleop --duration 1 --csv run.csv"],  # "a recorded trajectory"
}


def documented_commands(page: Path) -> list[str]:
    """The commands of ``page``: each line of its ```bash blocks, and the indented command lines of its text
    (``    phantom-description ...``), comments dropped; synopses with alternatives (``a|b``, ``[--opt]``) are not
    commands."""
    text = page.read_text(encoding="utf-8")
    out = []
    for block in re.findall(r"```(?:bash|sh|shell|console)\n(.*?)```", text, re.S):
        out += [line.split("  #")[0].strip() for line in block.splitlines()]
    outside = re.sub(r"```.*?```", "", text, flags=re.S)
    out += [m.split("  #")[0].strip() for m in re.findall(r"^    ((?:phantom-description|python) [^\n]*)$", outside, re.M)]
    return [c for c in out if c and not c.startswith("#") and not re.search(r"\||\[--|\bFILE\b|\bS\b]", c)]


def _argv(command: str) -> tuple[dict, list[str]]:
    """(environment additions, argv) of a documented command, run with this interpreter."""
    words = shlex.split(command)
    env = {}
    while words and re.fullmatch(r"[A-Z_]+=\S*", words[0]):
        k, _, v = words.pop(0).partition("=")
        env[k] = v
    head = words[0]
    if head == "phantom-description":
        return env, [sys.executable, "-m", "phantom_pin.cli", *words[1:]]
    if head in ("python", "python3", ".venv/bin/python"):
        return env, [sys.executable, *words[1:]]
    raise AssertionError(f"a documented command this test does not know how to run: {command!r}")


def _excepted(command: str) -> str | None:
    return next((why for pattern, why in EXCEPTED.items() if re.search(pattern, command)), None)


@pytest.mark.slow
@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_documented_command_runs(page, tmp_path):
    commands = documented_commands(page)
    ran, skipped = [], []
    for command in PREREQUISITES.get(page.name, []) + commands:
        why = _excepted(command)
        if why:
            skipped.append(f"{command}: {why}")
            continue
        env, argv = _argv(command)
        r = subprocess.run(argv, cwd=tmp_path, capture_output=True, text=True, timeout=600,
                           env={**os.environ, **env, "PYTHONPATH": str(ROOT)})
        assert r.returncode == 0, f"{page.name}: `{command}` exited {r.returncode}:\n{r.stdout[-1500:]}\n{r.stderr[-3000:]}"
        ran.append(command)
    assert ran or not commands or skipped, page


def test_the_pages_hold_commands_and_every_subcommand_is_among_them():
    """The extraction finds the commands (a change of the pages' format would otherwise empty the test), and each
    subcommand of phantom-description is run by at least one documented command."""
    import argparse

    from phantom_pin import cli

    everything = [c for p in PAGES for c in documented_commands(p)]
    assert len(everything) > 20, everything
    sub = next(a for a in cli.build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    run = [c for c in everything if not _excepted(c)]
    missing = [name for name in sub.choices if not any(c.startswith(f"phantom-description {name}") for c in run)]
    assert not missing, f"subcommands no documented command runs: {missing}"
