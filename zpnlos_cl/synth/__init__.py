"""Synthetic captures: analytic point reflectors, the paper's scenes and meshes, and the
three-bounce transient renderer.
"""
