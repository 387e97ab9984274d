"""Studies of the closed loop at scale: a study is data (:mod:`studies.spec`), run in chunks
of cases by the batch driver (:mod:`harness.batch`) on a Dask cluster (:mod:`studies.engine`),
written as one Parquet table with provenance under ``build/studies/``."""
