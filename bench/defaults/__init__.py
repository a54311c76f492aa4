"""The benchmark's defaults experiment."""
