"""Sidebar panel, menu entries, file handler, command line, and the built zip."""

import json
import subprocess
import sys
from pathlib import Path

import bpy
import numpy as np
import pytest
from helpers import RecordingLayout
from rig import ASSETS, ROOT


def _draw(panel_cls, layout):
    fake = type("P", (), {"layout": layout})()
    panel_cls.draw(fake, bpy.context)
    return layout.calls


def test_panel_draws_import_button_and_takes(ext, tmp_path):
    calls = _draw(bpy.types.VIEW3D_PT_rotation_points, RecordingLayout())
    ops = [c[1][0] for c in calls if c[0] == "operator"]
    assert "rotation_points.import_c3d" in ops
    assert any("No capture imported" in str(c) for c in calls)
    from fixtures_blender import sample_capture
    ext.core.formats.c3d.write(tmp_path / "walk.c3d", sample_capture(ext))
    bpy.ops.rotation_points.import_c3d(filepath=str(tmp_path / "walk.c3d"))
    calls = _draw(bpy.types.VIEW3D_PT_rotation_points, RecordingLayout())
    texts = [c[2].get("text", "") for c in calls if c[0] == "label"]
    assert "walk" in texts
    assert any("5 markers, 40 frames at 120 Hz (mm)" in t for t in texts)
    assert "rotation_points.import_figure" in [c[1][0] for c in calls if c[0] == "operator"]
    bpy.ops.rotation_points.import_figure(filepath=str(ASSETS / "human16.atm"))
    calls = _draw(bpy.types.VIEW3D_PT_rotation_points, RecordingLayout())
    assert "human16: 16 segments" in [c[2].get("text", "") for c in calls if c[0] == "label"]


def test_panel_location():
    panel = bpy.types.VIEW3D_PT_rotation_points
    where = (panel.bl_space_type, panel.bl_region_type, panel.bl_category)
    assert where == ('VIEW_3D', 'UI', "Rotation Points")


def test_import_menu_entry(ext):
    funcs = bpy.types.TOPBAR_MT_file_import._dyn_ui_initialize()
    assert ext.operators.import_c3d.menu_import in funcs
    layout = RecordingLayout()
    ext.operators.import_c3d.menu_import(type("M", (), {"layout": layout})(), bpy.context)
    assert layout.calls[0][1][0] == "rotation_points.import_c3d"


def test_file_handler_registered():
    fh = bpy.types.ROTATION_POINTS_FH_c3d
    assert fh.bl_import_operator == "rotation_points.import_c3d"
    assert fh.bl_file_extensions == ".c3d"


def test_cli_import_and_errors(ext, tmp_path, capsys):
    from fixtures_blender import sample_capture
    cap_path = tmp_path / "take.c3d"
    ext.core.formats.c3d.write(cap_path, sample_capture(ext))
    out = tmp_path / "scene.blend"
    assert ext.blender.cli.main(["import", str(cap_path), "--out", str(out), "--hide-invalid"]) == 0
    assert out.is_file() and "take" in bpy.data.collections
    assert ext.blender.cli.main(["import", str(tmp_path / "missing.c3d")]) == 2
    assert "cannot read" in capsys.readouterr().err
    assert ext.blender.cli.main(["frobnicate"]) == 2
    assert ext.blender.cli.main(["--help"]) == 0
    assert ext.blender.cli._handle is not None


def test_cli_demo(ext, tmp_path):
    import json
    assert ext.blender.cli.main(["demo", "--out", str(tmp_path), "--frames", "480"]) == 0
    for name in ("demo.blend", "demo.bvh", "demo_motion.txt", "demo_angles.csv", "demo_report.json",
                 "demo.png", "demo_capture.c3d"):
        assert (tmp_path / name).is_file(), name
    def refuse(token):
        raise ValueError(f"non-standard JSON token {token}")
    report = json.loads((tmp_path / "demo_report.json").read_text(), parse_constant=refuse)
    assert report["worst_error_m"] < 0.005 and report["mean_error_m"] < 0.003
    assert (tmp_path / "demo.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert len(bpy.data.collections["demo_capture"].objects) == 41


ZIP_CHECK = r"""
import json, sys
sys.path.insert(0, {rig_dir!r})
import rig
rig.scratch_home()
import bpy
bpy.ops.extensions.package_install_files(filepath={zip!r}, repo="user_default", enable_on_install=True)
import addon_utils
mod = "bl_ext.user_default.rotation_points"
result = {{"enabled": mod in {{m.module for m in bpy.context.preferences.addons}},
          "operator": hasattr(bpy.types, "ROTATION_POINTS_OT_import_c3d"),
          "panel": hasattr(bpy.types, "VIEW3D_PT_rotation_points")}}
import trimesh
result["trimesh"] = trimesh.__version__
addon_utils.disable(mod, default_set=True)
print("RESULT " + json.dumps(result))
"""


def test_built_zip_installs_like_a_user_would():
    zips = sorted((ROOT / "dist").glob("rotation_points-*.zip"))
    if not zips:
        pytest.fail("dist/rotation_points-*.zip is missing: `make test` builds it first (tools/build.sh)")
    script = ZIP_CHECK.format(rig_dir=str(Path(__file__).parent), zip=str(zips[-1]))
    proc = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=300)
    line = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
    assert line, proc.stdout + proc.stderr
    result = json.loads(line[0][7:])
    assert result == {"enabled": True, "operator": True, "panel": True, "trimesh": "5.2.4"}


