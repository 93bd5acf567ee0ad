"""Shared fixtures: the gdamp CLI (to compare with) and one fresh log of the small fast scene."""

import json
import os
import pathlib
import shutil
import subprocess

import pytest

import gdamp

ROOT = pathlib.Path(__file__).resolve().parents[2]
SMALL = ROOT / "fixtures" / "scenes" / "small-fast.toml"


def _cli():
    """The gdamp binary `cargo test --workspace` built (GDAMP_BIN, else the target dir)."""
    if os.environ.get("GDAMP_BIN"):
        return pathlib.Path(os.environ["GDAMP_BIN"])
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    for profile in ("debug", "release"):
        exe = target / profile / "gdamp"
        if exe.exists():
            return exe
    found = shutil.which("gdamp")
    if found:
        return pathlib.Path(found)
    pytest.fail("no gdamp binary: run cargo build, or set GDAMP_BIN")


@pytest.fixture(scope="session")
def cli():
    exe = _cli()

    def call(*args, check=True):
        return subprocess.run([str(exe), *map(str, args)], capture_output=True, text=True, check=check)

    return call


@pytest.fixture(scope="session")
def fresh_log(tmp_path_factory):
    """A 3-period run of fixtures/scenes/small-fast.toml, recorded from Python."""
    log = tmp_path_factory.mktemp("fresh") / "small-fast.mcap"
    scene = gdamp.Scene.from_file(SMALL)
    gdamp.run(scene, periods=3, log=log, progress=False)
    return log


@pytest.fixture(scope="session")
def info(cli, fresh_log):
    return json.loads(cli("info", "--json", fresh_log).stdout)
