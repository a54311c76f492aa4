"""What every experiment shares: configuration, helpers, provenance, the docs' numbers."""
