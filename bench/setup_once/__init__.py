"""The benchmark's setup once experiment."""
