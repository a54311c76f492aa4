"""One module per experiment; each returns plain, JSON-ready records (see ``bench/__init__``).

    accuracy.py   the paper's Table 1: every accuracy lens on every scene, our metric and the paper's
    timing.py     every timing lens × storage × backend on scene R; the few calls into the core's
                  internals (``fft_floor``, ``bank_generation``) live there, in one place
    focus.py      a point reflector off-centre must focus within one voxel with every timing lens
    sweeps.py     where methods fail: near planes, wide offsets, λ, trimmed windows, photon noise
    trimmings.py  which trimmed RSD Table 1 measured: every memory-matched trimming of the kernel
                  array on the seven targets, the paper's metric, against the paper's ratios
"""
