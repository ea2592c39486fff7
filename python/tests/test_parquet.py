"""Parquet per-run records (`vsb montecarlo --records FILE.parquet`, `--out DIR --format parquet`)
read by the tools analysts use — pandas (pyarrow engine), polars and DuckDB — against the CSV of
the same study.

Oracle: the shard's exact records.csv (every double in its shortest round-trip decimal form),
parsed by Python's float() (exact for shortest round-trip decimals) and by DuckDB's CSV reader:
the Parquet columns must hold the same doubles bit for bit, nulls where the CSV is empty, the
same strings.

Needs a vsb built with the `parquet` feature (`cargo build --features parquet`). Where the CLI
lacks it the tests are skipped, unless VSB_CLI_PARQUET=1 says it must have it (as CI does).
"""

from __future__ import annotations

import csv as csvmod
import math
import os

import pytest

from conftest import ROOT

pd = pytest.importorskip("pandas")
pytest.importorskip("pyarrow")
duckdb = pytest.importorskip("duckdb")
pl = pytest.importorskip("polars")

# missions/vsb30-3.toml with a first-stage thrust dispersion wide enough that some runs do not
# lift off, so failed rows (null outputs, an error kind, a message) interleave with successes.
NARROW = 'thrust_scale = { dist = "normal", sigma = 0.02 }'
WIDE = 'thrust_scale = { dist = "uniform", min = -0.9, max = 0.0 }'


STRINGS = ("outcome", "error_kind", "error")


def exact_csv(path):
    """The exact records.csv as columns: doubles via float() (None where empty), strings as is."""
    with open(path, newline="") as f:
        rows = list(csvmod.reader(f))
    header, body = rows[0], rows[1:]
    cols = {}
    for k, name in enumerate(header):
        cells = [r[k] for r in body]
        if name == "run":
            cols[name] = [int(x) for x in cells]
        elif name in STRINGS:
            cols[name] = cells
        else:
            cols[name] = [None if x == "" else float(x) for x in cells]
    return header, cols


def same_doubles(got, want):
    """Bit-for-bit equal, a null (None or NaN from a reader) where the CSV is empty."""
    for a, b in zip(got, want, strict=True):
        if b is None:
            assert a is None or math.isnan(a), (a, b)
        else:
            assert a is not None and a.hex() == b.hex(), (a, b)


@pytest.fixture(scope="module")
def study(cli, tmp_path_factory):
    d = tmp_path_factory.mktemp("parquet")
    text = (ROOT / "missions/vsb30-3.toml").read_text()
    assert NARROW in text
    mission = d / "wide.toml"
    mission.write_text(text.replace(NARROW, WIDE, 1))
    base = ["montecarlo", mission, "-n", "3000", "--seed", "9", "--shard", "0/1"]
    probe = cli(*base, "--out", d / "p", "--format", "parquet", check=False)
    if probe.returncode == 2 and "--features parquet" in probe.stderr:
        if os.environ.get("VSB_CLI_PARQUET") == "1":
            pytest.fail(f"VSB_CLI_PARQUET=1 but the CLI has no Parquet: {probe.stderr}")
        pytest.skip("this vsb was built without the parquet feature")
    assert probe.returncode == 0, probe.stderr
    cli(*base, "--out", d / "c")
    return d / "p" / "records.parquet", d / "c" / "records.csv"


def test_pandas_reads_the_same_cells_as_the_exact_csv(study):
    pq, csv = study
    p = pd.read_parquet(pq, engine="pyarrow")
    header, c = exact_csv(csv)
    assert list(p.columns) == header
    assert str(p["run"].dtype) == "uint64"
    assert p["run"].tolist() == c["run"]
    doubles = [k for k in header if k != "run" and k not in STRINGS]
    for k in doubles:
        assert str(p[k].dtype) == "float64", k
        same_doubles(p[k].tolist(), c[k])
    for k in STRINGS:
        assert p[k].fillna("").tolist() == c[k], k
    failed = (p["outcome"] == "failed").sum()
    assert failed > 100 and p.loc[p["outcome"] == "failed", "perigee_altitude_km"].isna().all()


def test_polars_reads_typed_columns(study):
    pq, csv = study
    p = pl.read_parquet(pq)
    header, c = exact_csv(csv)
    assert p.columns == header
    assert p.schema["run"] == pl.UInt64 and p.schema["outcome"] == pl.String
    assert p["run"].to_list() == c["run"]
    for k in header:
        if k != "run" and k not in STRINGS:
            assert p.schema[k] == pl.Float64, k
            same_doubles(p[k].to_list(), c[k])
    for k in STRINGS:
        assert [x or "" for x in p[k].to_list()] == c[k], k


def test_duckdb_sees_the_same_table_as_the_exact_csv(study):
    pq, csv = study
    con = duckdb.connect()
    con.execute(f"CREATE VIEW p AS SELECT * FROM read_parquet('{pq}')")
    con.execute(
        f"CREATE VIEW c AS SELECT * FROM read_csv('{csv}', header = true, nullstr = '', "
        "types = {'run': 'UBIGINT'})"
    )
    assert con.execute("SELECT count(*) FROM p").fetchone()[0] == 3000
    # Every row the same both ways (set difference treats NULLs as equal).
    for a, b in (("p", "c"), ("c", "p")):
        assert con.execute(f"SELECT count(*) FROM (SELECT * FROM {a} EXCEPT ALL SELECT * FROM {b})").fetchone()[0] == 0
    types = dict(con.execute("SELECT column_name, column_type FROM (DESCRIBE p)").fetchall())
    assert types["run"] == "UBIGINT" and types["apogee_altitude_km"] == "DOUBLE"
    assert types["outcome"] == "VARCHAR"
