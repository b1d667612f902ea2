"""Library-scale solving (``python -m core batch``): inputs found and grouped (`inputs`), one job
solved in a worker (`job`), run on Dask (`engine`), the summary table (`summary`), the progress
line (`progress`) and the HTML report (`report`), tied together by `run`. Dask is imported only
when a batch runs; Blender's extension leaves this package out."""
