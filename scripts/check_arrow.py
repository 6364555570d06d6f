#!/usr/bin/env python3
"""Reads a run's trajectory.arrow with polars and pyarrow (the reader pandas.read_feather uses)
and compares it with the same run's trajectory.csv. Not part of the tests (needs polars and
pyarrow from PyPI):

    smfel run --no-plots --log-format arrow --out out/a && smfel run --no-plots --out out/c
    python3 scripts/check_arrow.py out/a/trajectory.arrow out/c/trajectory.csv
"""
import sys

import polars as pl
import pyarrow.feather as feather

arrow, csv = sys.argv[1], sys.argv[2]
a = pl.read_ipc(arrow)
c = pl.read_csv(csv)
t = feather.read_table(arrow)
same = a.columns == c.columns and a.equals(c) and t.num_rows == c.height
print(f"polars {pl.__version__}: {a.shape} from {arrow}, equal to {csv}: {same}")
sys.exit(0 if same else 1)
