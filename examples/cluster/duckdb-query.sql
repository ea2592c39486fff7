-- Queries over the shard directories' exact per-run records (study/shard-*/records.csv, or
-- records.parquet with --format parquet; one row per run: the run index, each dispersed input
-- in its unit, the outputs, outcome, error_kind, error). Every number is written in its
-- shortest round-trip form (Parquet: as the double itself), so these are the exact doubles vsb
-- computed.
--
--   duckdb < examples/cluster/duckdb-query.sql

-- The runs of all shards as one table (read_csv takes the glob, and union_by_name is not needed:
-- every shard of one study has the same columns).
CREATE VIEW runs AS
SELECT * FROM read_csv('study/shard-*/records.csv', header = true, nullstr = '',
                       types = {'run': 'UBIGINT'});

-- Shards flown with `--format parquet` (a vsb built with the parquet feature) hold
-- records.parquet instead: the same columns, typed in the file (run UBIGINT, inputs and outputs
-- DOUBLE, NULL where the CSV is empty), read without any options. Use this view instead:
--
--   CREATE VIEW runs AS SELECT * FROM read_parquet('study/shard-*/records.parquet');
--
-- (or both: SELECT * FROM read_csv(…) UNION ALL SELECT * FROM read_parquet(…) for a study whose
-- shards were flown in both formats.)

-- Outcomes and failure kinds.
SELECT outcome, error_kind, count(*) AS runs,
       round(100.0 * count(*) / sum(count(*)) OVER (), 3) AS percent
FROM runs GROUP BY ALL ORDER BY runs DESC;

-- Perigee quantiles of the successful runs (type 7 like vsb's summary: quantile_cont).
SELECT quantile_cont(perigee_altitude_km, [0.01, 0.05, 0.5, 0.95, 0.99]) AS perigee_km_q
FROM runs WHERE outcome <> 'failed';

-- Which dispersed input moves the perigee most: correlation of each with the perigee.
SELECT corr(stage3_ignition_delay_s, perigee_altitude_km) AS delay3,
       corr(launch_elevation_deg, perigee_altitude_km)    AS elevation,
       corr(stage3_isp_s, perigee_altitude_km)            AS isp3
FROM runs WHERE outcome <> 'failed';

-- The ten lowest-perigee runs, to replay one with `vsb montecarlo --seed S --run I`.
SELECT run, perigee_altitude_km, apogee_altitude_km FROM runs
WHERE outcome <> 'failed' ORDER BY perigee_altitude_km LIMIT 10;