def test_cli_exit_codes_warnings_and_preferences(ext, tmp_path, capsys, monkeypatch):
    """0 with warnings on stderr and their count; 2 for bad input, the message naming the file;
    1 for a bug, with its traceback; the user's save-versions preference is left as it was."""
    import importlib

    from fixtures_blender import sample_capture
    prefs = bpy.context.preferences.filepaths
    prefs.save_version = 3
    cap_path = tmp_path / "take.c3d"
    ext.core.formats.c3d.write(cap_path, sample_capture(ext))
    assert ext.blender.cli.main(["import", str(cap_path), "--out", str(tmp_path / "a.blend")]) == 0
    assert prefs.save_version == 3
    capsys.readouterr()
    twice = tmp_path / "twice.c3d"
    ext.core.formats.c3d.write(twice, ext.core.formats.c3d.Capture(labels=["A", "A"], positions=np.ones((5, 2, 3))))
    assert ext.blender.cli.main(["import", str(twice)]) == 0
    err = capsys.readouterr().err.splitlines()
    assert "rotation_points: warning: twice.c3d: labels renamed to be unique and non-empty: 'A' -> 'A#1'" in err
    assert ("rotation_points: warning: twice: 100 Hz differs from the scene's 120 fps; its keys are placed at its "
            "own times") in err
    assert err[-1] == "rotation_points: 2 warning(s)"
    (tmp_path / "plain").write_text("x")
    bpy.ops.wm.read_homefile(use_empty=True)      # a new file: take.c3d can be imported again
    code = ext.blender.cli.main(["import", str(cap_path), "--out", str(tmp_path / "plain" / "b.blend")])
    err = capsys.readouterr().err
    assert code == 2 and prefs.save_version == 3
    assert err.splitlines()[-1] == (f"rotation_points: error: {tmp_path / 'plain' / 'b.blend'}: cannot write: "
                                    f"{tmp_path / 'plain'} is not a folder")
    markers = importlib.import_module(f"{ext.__name__}.blender.markers")

    def broken(*args, **kwargs):
        raise ZeroDivisionError("simulated bug")
    monkeypatch.setattr(markers, "load", broken)
    assert ext.blender.cli.main(["import", str(cap_path)]) == 1
    err = capsys.readouterr().err
    assert "rotation_points: failed (a bug; please report it):" in err and "ZeroDivisionError: simulated bug" in err


def test_each_option_has_one_default():
    """Options both the panel and an operator offer start from the same value."""
    settings = bpy.context.scene.rotation_points.bl_rna.properties
    ops = bpy.ops.rotation_points
    pairs = [("replace_figure", ops.import_figure, "replace"), ("figure_height", ops.import_figure, "height"),
             ("data_height", ops.import_c3d, "height"), ("taylor_start", ops.fit_taylor, "frame_start"),
             ("taylor_end", ops.fit_taylor, "frame_end"), ("taylor_order", ops.fit_taylor, "order"),
             ("taylor_window", ops.fit_taylor, "window")]
    for setting, op, prop in pairs:
        assert settings[setting].default == op.get_rna_type().properties[prop].default, setting


