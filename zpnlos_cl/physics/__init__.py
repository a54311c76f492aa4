"""The physics a reconstruction follows, shared by every backend: the phasor field's
frequencies, the lenses, how kernels are stored, where lenses fail, the propagation lattice
and the plane geometry (kernel lattice, FFT frame).
"""
