#!/usr/bin/env bash
# The FFT check (bench/fft_check/run.py) on the default OpenCL device (PYOPENCL_CTX, else the first
# GPU, else PoCL's CPU device): the device, per-FFT times, single-frequency and 6-cycle pulse
# reconstructions at paper size (256² wall) for RSD (fly, asm), bZP and the 2-bit PZP with each
# FFT library and the NumPy path, against the FFT floor. Under 5 minutes on a current GPU, under
# 20 on a 2-core CPU.
#
#   bench/fft_check/gpu_check.sh [OUT_DIR] [--planes 256] [--pulse-planes 4] [--wall-points 256]
#
# OUT_DIR defaults to bench/results/fft-check-<host>/. PYTHON picks the interpreter (default:
# .venv/bin/python of the checkout if there is one, else python3).
set -euo pipefail
cd "$(dirname "$0")/.."
out="${1:-bench/results/fft-check-$(hostname)}"
shift || true
python="${PYTHON:-$([ -x .venv/bin/python ] && echo .venv/bin/python || echo python3)}"
export POCL_CACHE_DIR="${POCL_CACHE_DIR:-$PWD/build/pocl-cache}"
mkdir -p "$POCL_CACHE_DIR"
"$python" -c "import zpnlos_cl" 2>/dev/null || export PYTHONPATH="$PWD${PYTHONPATH:+:$PYTHONPATH}"
exec "$python" -m bench.fft_check.run --out "$out" "$@"
