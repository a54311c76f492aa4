"""``--check`` of the lens × storage × backend timing runs (``results.json``'s ``timing``):
complete, every bank's bytes the documented formula's, OpenCL and NumPy within
``BACKEND_TOLERANCE`` of each other."""

from __future__ import annotations

from bench.core.config import (BACKEND_TOLERANCE, STORAGES, lens_key, predicted_bank_bytes,
                               timing_lenses)


def check_timing(results, problems) -> None:
    meta = results.get("meta", {})
    wall, planes = meta.get("wall", 0), meta.get("planes", 0)
    timing = results.get("timing")
    if timing is None:
        problems.append("timing section missing")
        return
    backends = meta.get("backends", [])
    agreement = {(r["lens"], r["storage"]): r for r in timing.get("backend_agreement", [])}
    for lens in timing_lenses(wall):
        key = lens_key(lens, wall)
        for storage in STORAGES:
            for backend in backends:
                rec = [r for r in timing["runs"] if r["lens"] == key and r["storage"] == storage
                       and r["backend"] == backend]
                where = f"timing {key}/{storage}/{backend}"
                if len(rec) != 1:
                    problems.append(f"{where}: {len(rec)} records")
                    continue
                r = rec[0]
                for name in ("bank_bytes", "predicted_bank_bytes", "allocated_bytes",
                             "generation_s", "propagation_s", "total_s", "agreement_rmse"):
                    problems.finite(r.get(name), f"{where}.{name}")
                if not r.get("device"):
                    problems.append(f"{where}.device missing")
                if backend == "opencl" and storage == "fly":
                    problems.finite(r.get("fft_floor_s"), f"{where}.fft_floor_s")
                    problems.finite(r.get("floor_ratio"), f"{where}.floor_ratio")
                if r.get("bank_bytes") != r.get("predicted_bank_bytes"):
                    problems.wrong(f"{where}: bank of {r.get('bank_bytes')} bytes, predicted "
                                   f"{r.get('predicted_bank_bytes')}")
                formula = predicted_bank_bytes(lens, storage, wall, planes,
                                               r.get("fft_shape") or (0, 0))
                if r.get("predicted_bank_bytes") != formula:
                    problems.wrong(f"{where}: recorded prediction {r.get('predicted_bank_bytes')} "
                                   f"is not the documented formula ({formula})")
            if {"opencl", "numpy"} <= set(backends):
                pair = agreement.get((key, storage))
                where = f"timing {key}/{storage}: OpenCL against NumPy"
                if pair is None:
                    problems.append(f"{where} missing (timing.backend_agreement)")
                elif not (isinstance(pair.get("relative"), (int, float))
                          and pair["relative"] <= BACKEND_TOLERANCE):
                    problems.wrong(f"{where}: max difference {pair.get('relative')!r} of the "
                                   f"maximum, above {BACKEND_TOLERANCE:g}")
    for r in timing.get("fly_floor_repeats", []):
        problems.finite(r.get("ratio"), "fly_floor_repeats.ratio")
    if not timing.get("fly_floor_repeats"):
        problems.append("timing.fly_floor_repeats empty")
    if not timing.get("bank_generation"):
        problems.append("timing.bank_generation empty")
