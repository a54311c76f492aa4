"""The benchmark's fft check experiment."""
