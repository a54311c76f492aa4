"""The peers run beside zpnlos-cl: f-k migration (NumPy port) and tal."""
