"""The benchmark's sweeps experiment."""
