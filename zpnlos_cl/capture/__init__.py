"""The capture: its model (one laser, confocal, several lasers), H read lazily from a file, the
raw-data clean-up, and where in time and depth its light lies (the signal range).
"""
