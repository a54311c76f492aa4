"""The benchmark's accuracy experiment."""
