"""The benchmark's budget experiment."""
