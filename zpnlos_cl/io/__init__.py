"""Files in and out: HDF5 helpers, atomic writes, the capture formats (``formats/``) and
reconstruction files.
"""
