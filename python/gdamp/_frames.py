"""Columns from the extension (numpy arrays that own the Rust vectors) into polars frames."""

import polars as pl

try:
    import tomllib
except ImportError:  # Python < 3.11
    import tomli as tomllib


def frame(columns):
    """A DataFrame of [(name, ndarray)]: 1-D arrays as columns, 2-D ones as array columns."""
    series = []
    for name, values in columns:
        if values.ndim == 2:
            width = values.shape[1]
            if width == 0:
                continue  # a log without per-wall values: no column rather than an empty array
            inner = pl.Series(values.reshape(-1))
            series.append(inner.reshape((values.shape[0], width)).alias(name))
        else:
            series.append(pl.Series(name, values))
    return pl.DataFrame(series)
