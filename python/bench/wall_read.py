#!/usr/bin/env python3
"""Time and peak memory of reading a log's /wall channel into a polars frame, two ways:

    python python/bench/wall_read.py gdamp LOG   # gdamp.open(LOG).wall()
    python python/bench/wall_read.py mcap LOG    # the official mcap reader + protobuf decoding

Each way in its own process (peak memory is the process's maximum resident set, ru_maxrss, with
the interpreter and imports counted before the read begins, printed apart). Both frames hold
the same columns: every scalar field, the 3-vectors split into x, y, z, and the per-wall
values as array columns. Prints one line of JSON.
"""

import json
import resource
import sys
import time

import polars as pl


def rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


def with_gdamp(path):
    import gdamp

    return gdamp.open(path).wall()


def with_mcap(path):
    import numpy as np
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    scalars = {k: [] for k in ["time", "step", "position", "velocity", "work", "contacts"]}
    vectors = {k: [] for k in ["force", "impulse"]}
    per_wall = {k: [] for k in ["wall_force", "wall_work", "wall_impulse", "wall_contacts"]}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, _, m in reader.iter_decoded_messages(topics=["/wall"]):
            for k, v in scalars.items():
                v.append(getattr(m, k))
            for k, v in vectors.items():
                v.append(list(getattr(m, k)))
            for k, v in per_wall.items():
                v.append(list(getattr(m, k)))
    units = {"time": "time_s", "position": "position_m", "velocity": "velocity_m_per_s", "work": "work_J"}
    columns = {units.get(k, k): v for k, v in scalars.items()}
    for k, unit in [("force", "N"), ("impulse", "N_s")]:
        a = np.array(vectors[k], dtype=np.float64).reshape(-1, 3)
        for d, axis in enumerate("xyz"):
            columns[f"{k}_{axis}_{unit}"] = a[:, d]
    df = pl.DataFrame(columns)
    for k, unit in [("wall_force", "_N"), ("wall_work", "_J"), ("wall_impulse", "_N_s"), ("wall_contacts", "")]:
        dtype = pl.UInt32 if k == "wall_contacts" else pl.Float64
        width = len(per_wall[k][0]) if per_wall[k] else 0
        df = df.with_columns(pl.Series(k + unit, per_wall[k], dtype=pl.Array(dtype, width)))
    return df


def main():
    how, path = sys.argv[1], sys.argv[2]
    read = {"gdamp": with_gdamp, "mcap": with_mcap}[how]
    import numpy  # noqa: F401  (both ways import it: not part of the read)

    before = rss_mb()
    t = time.perf_counter()
    df = read(path)
    seconds = time.perf_counter() - t
    print(json.dumps({
        "how": how,
        "rows": df.height,
        "columns": df.width,
        "seconds": round(seconds, 3),
        "peak_rss_mb": round(rss_mb(), 1),
        "rss_before_read_mb": round(before, 1),
        "frame_mb": round(df.estimated_size() / 1e6, 1),
        "work_J_sum": float(df["work_J"].sum()),
    }))


if __name__ == "__main__":
    main()
