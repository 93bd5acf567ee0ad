"""Runs and sweeps through the library paths of `gdamp run` and `gdamp sweep`."""

import _thread
import json
import signal
import subprocess
import sys
import threading
import time

import polars as pl
import pytest

import gdamp

from conftest import ROOT, SMALL


def test_scene_set_goes_through_the_engines_parser():
    scene = gdamp.Scene.from_file(SMALL)
    assert scene.set("drive.amplitude", 0.02) is scene
    assert scene.to_dict()["drive"]["amplitude"] == 0.02
    scene.set("particles.count", 50).set("drive.kind", "sine")
    assert scene.to_dict()["particles"]["count"] == 50
    assert scene.overrides == ["drive.amplitude=0.02", "particles.count=50", 'drive.kind="sine"']
    with pytest.raises(gdamp.SceneError, match="unknown scene key 'drive.amplitud'"):
        scene.set("drive.amplitud", 0.02)
    with pytest.raises(gdamp.SceneError, match="particles.count"):
        scene.set("particles.count", "many")
    # a refused value leaves the scene as it was
    assert scene.overrides[-1] == 'drive.kind="sine"'
    with pytest.raises(gdamp.SceneError, match="cannot read scene file"):
        gdamp.Scene.from_file(ROOT / "no-such-scene.toml")


def test_a_run_records_a_log_that_analyze_reads(tmp_path, cli):
    log = tmp_path / "a.mcap"
    scene = gdamp.Scene.from_file(SMALL).set("drive.amplitude", 0.02)
    seen = []
    r = gdamp.run(scene, periods=2, log=log, progress=lambda step, end: seen.append((step, end)))
    assert r.periods.height == 2 and r.log_bytes == log.stat().st_size
    assert seen and seen[-1][0] == seen[-1][1] == r.steps
    info = json.loads(cli("info", "--json", log).stdout)
    assert info["complete"]
    a = gdamp.analyze(log)
    assert a.run["amplitude"] == 0.02
    # the engine's eta of each period is the one the log's analysis checks against
    assert r.eta.to_list() == a.periods["eta_engine"].to_list()
    with pytest.raises(FileExistsError):
        gdamp.run(scene, periods=1, log=log, progress=False)


def test_ctrl_c_stops_the_run_with_its_log_intact(tmp_path):
    """A real Ctrl-C: a timer thread interrupts the main thread while the engine runs with the
    GIL released (no progress callback, so no Python code runs meanwhile); the run stops at the
    next period's start, finishes its log and the KeyboardInterrupt goes on up."""
    log = tmp_path / "stopped.mcap"
    scene = gdamp.Scene.from_file(SMALL)
    # Python's own Ctrl-C handler, as in a terminal or a notebook: a process started in the
    # background (CI, `cmd &`) inherits SIGINT ignored, and interrupt_main then does nothing
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    timer = threading.Timer(1.5, _thread.interrupt_main)
    started = time.monotonic()
    try:
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            gdamp.run(scene, periods=4000, log=log, progress=False)
    finally:
        timer.cancel()
        signal.signal(signal.SIGINT, previous)
    stopped = gdamp.open(log)
    assert stopped.complete, "the interrupted run's log is finished"
    done = stopped.periods().height
    assert 0 < done < 4000
    a = gdamp.analyze(log)
    assert a.complete and done - 1 <= a.periods.height <= done
    assert time.monotonic() - started < 120


def test_a_progress_callback_that_raises_stops_the_run_and_the_error_goes_on(tmp_path):
    log = tmp_path / "raised.mcap"
    calls = []

    def bar(step, end):
        calls.append(step)
        if len(calls) > 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        gdamp.run(gdamp.Scene.from_file(SMALL), periods=4000, log=log, progress=bar)
    assert gdamp.open(log).complete
    assert gdamp.analyze(log).complete


def test_a_sweep_returns_the_frame_of_its_results_csv(tmp_path):
    out = tmp_path / "sweep"
    scene = gdamp.Scene.from_file(SMALL)
    df = gdamp.sweep(scene, {"drive.amplitude": [0.01, 0.02]}, out, periods=2, jobs=2, progress=False)
    assert df.height == 2
    assert df["drive.amplitude"].to_list() == [0.01, 0.02]
    assert df["status"].to_list() == ["ok", "ok"]
    csv = pl.read_csv(out / "results.csv", schema=df.schema)
    assert csv.equals(df, null_equal=True), f"{csv}\n{df}"
    assert (out / "eta.svg").exists()
    # again, as --vary text: every result is reused, the table is the same
    again = gdamp.sweep(scene, "drive.amplitude=0.01,0.02", out, periods=2, progress=False)
    assert again.equals(df, null_equal=True)


def test_a_bad_vary_raises_before_anything_runs(tmp_path):
    with pytest.raises(gdamp.SceneError, match="unknown scene key"):
        gdamp.sweep(gdamp.Scene(), {"drive.amplitud": [1, 2]}, tmp_path / "s", periods=1)
    assert not (tmp_path / "s").exists()


def test_the_example_draws_eta_against_amplitude(tmp_path):
    script = ROOT / "examples" / "python" / "eta_vs_amplitude.py"
    r = subprocess.run(
        [sys.executable, str(script), "--out", str(tmp_path / "ex"), "--periods", "2", "--points", "2",
         "--scene", str(SMALL)],
        capture_output=True, text=True, timeout=900,
    )
    assert r.returncode == 0, r.stderr
    table = pl.read_csv(tmp_path / "ex" / "results.csv")
    assert table.height == 2 and (table["status"] == "ok").all()