def test_solve_takes_its_inputs_as_properties(ext, tmp_path):
    """A marker set and a correlation passed to the operator (as the panel and the command line
    do) are used, and the user's panel settings are not touched."""
    import importlib
    synth, atm, markerset, c3d, correlation = (importlib.import_module(f"{ext.__name__}.core.{m}")
                                               for m in ("synthetic.synth", "formats.atm", "formats.markerset",
                                                         "formats.c3d", "formats.correlation"))
    fig = atm.read(ASSETS / "human16.atm")
    ms = markerset.read(ASSETS / "cmu41.txt")
    cap, _ = synth.figure_capture(fig, ms, frames=200, seed=1)
    c3d.write(tmp_path / "walk.c3d", cap)
    bpy.ops.rotation_points.import_c3d(filepath=str(tmp_path / "walk.c3d"))
    settings = bpy.context.scene.rotation_points
    before = (settings.markerset_dir, settings.markerset_file, settings.correlation_path)
    bpy.ops.rotation_points.solve(markerset=str(ASSETS / "cmu41.txt"))
    assert bpy.context.scene["rotation_points_solution"].count('"markerset": "cmu41"') == 1
    keep = [lb for lb in cap.labels if lb != "LKNE"]          # the knee marker left out by the file
    corr = correlation.Correlation(len(cap.labels), "cmu41.txt", tuple((lb, lb, "") for lb in keep))
    correlation.write(tmp_path / "c.txt", corr)
    bpy.ops.rotation_points.solve(correlation=str(tmp_path / "c.txt"))
    solution = json.loads(bpy.context.scene["rotation_points_solution"])
    assert solution["matched"] == f"correlation {tmp_path / 'c.txt'}"
    solved = ext.blender.workflow.last(bpy.context)
    assert solved.solution.segment_markers["LeftThigh"] == ["LTHI"]
    assert (settings.markerset_dir, settings.markerset_file, settings.correlation_path) == before


def test_the_marker_set_field_suggests_the_folders_sets(ext, tmp_path):
    """Typing in Marker Set offers the folder's marker-set files (the bundled ones by default)
    that contain what was typed."""
    settings = bpy.context.scene.rotation_points
    names = ext.blender.workflow.markerset_names
    assert names(settings) == sorted(p.name for p in ASSETS.glob("*.txt"))
    assert names(settings, "PIG") == ["pig_fullbody.txt", "pig_kad.txt", "pig_lowerbody.txt"]
    (tmp_path / "lab.txt").write_text("MARKERSET lab\n")
    (tmp_path / "notes.csv").write_text("x")
    settings.markerset_dir = str(tmp_path)
    assert names(settings) == ["lab.txt"] and names(settings, "pig") == []
    settings.markerset_dir = str(tmp_path / "missing")
    assert names(settings) == []


def test_reports_a_user_can_read(ext, tmp_path):
    """Many warnings collapse into one line of counts per kind (each stays in the Info log); a
    whole-take fit summary is one short line; exporting an unbaked armature warns."""
    import importlib
    import types
    oprun = importlib.import_module(f"{ext.__name__}.blender.oprun")
    warnings = ["LeftAnkle: low range of motion (12 degrees)", "RightAnkle: low range of motion (19 degrees)",
                "LeftHip: nearly planar motion", "walk: 50 Hz differs from the scene's 120 fps"]
    assert oprun.warning_kind(warnings[0]) == "low range of motion (# degrees)"
    assert oprun.collapsed(warnings) == (
        "4 warnings (each in the Info log): 2 x low range of motion (# degrees); 1 x nearly planar motion; "
        "1 x # Hz differs from the scene's # fps")
    taylor = importlib.import_module(f"{ext.__name__}.operators.taylor")
    window = lambda a, b, fit, nxt, worst, seg=8: types.SimpleNamespace(  # noqa: E731
        expansion=types.SimpleNamespace(start=a, end=b, segment=seg), residual=fit, prediction=nxt, worst=worst)
    reports = [window(0.0, 0.5, 0.62, 7.3, 1.5), window(0.5, 1.0, 0.42, 26.1, 0.9),
               window(1.0, 1.3, 0.30, float("nan"), 0.7, seg=11)]
    names = {8: "LeftElbow", 11: "LeftKnee"}
    assert taylor._summary((reports, 1, names), "LeftKnee", 0, "ONE") == (
        "3 expansion(s) of LeftKnee freedom 0, 0.00-1.30 s: fit RMS 0.30-0.62 deg, next-window prediction "
        "median 16.70 deg, worst miss 1.50 deg")
    assert taylor._summary((reports, 28, names), "", 0, "ALL") == (
        "3 expansion(s) of 28 freedom(s) of every solved joint, 0.00-1.30 s: fit RMS 0.30-0.62 deg, "
        "next-window prediction median 16.70 deg, worst miss 1.50 deg")
    assert taylor.worst_per_joint((reports, 28, names)) == [
        "LeftElbow: worst miss 1.50 deg over 2 window(s)", "LeftKnee: worst miss 0.70 deg over 1 window(s)"]
    assert taylor._summary(([], 3, names), "LeftHip", 0, "JOINT") == "no expansion of LeftHip's 3 freedom(s)"
    bpy.ops.rotation_points.import_figure(filepath=str(ASSETS / "human16.atm"))
    exports = importlib.import_module(f"{ext.__name__}.operators.exports")
    export = importlib.import_module(f"{ext.__name__}.blender.exports")
    _, said = exports._export(export.export_bvh)(bpy.context, str(tmp_path / "rest.bvh"))
    assert said == ["human16 has no animation (bake first): the file holds its rest pose only"]
