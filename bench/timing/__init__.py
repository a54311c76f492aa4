"""The benchmark's timing experiment."""
