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
    """The official reader as a careful user would write it: values gathered into flat typed
    arrays (array.array, 8 bytes a value) and handed to numpy and polars at the end."""
    from array import array

    import numpy as np
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory

    doubles = ["time", "position", "velocity", "work"]
    flat = {k: array("d") for k in doubles + ["force", "impulse", "wall_force", "wall_work", "wall_impulse"]}
    ints = {"step": array("Q"), "contacts": array("I"), "wall_contacts": array("I")}
    rows = 0
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        for _, _, _, m in reader.iter_decoded_messages(topics=["/wall"]):
            rows += 1
            for k in doubles:
                flat[k].append(getattr(m, k))
            ints["step"].append(m.step)
            ints["contacts"].append(m.contacts)
            for k in ["force", "impulse", "wall_force", "wall_work", "wall_impulse"]:
                flat[k].extend(getattr(m, k))
            ints["wall_contacts"].extend(m.wall_contacts)
    units = {"time": "time_s", "position": "position_m", "velocity": "velocity_m_per_s", "work": "work_J"}
    columns = {"time_s": np.frombuffer(flat["time"]), "step": np.frombuffer(ints["step"], dtype=np.uint64)}
    for k in doubles[1:]:
        columns[units[k]] = np.frombuffer(flat[k])
    for k, unit in [("force", "N"), ("impulse", "N_s")]:
        a = np.frombuffer(flat[k]).reshape(rows, 3)
        for d, axis in enumerate("xyz"):
            columns[f"{k}_{axis}_{unit}"] = a[:, d]
    columns["contacts"] = np.frombuffer(ints["contacts"], dtype=np.uint32)
    df = pl.DataFrame(columns)
    for k, unit in [("wall_force", "_N"), ("wall_work", "_J"), ("wall_impulse", "_N_s"), ("wall_contacts", "")]:
        values = np.frombuffer(ints[k], dtype=np.uint32) if k in ints else np.frombuffer(flat[k])
        width = len(values) // rows if rows else 0
        df = df.with_columns(pl.Series(k + unit, values).reshape((rows, width)))
    return df.select(ORDER)


# the columns in gdamp's order, so the two frames compare equal
ORDER = ["time_s", "step", "position_m", "velocity_m_per_s", "force_x_N", "force_y_N", "force_z_N", "work_J",
         "impulse_x_N_s", "impulse_y_N_s", "impulse_z_N_s", "contacts", "wall_force_N", "wall_work_J",
         "wall_impulse_N_s", "wall_contacts"]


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
