"""gdamp from Python: logs as polars frames, the analysis of ``gdamp analyze``, runs and sweeps.

    import gdamp
    scene = gdamp.Scene.from_file("fixtures/scenes/small-fast.toml")
    scene.set("drive.amplitude", 0.02)
    gdamp.run(scene, periods=4, log="run.mcap")
    print(gdamp.open("run.mcap").wall())
    print(gdamp.analyze("run.mcap").eta_mean)

Everything goes through the gdamp crates (one engine, one scene parser, one reader): the
extension module ``gdamp._gdamp`` is a thin layer over them.
"""

from ._gdamp import VERSION as __version__
from ._gdamp import LogError, RunError, SceneError, scene_keys
from ._log import Log, LogWarning, open
from ._analysis import Analysis, analyze
from ._run import RunResult, Scene, run, sweep

__all__ = [
    "Analysis",
    "Log",
    "LogError",
    "LogWarning",
    "RunError",
    "RunResult",
    "Scene",
    "SceneError",
    "analyze",
    "open",
    "run",
    "scene_keys",
    "sweep",
]
