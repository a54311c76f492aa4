"""The applications built on the library: the ``zpnlos`` command line and batches on Dask.
"""
