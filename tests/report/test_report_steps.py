"""The report's step/render pipeline without the models: a step that raises is recorded as an
error section (message kept, traceback only on stderr), the others render, results.json keeps
its layout (title, text, rows, figures, data, status, seconds) and ``ok`` is false."""

import json

from jaxhsv.report import reproduce as rp
from jaxhsv.report._results import MisprintsResult


def test_failed_step_is_recorded_and_the_rest_renders(tmp_path, monkeypatch):
    def boom(ctx):
        raise RuntimeError("planted failure")

    steps = [
        ("vehicle", rp.step_vehicle, rp._render.render_vehicle),
        ("structure", boom, rp._render.render_structure),
        ("misprints", rp.step_misprints, rp._render.render_misprints),
    ]
    monkeypatch.setattr(rp, "STEPS", steps)
    monkeypatch.setattr(rp, "RUN_ORDER", ("vehicle", "structure", "misprints"))
    out = rp.reproduce(str(tmp_path), quick=True, progress=False)
    assert out["ok"] is False
    res = json.loads((tmp_path / "results.json").read_text())
    sec = res["sections"]
    assert list(sec) == ["vehicle", "structure", "misprints"]
    assert sec["structure"]["status"] == "error"
    assert sec["structure"]["error"] == "RuntimeError: planted failure"
    assert "traceback" not in sec["structure"]
    assert sec["vehicle"]["status"] == "ok" and sec["vehicle"]["figures"] == ["figures/vehicle.png"]
    assert set(sec["vehicle"]) == {"title", "text", "figures", "data", "status", "seconds"}
    # the one mass, with the frequencies it gives (eq. 27 for the calibrated vehicle)
    assert "Mass m = 319.82 slug/ft, the rigid body's and the structure's" in sec["vehicle"]["text"]
    assert "ω = 19.7437, 47.7851, 94.8203 rad/s" in sec["vehicle"]["text"]
    assert sec["misprints"]["data"] == MisprintsResult(sec["misprints"]["table"][1]).data()
    md = (tmp_path / "report.md").read_text()
    assert "**This section failed**: RuntimeError: planted failure" in md
    # no structure or trim result: the summary has no rows for them, and no deflection line
    assert res["summary"] == [] and "inconsistent with its own" not in md
