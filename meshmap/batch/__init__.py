"""Batches: a building's scans labelled at once on Dask, resumable, merged per floor in the layout frame.

* :mod:`~meshmap.batch.manifest`: the manifest (CSV or YAML, one row per scan) -> :class:`ScanJob`;
* :mod:`~meshmap.batch.tasks`: what a worker runs for one scan (``meshmap label`` into a private folder);
* :mod:`~meshmap.batch.store`: input keys, atomic scan folders, what a resumed run may skip;
* :mod:`~meshmap.batch.run`: the Dask client, the task graph, the progress bar.

Dask (``pip install 'meshmap[batch]'``) is imported only when a batch runs.
"""

from meshmap.batch.manifest import ScanJob, read_manifest
from meshmap.batch.run import BatchResult, run_batch

__all__ = ["ScanJob", "read_manifest", "BatchResult", "run_batch"]
