"""Reading logs: frames whose row counts are `gdamp info`'s, metadata, damage as analyze says."""

import json
import math
import pathlib

import numpy as np
import polars as pl
import pytest

import gdamp


def counts(info):
    return {c["topic"]: c["message_count"] for c in info["channels"]}


def test_frames_have_a_row_per_message_that_gdamp_info_counts(fresh_log, info):
    log = gdamp.open(fresh_log)
    n = counts(info)
    wall, energy, periods = log.wall(), log.energy(), log.periods()
    assert wall.height == n["/wall"] > 0
    assert energy.height == n["/energy"] > 0
    assert periods.height == n["/period"] == 3
    assert log.frame_count == n["/particles"] > 0
    first, last = log.particles(frame=0), log.particles(frame=-1)
    assert first.height == last.height == 100
    assert log.count("/wall") == n["/wall"]
    assert log.complete and log.warnings == []


def test_columns_carry_their_units_and_the_logged_values(fresh_log):
    log = gdamp.open(fresh_log)
    wall = log.wall()
    for name in ["time_s", "step", "position_m", "velocity_m_per_s", "force_x_N", "work_J", "impulse_z_N_s", "contacts"]:
        assert name in wall.columns
    assert wall["step"].dtype == pl.UInt64 and wall["work_J"].dtype == pl.Float64
    # steps strictly increase; the box moves with the scene's amplitude (12.8 mm)
    assert (wall["step"].diff().drop_nulls() > 0).all()
    assert 0.5 * 0.0128 < wall["position_m"].abs().max() <= 0.0128 * (1 + 1e-9)
    # one array column entry per wall, and the walls' work sums to the total
    walls = len(log.run["walls"])
    assert wall["wall_work_J"].dtype == pl.Array(pl.Float64, walls)
    summed = wall["wall_work_J"].arr.sum().to_numpy()
    np.testing.assert_allclose(summed, wall["work_J"].to_numpy(), rtol=1e-9, atol=1e-15)
    # the engine's period work is the wall's cumulative work at the period's ends
    periods = log.periods()
    end = wall.filter(pl.col("step") == periods["step_end"][0])["work_J"][0]
    start = wall.filter(pl.col("step") == periods["step_start"][0])["work_J"][0]
    assert math.isclose(end - start, periods["work_J"][0], rel_tol=1e-9)
    p = log.particles(frame=-1)
    assert {"x_m", "vx_m_per_s", "wz_rad_per_s", "radius_m"} <= set(p.columns)
    assert log.particles_info(frame=-1)["step"] > log.particles_info(frame=0)["step"]


def test_scene_and_run_metadata_are_python_objects(fresh_log):
    log = gdamp.open(fresh_log)
    assert log.scene["name"] == "small-fast"
    assert log.scene["particles"]["count"] == 100
    assert log.scene["drive"]["amplitude"] == 0.0128
    assert isinstance(log.run, dict) and log.run["walls"]
    assert "gdamp" in log.metadata and log.metadata["gdamp"]["program"].startswith("gdamp ")
    # the scene text is a scene the engine parses again
    assert gdamp.Scene(log.scene_toml).name == "small-fast"


def test_a_missing_frame_index_raises_index_error(fresh_log):
    log = gdamp.open(fresh_log)
    with pytest.raises(IndexError, match="holds"):
        log.particles(frame=log.frame_count)


def cli_error(cli, path):
    r = cli("analyze", "--json", path, check=False)
    assert r.returncode != 0, r.stdout
    assert r.stderr.startswith("error: "), r.stderr
    return r.stderr.removeprefix("error: ").strip()


@pytest.mark.parametrize(
    "damage",
    ["not a log", "cut before its metadata", "empty"],
)
def test_a_damaged_log_raises_the_message_of_gdamp_analyze(cli, fresh_log, tmp_path, damage):
    bad = tmp_path / "bad.mcap"
    data = fresh_log.read_bytes()
    if damage == "not a log":
        bad.write_bytes(b"this is not an MCAP file at all\n" * 4)
    elif damage == "cut before its metadata":
        bad.write_bytes(data[:40])
    else:
        bad.write_bytes(b"")
    message = cli_error(cli, bad)
    with pytest.raises(gdamp.LogError) as opened:
        gdamp.open(bad)
    assert str(opened.value) == message
    with pytest.raises(gdamp.LogError) as analysed:
        gdamp.analyze(bad)
    assert str(analysed.value) == message


def test_a_log_cut_short_warns_as_analyze_does_and_reads_what_it_holds(cli, fresh_log, tmp_path):
    cut = tmp_path / "cut.mcap"
    data = fresh_log.read_bytes()
    cut.write_bytes(data[: len(data) * 2 // 3])
    with pytest.warns(gdamp.LogWarning) as caught:
        log = gdamp.open(cut)
        wall = log.wall()
    assert not log.complete
    assert 0 < wall.height < gdamp.open(fresh_log).wall().height
    report = cli("analyze", "--json", cut)
    expected = json.loads(report.stdout)["warnings"]
    assert expected and str(caught[0].message) == expected[0]
    assert gdamp.analyze(cut).warnings == expected


def test_a_corrupted_chunk_is_skipped_with_the_warning_analyze_gives(cli, fresh_log, tmp_path):
    bad = tmp_path / "flipped.mcap"
    data = bytearray(fresh_log.read_bytes())
    # flip bytes in the middle of the file: inside a chunk, whose CRC then fails
    mid = len(data) // 2
    for k in range(mid, mid + 64):
        data[k] ^= 0xFF
    bad.write_bytes(bytes(data))
    expected = json.loads(cli("analyze", "--json", bad).stdout)["warnings"]
    with pytest.warns(gdamp.LogWarning):
        log = gdamp.open(bad)
        log.wall(), log.energy(), log.periods()
    assert gdamp.analyze(bad).warnings == expected
    for w in log.warnings:
        assert w in expected


def test_the_wall_frame_is_the_one_the_official_mcap_reader_decodes(fresh_log):
    """The benchmark's two ways (python/bench/wall_read.py) give equal frames: gdamp's reader
    against the official mcap reader with protobuf decoding of the schema in the log."""
    pytest.importorskip("mcap_protobuf")
    import sys

    sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "bench"))
    import wall_read

    ours, theirs = wall_read.with_gdamp(fresh_log), wall_read.with_mcap(fresh_log)
    assert ours.height > 0
    assert ours.equals(theirs)
