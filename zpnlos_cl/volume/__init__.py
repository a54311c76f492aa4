"""The reconstructed volume's grid: voxels in x and y, depth planes in z.
"""
