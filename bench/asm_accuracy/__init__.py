"""The benchmark's asm accuracy experiment."""
