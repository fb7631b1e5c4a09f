"""Start-up work: load() reads and parses the URDF once; the page export skips trimesh; the benchmark smoke run.

No wall-clock assertion here: the times are benchmarks/run.py's (docs/benchmarks.md).
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import pinocchio as pin
import pytest

ROOT = Path(__file__).resolve().parents[1]


def test_load_reads_and_parses_the_urdf_once(monkeypatch):
    """One open of the URDF, one XML parse (phantom_description.urdf_check.read_urdf_data); Pinocchio builds its
    two models from that text, never from the file; no geometry until .robot is used."""
    import phantom_description.urdf_check as uc
    import phantom_pin.model as model_mod

    calls: list[str] = []
    real_data = uc.read_urdf_data
    monkeypatch.setattr(uc, "read_urdf_data", lambda p: (calls.append("read_urdf_data"), real_data(p))[1])
    for name in ("parse", "fromstring"):
        monkeypatch.setattr(ET, name, lambda *a, _n=name, **k: pytest.fail(f"load() called ET.{_n}"))
    real_open = Path.open

    def counting_open(self, *a, **k):
        if self.suffix == ".urdf":
            calls.append(f"open {self.name}")
        return real_open(self, *a, **k)

    monkeypatch.setattr(Path, "open", counting_open)
    real_read = Path.read_text

    def read_text(self, *a, **k):
        if self.suffix == ".urdf":
            pytest.fail(f"load() read {self} again")
        return real_read(self, *a, **k)

    monkeypatch.setattr(Path, "read_text", read_text)
    for name in ("buildModelFromUrdf", "buildGeomFromUrdf", "buildGeomFromUrdfString"):
        monkeypatch.setattr(pin, name, lambda *a, _n=name, **k: pytest.fail(f"load() called pin.{_n}"))
    m = model_mod.load()
    assert calls == ["read_urdf_data", "open phantom_premium_1_5.urdf"], calls
    assert m.pin_model.nq == 3 and m.full_model.nq == 5
    monkeypatch.undo()
    # the geometry is built on first use of .robot, from the text already read
    assert len(m.robot.visual_model.geometryObjects) > 0


def test_model_from_xml_equals_model_from_file():
    """buildModelFromXML (load's path) and buildModelFromUrdf give the same models."""
    from phantom_description.paths import URDF_PATH
    from phantom_pin.model import load

    m = load()
    for mimic, built in ((True, m.pin_model), (False, m.full_model)):
        ref = pin.buildModelFromUrdf(str(URDF_PATH), mimic=mimic)
        ref.gravity = built.gravity
        assert built == ref


@pytest.mark.skipif(importlib.util.find_spec("viser") is not None, reason="only without viser is trimesh masked")
def test_page_export_does_not_import_trimesh(tmp_path):
    code = ("import sys, contextlib, io; from phantom_pin.viz import show\n"
            f"with contextlib.redirect_stdout(io.StringIO()): show({str(tmp_path / 'p.html')!r})\n"
            "print('trimesh' in sys.modules)\n"
            "import trimesh; print(trimesh.__name__)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out == ["False", "trimesh"]  # not imported by the export, still importable afterwards


def test_benchmarks_smoke_run():
    """`python -m benchmarks --quick` runs every item (times are meaningless at this size; nothing asserted on them)."""
    r = subprocess.run([sys.executable, "-m", "benchmarks", "--quick"], cwd=ROOT, capture_output=True, text=True,
                       timeout=300, env={**os.environ, "PYTHONPATH": str(ROOT)})
    assert r.returncode == 0, r.stderr[-3000:]
    rows = [line for line in r.stdout.splitlines() if line.startswith("| ") and not line.startswith("| group")]
    groups = {row.split("|")[1].strip() for row in rows}
    assert groups == {"per call", "batch", "start-up", "haptic step", "plant", "teleoperation"}
    assert len(rows) == 18 + 9 + 3 + 7 + 4 + 6  # haptic step: 3 x (vs rnea, share of 1 ms) + the thermal limit; plant: 4
    assert "goals met" in r.stdout
    assert all(" us/call " in row for row in rows if row.startswith("| per call"))
