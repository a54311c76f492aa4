"""The benchmark's command-time experiment: the whole ``zpnlos reconstruct`` of measured captures
against f-k migration on the same captures."""
