"""The benchmark's trimmings experiment."""
