"""The benchmark's batch throughput experiment."""
