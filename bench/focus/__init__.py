"""The benchmark's focus experiment."""
