"""The benchmark's render experiment."""
