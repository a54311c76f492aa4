"""The benchmark's illumination cost experiment."""
