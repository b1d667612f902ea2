"""``python -m core batch``: a library on Dask, a row per input, failures isolated, resume, the same
results as ``solve``, a running scheduler, subjects pooled, the report."""

import csv
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import ROOT

from core import cli, solving
from core.batch import engine, inputs, progress, report, summary
from core.errors import CoreError
from core.formats import c3d
from core.maths import skeleton

pytest.importorskip("dask.distributed", reason="batch runs on Dask: make test installs dask[distributed]")

FRAMES = 500


@pytest.fixture(scope="module")
def library(tmp_path_factory, figure, marker_set):
    """subject s1 (two takes), subject s2 (a take, an empty file, a take cut short), a file truncated in
    its parameters at the top."""
    from core.synthetic import synth
    root = tmp_path_factory.mktemp("library")
    (root / "s1").mkdir()
    (root / "s2").mkdir()
    for name, seed in (("s1/walk_01.c3d", 1), ("s1/walk_02.c3d", 2), ("s2/jump_01.c3d", 3)):
        cap, _ = synth.figure_capture(figure, marker_set, frames=FRAMES, seed=seed)
        c3d.write(root / name, cap)
    (root / "s2" / "empty.c3d").write_bytes(b"")
    data = (root / "s1" / "walk_01.c3d").read_bytes()
    (root / "truncated.c3d").write_bytes(data[:600])
    (root / "s2" / "cut.c3d").write_bytes(data[: len(data) // 50])
    (root / "s1" / "notes.txt").write_text("not a capture")
    return root


def batch(*args):
    """Run the command in a fresh interpreter, as a user does: (exit status, stderr)."""
    done = subprocess.run([sys.executable, "-m", "core", "batch", *map(str, args)], cwd=ROOT,
                          capture_output=True, text=True, timeout=600)
    return done.returncode, done.stderr


def rows(out):
    with open(out / "summary.csv", newline="") as fh:
        return list(csv.DictReader(fh))


def solve_json(tmp_path, *captures):
    target = tmp_path / "solve.json"
    assert cli.main(["solve", *map(str, captures), "--json", str(target)]) == 0
    return target.read_text()


@pytest.fixture(scope="module")
def first_run(library, tmp_path_factory):
    out = tmp_path_factory.mktemp("out")
    status, err = batch(library, "--out", out, "--workers", "2", "--npz")
    return out, status, err


def test_a_row_per_input_good_takes_ok_bad_ones_errors_with_reasons(library, first_run, figure):
    out, status, err = first_run
    assert status == 2, err
    got = {r["file"]: r for r in rows(out)}
    assert list(got) == [str(library / n) for n in ("s1/walk_01.c3d", "s1/walk_02.c3d", "s2/cut.c3d",
                                                    "s2/empty.c3d", "s2/jump_01.c3d", "truncated.c3d")]
    assert got[str(library / "s2/empty.c3d")]["error"] == (f"{library / 's2/empty.c3d'}: byte 0: a 512-byte C3D "
                                                          "header; the file has 0 bytes")
    with pytest.raises(CoreError) as info:
        c3d.read(library / "truncated.c3d")
    assert got[str(library / "truncated.c3d")]["error"] == str(info.value)
    cut = c3d.read(library / "s2" / "cut.c3d")
    # the reason a solve of the file on its own gives, and what its reading noted
    why = solving.unsolved(skeleton.solve(cut, figure))
    assert why.startswith("no joint could be solved: Waist and ")
    assert cut.warnings and got[str(library / "s2/cut.c3d")]["error"] == (
        f"{why} ({'; '.join('cut.c3d: ' + w for w in cut.warnings)})")
    for name in ("s1/walk_01.c3d", "s1/walk_02.c3d", "s2/jump_01.c3d"):
        row = got[str(library / name)]
        assert (row["status"], row["error"], row["frames"]) == ("ok", "", str(FRAMES))
        assert int(row["joints_solved"]) >= 14 and float(row["seconds"]) > 0
        assert (out / row["result"]).is_file() and (out / row["result"]).with_suffix(".npz").is_file()
    for name in ("s2/cut.c3d", "s2/empty.c3d", "truncated.c3d"):
        assert got[str(library / name)]["status"] == "error" and got[str(library / name)]["result"] == ""
    assert not (out / "truncated.json").exists() and not (out / "s2" / "empty.json").exists()
    assert "batch: 6 of 6 done (3 failed), 0 remaining, took " in err


def test_a_takes_result_is_what_solve_writes(library, first_run, tmp_path):
    out, _, _ = first_run
    assert (out / "s2" / "jump_01.json").read_text() == solve_json(tmp_path, library / "s2" / "jump_01.c3d")
    npz = np.load(out / "s2" / "jump_01.npz")
    assert npz["centres"].shape[:1] == (FRAMES,) and list(npz["joint_names"])


def test_resume_after_a_complete_run_redoes_nothing_and_keeps_every_row(library, first_run):
    out, _, _ = first_run
    before = rows(out)
    stamps = {p: os.stat(p).st_mtime_ns for p in out.rglob("*.json") if p.name != "batch.json"}
    status, err = batch(library, "--out", out, "--resume", "--npz")
    assert status == 2, err
    assert rows(out) == before
    assert {p: os.stat(p).st_mtime_ns for p in stamps} == stamps
    assert "batch: 6 input(s) kept from the earlier run in" in err


def test_resume_solves_again_only_what_changed(library, tmp_path):
    out = tmp_path / "out"
    assert cli.main(["batch", str(library / "s1"), "--out", str(out), "--workers", "1"]) == 0
    first = {r["file"]: r for r in rows(out)}
    changed = library / "s1" / "walk_02.c3d"
    os.utime(changed, ns=(os.stat(out / "walk_02.json").st_mtime_ns + 10**9,) * 2)
    assert cli.main(["batch", str(library / "s1"), "--out", str(out), "--resume", "--workers", "1"]) == 0
    second = {r["file"]: r for r in rows(out)}
    assert second[str(library / "s1" / "walk_01.c3d")] == first[str(library / "s1" / "walk_01.c3d")]
    assert second[str(changed)]["seconds"] != first[str(changed)]["seconds"]
    assert second[str(changed)]["status"] == "ok"


def test_resume_with_the_same_frames_keeps_the_results(library, tmp_path, capsys):
    out = tmp_path / "out"
    args = ["batch", str(library / "s1" / "walk_01.c3d"), "--out", str(out), "--workers", "1", "--frames", "10:400"]
    assert cli.main(args) == 0
    first = rows(out)
    assert first[0]["frames"] == "390"
    capsys.readouterr()
    assert cli.main(args + ["--resume"]) == 0
    assert rows(out) == first and "batch: 1 input(s) kept from the earlier run in" in capsys.readouterr().err


def test_resume_with_other_settings_is_refused_and_changes_nothing(library, tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["batch", str(library / "s1" / "walk_01.c3d"), "--out", str(out), "--workers", "1"]) == 0
    before = (out / "summary.csv").read_text()
    capsys.readouterr()
    assert cli.main(["batch", str(library / "s1" / "walk_01.c3d"), "--out", str(out), "--resume",
                     "--segments", "labels"]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"error: batch --resume: {out} was solved with other settings (options changed); run without --resume "
        "to solve everything again, or give another --out")
    assert (out / "summary.csv").read_text() == before


def test_a_running_scheduler_with_worker_processes_gives_the_same_rows(library, first_run, tmp_path):
    from dask.distributed import LocalCluster
    out, _, _ = first_run
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        status, err = batch(library, "--out", tmp_path, "--scheduler", cluster.scheduler_address, "--npz")
    assert status == 2, err
    keep = ("file", "status", "error", "frames", "joints_solved", "result", "worst_std_error_mm")
    assert [{k: r[k] for k in keep} for r in rows(tmp_path)] == [{k: r[k] for k in keep} for r in rows(out)]
    assert (tmp_path / "s1" / "walk_01.json").read_text() == (out / "s1" / "walk_01.json").read_text()


def test_workers_that_cannot_import_core_are_refused_before_anything_is_written(library, tmp_path):
    from dask.distributed import LocalCluster
    with LocalCluster(n_workers=0, processes=True, dashboard_address=None) as cluster:
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        worker = subprocess.Popen([os.path.join(os.path.dirname(sys.executable), "dask"), "worker",
                                   cluster.scheduler_address, "--nthreads", "1", "--no-dashboard"],
                                  cwd=tmp_path, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        try:
            status, err = batch(library / "s1", "--out", tmp_path / "out", "--scheduler", cluster.scheduler_address)
        finally:
            worker.terminate()
            worker.wait(30)
    assert status == 2
    line = err.splitlines()[-1]
    assert line.startswith("error: batch: tcp://127.0.0.1:") and " cannot import core (at tcp://127.0.0.1:" in line
    assert line.endswith(f": No module named 'core'); the scheduler and workers need the environment of this "
                         f"command: start them with PYTHONPATH={ROOT}")
    assert not (tmp_path / "out").exists()


def test_a_subjects_takes_pool_like_solve_given_them_all(library, tmp_path):
    out = tmp_path / "out"
    assert cli.main(["batch", str(library / "s1"), "--out", str(out), "--group", "walk", "--workers", "1"]) == 0
    assert [(r["file"], r["group"], r["result"]) for r in rows(out)] == [
        (str(library / "s1" / n), "walk", "walk.json") for n in ("walk_01.c3d", "walk_02.c3d")]
    assert (out / "walk.json").read_text() == solve_json(tmp_path, library / "s1" / "walk_01.c3d",
                                                         library / "s1" / "walk_02.c3d")
    assert len(json.loads((out / "walk.json").read_text())["takes"]) == 2


def test_folder_grouping_names_the_result_for_the_folder(library):
    takes = inputs.collect([str(library)])
    assert [(j.name, len(j.files), j.subject) for j in inputs.jobs(takes, "folder")] == [
        ("s1/s1", 2, "s1"), ("s2/s2", 3, "s2"), (library.name, 1, ".")]
    assert [j.name for j in inputs.jobs(takes, r"^(\w+?)_")] == ["walk", "s2/cut", "s2/empty", "jump", "truncated"]


@pytest.mark.parametrize("argv, message", [
    (["nowhere"], "batch: nowhere: no such file or folder"),
    (["--group", "(unclosed"], "batch: --group '(unclosed' is neither 'folder' nor a regular expression: missing ), "
                               "unterminated subpattern at position 0"),
    (["--workers", "0"], "batch: --workers takes a count of 1 or more, got 0"),
    (["--workers", "2", "--scheduler", "tcp://127.0.0.1:1"],
     "batch: --workers sizes the local cluster; with --scheduler the cluster's own workers run the takes"),
    (["--figure", "missing.atm"], f"{os.path.abspath('missing.atm')}: cannot read: No such file or directory"),
])
def test_bad_options_are_refused_with_the_reason_and_write_nothing(library, tmp_path, capsys, argv, message):
    given = [str(library / "s1")] if argv[0] != "nowhere" else []
    assert cli.main(["batch", *given, *argv, "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == f"error: {message}"
    assert not (tmp_path / "out").exists()


def test_an_output_folder_that_cannot_be_made_is_refused_before_anything_is_solved(library, tmp_path, capsys,
                                                                                   monkeypatch):
    (tmp_path / "a.txt").write_text("x")
    assert cli.main(["batch", str(library / "s1"), "--out", str(tmp_path / "a.txt" / "out")]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (f"error: batch: --out {tmp_path / 'a.txt' / 'out'}: "
                                                        f"{tmp_path / 'a.txt'} is a file, not a folder")
    locked = tmp_path / "locked"
    locked.mkdir()
    access = os.access      # a read-only folder, as the user without root sees it
    monkeypatch.setattr(os, "access", lambda path, mode: False if Path(path) == locked else access(path, mode))
    assert cli.main(["batch", str(library / "s1"), "--out", str(locked / "out")]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == f"error: batch: --out {locked / 'out'}: {locked} is not writable"
    assert list(locked.iterdir()) == []


def test_no_capture_in_the_inputs_is_refused(tmp_path, capsys):
    (tmp_path / "a.txt").write_text("x")
    assert cli.main(["batch", str(tmp_path), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == f"error: batch: no .c3d file in {tmp_path}"


def test_two_inputs_writing_one_result_are_refused(library, tmp_path, capsys):
    (tmp_path / "s1").mkdir()
    (tmp_path / "s1" / "walk_01.c3d").write_bytes(b"")
    assert cli.main(["batch", str(library), str(tmp_path), "--out", str(tmp_path / "out")]) == 2
    assert capsys.readouterr().err.splitlines()[-1] == (
        f"error: batch: {library / 's1' / 'walk_01.c3d'} and {tmp_path / 's1' / 'walk_01.c3d'} would both write "
        "s1/walk_01.json; give the folder above them as the input, or solve them in two batches")


def test_an_unreachable_scheduler_is_refused(monkeypatch):
    monkeypatch.setattr(engine, "CONNECT_SECONDS", 1)
    with pytest.raises(inputs.BatchError) as info:
        list(engine.execute(print, [], scheduler="tcp://127.0.0.1:9"))
    assert str(info.value).startswith("batch: cannot reach the Dask scheduler at tcp://127.0.0.1:9: ")


def explode(job):
    raise TypeError(f"no good: {job}")


def test_a_worker_error_is_that_jobs_result_and_the_others_finish():
    got = list(engine.execute(explode, ["a", "b"], workers=1))
    assert sorted((job, type(error).__name__, str(error)) for job, _, error in got) == [
        ("a", "TypeError", "no good: a"), ("b", "TypeError", "no good: b")]


def test_summary_round_trips_and_a_damaged_one_names_its_line(tmp_path):
    table = [summary.Row("a.c3d", "ok", frames=10, joints_solved=3, seconds=1.5, result="a.json", group="a",
                         worst_std_error_mm=2.25, median_data_share=0.5, warnings="w; x"),
             summary.Row("b, c.c3d", "error", 'bad "file"', group="b")]
    summary.write(tmp_path / "s.csv", table)
    assert list(summary.read(tmp_path / "s.csv").values()) == table
    (tmp_path / "s.csv").write_text((tmp_path / "s.csv").read_text().replace(",ok,", ",fine,"))
    with pytest.raises(inputs.BatchError) as info:
        summary.read(tmp_path / "s.csv")
    assert str(info.value) == (f"{tmp_path / 's.csv'}: line 2: expected a row of numbers and ok/error, got status "
                               "'fine'; delete it or run without --resume")


@pytest.mark.parametrize("args, text", [
    ((0, 0, 10, 3.0), "batch: 0 of 10 done (0 failed), 10 remaining, time left unknown"),
    ((4, 1, 10, 20.0), "batch: 4 of 10 done (1 failed), 6 remaining, about 0:30 left"),
    ((6, 0, 10, 10.0, 4), "batch: 6 of 10 done (0 failed), 4 remaining, about 0:20 left"),
    ((10, 2, 10, 3725.0), "batch: 10 of 10 done (2 failed), 0 remaining, took 1:02:05"),
])
def test_progress_counts_and_time_left(args, text):
    assert progress.line(*args) == text


def test_bone_lengths_match_the_per_frame_centres(library, first_run):
    out, _, _ = first_run
    solution = json.loads((out / "s2" / "jump_01.json").read_text())
    npz = np.load(out / "s2" / "jump_01.npz")
    names = list(npz["joint_names"])
    lengths = report.bones(solution)
    assert len(lengths) >= 10
    for bone, length in lengths.items():
        a, b = (names.index(n) for n in bone.split("-"))
        per_frame = np.linalg.norm(npz["centres"][:, a] - npz["centres"][:, b], axis=1)
        assert np.nanmedian(per_frame) == pytest.approx(length, abs=1e-4)


def test_outliers_stand_out_among_a_subjects_takes():
    lengths = {"t1": 0.400, "t2": 0.402, "t3": 0.399, "t4": 0.401, "t5": 0.440}
    assert report.outliers(lengths) == {"t5"}
    assert report.outliers({**lengths, "t5": 0.408}) == set()          # under the centimetre floor
    assert report.outliers({"t1": 0.40, "t2": 0.50}) == set()          # two takes tell nothing


def test_the_report_lists_every_take_and_marks_an_outlying_bone(library, first_run, tmp_path):
    out, _, _ = first_run
    solution = json.loads((out / "s1" / "walk_01.json").read_text())
    jobs, table = [], []
    for k in range(4):
        copy = json.loads(json.dumps(solution))
        if k == 3:
            knee = next(j for j in copy["joints"] if j["name"] == "LeftKnee")
            knee["center_in_parent"] = [c * 1.2 for c in knee["center_in_parent"]]
        (tmp_path / f"t{k}.json").write_text(json.dumps(copy))
        jobs.append(inputs.Job(f"t{k}", (f"t{k}.c3d",), (f"/x/t{k}.c3d",), "subject"))
        table.append(summary.Row(f"t{k}.c3d", "ok", result=f"t{k}.json", group=f"t{k}"))
    table.append(summary.Row("bad.c3d", "error", "bad.c3d: byte 0: nothing", group="bad"))
    jobs.append(inputs.Job("bad", ("bad.c3d",), ("/x/bad.c3d",), "subject"))
    report.write(tmp_path / "r.html", table, jobs, tmp_path)
    page = (tmp_path / "r.html").read_text()
    assert page.count("<tr class=ok>") == 4 and page.count("<tr class=error>") == 1
    assert "bad.c3d: byte 0: nothing" in page and "Subject subject: bone lengths (mm)" in page
    hip_knee = report.bones(json.loads((tmp_path / "t3.json").read_text()))["LeftHip-LeftKnee"]
    assert f"<td class=outlier>{hip_knee * 1000:.0f}</td>" in page
    assert page.count("<td class=outlier>") == 1
