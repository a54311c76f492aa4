"""The benchmark's sized experiment."""
