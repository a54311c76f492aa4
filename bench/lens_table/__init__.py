"""The benchmark's lens table experiment."""
