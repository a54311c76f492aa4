"""The fast-defaults experiment's findings as data (``experiments/defaults.py``): each target's
numbers and verdict, derived from the results alone so that the report and the check read the
same rule.

Targets (ratios within one run):

* the default 6-cycle RSD pulse on the benchmark capture: ≥ PULSE_VKFFT_GOAL × tal.pf_dev per
  plane where its FFT library is a fast one (scipy on a CPU device, VkFFT), ≥ PULSE_REIKNA_GOAL ×
  on reikna (``--fft reikna``, or the default without either); focus RMSE ≤
  PULSE_RMSE_GOAL against the exact model (native, ``fly``, per-frequency);
* the confocal pulse: the default ≥ CONFOCAL_SPEEDUP_GOAL × faster end to end than the same
  model summed per frequency, within CONFOCAL_RMSE_GOAL of it (whole volume), and no slower end
  to end than f-k migration in NumPy (the float32 port);
* single frequency: the default ≥ SINGLE_GOAL × faster end to end than ``--sampling native`` at
  focus RMSE ≤ SINGLE_RMSE_GOAL;
* VkFFT on the device: the gain of the measured launch parameters per 512² FFT.
"""

from __future__ import annotations

PULSE_VKFFT_GOAL = 15.0
PULSE_REIKNA_GOAL = 6.0
PULSE_RMSE_GOAL = 0.01
CONFOCAL_SPEEDUP_GOAL = 4.0
CONFOCAL_RMSE_GOAL = 1e-3
SINGLE_GOAL = 3.0
SINGLE_RMSE_GOAL = 0.02
FK_PORT = "f-k migration (NumPy float32 port)"


def run_named(runs: list[dict], name: str) -> dict | None:
    return next((r for r in runs if r["name"] == name), None)


FLAGS = "auto + asm + VkFFT flags"  # the model of the last releases' fast flags
REIKNA_FLAGS = "auto + asm flags, --fft reikna"


def pulse_findings(pulse: dict) -> dict:
    """The pulse targets against tal.pf_dev per plane, for the default and the default on
    reikna, and for the fast flags' model on each FFT library: {row name: finding}."""
    tal = pulse.get("tal", {}).get("per_plane_s")
    out = {}
    for name, goal in (("default", None), ("default, --fft reikna", PULSE_REIKNA_GOAL),
                       ("default, --fft vkfft", PULSE_VKFFT_GOAL), (FLAGS, PULSE_VKFFT_GOAL),
                       (REIKNA_FLAGS, PULSE_REIKNA_GOAL)):
        run = run_named(pulse["runs"], name)
        if run is None or not tal:
            continue
        if goal is None:  # the default's library: the fast goal unless it fell back to reikna
            goal = PULSE_REIKNA_GOAL if run["fft"] == "reikna" else PULSE_VKFFT_GOAL
        ratio = tal / run["propagation_per_plane_s"]
        out[name] = {"fft": run["fft"], "storage": run["storage"], "sampling": run["sampling"],
                     "x_tal": ratio, "goal": goal, "focus_rmse": run["focus_rmse"],
                     "met": ratio >= goal and run["focus_rmse"] <= PULSE_RMSE_GOAL}
    return out


def confocal_finding(confocal: dict, name: str) -> dict | None:
    """One model against its per-frequency twin and the f-k port."""
    run = run_named(confocal["runs"], name)
    twin = run_named(confocal["runs"], name + ", per-frequency")
    port = run_named(confocal.get("peers", []), FK_PORT)
    if run is None or twin is None:
        return None
    out = {"speedup": twin["total_s"] / run["total_s"],
           "speedup_propagation": twin["timings_s"]["propagation"]
           / run["timings_s"]["propagation"],
           "volume_rmse": run["volume_rmse_vs_per_frequency"], "seconds": run["total_s"],
           "per_frequency_s": twin["total_s"], "first_call_s": run.get("first_call_s"),
           "inverse_ffts_per_plane": run["inverse_ffts_per_plane"],
           "per_frequency_inverse_ffts_per_plane": twin["inverse_ffts_per_plane"],
           "storage": run["storage"], "fft": run["fft"], "sampling": run["sampling"]}
    out["met_speedup"] = out["speedup"] >= CONFOCAL_SPEEDUP_GOAL
    out["met_rmse"] = out["volume_rmse"] <= CONFOCAL_RMSE_GOAL
    if port is not None:
        out["fk_port_s"] = port["seconds"]
        out["x_fk_port"] = port["seconds"] / run["total_s"]
        out["met_fk"] = run["total_s"] <= port["seconds"]
        if out.get("first_call_s"):
            out["x_fk_port_first_call"] = port["seconds"] / out["first_call_s"]
    return out


def confocal_findings(confocal: dict) -> dict:
    """The confocal targets for the default and for the fast flags' model: {row name: finding}."""
    found = {name: confocal_finding(confocal, name) for name in ("default", FLAGS)}
    return {name: f for name, f in found.items() if f is not None}


def single_findings(single: dict) -> dict:
    """The single-frequency target, the default against ``--sampling native`` (and the fast
    flags' model, auto against native): {row name: finding}."""
    out = {}
    for name, base in (("default", "--sampling native"),
                       ("asm + VkFFT flags, --sampling auto",
                        "asm + VkFFT flags, --sampling native")):
        run, native = run_named(single["runs"], name), run_named(single["runs"], base)
        if run is None or native is None:
            continue
        out[name] = {"against": base, "speedup": native["timings_s"]["total"]
                     / run["timings_s"]["total"], "focus_rmse": run["focus_rmse"],
                     "sampling": run["sampling"], "storage": run["storage"], "fft": run["fft"],
                     "native_s": native["timings_s"]["total"],
                     "seconds": run["timings_s"]["total"]}
        out[name]["met"] = (out[name]["speedup"] >= SINGLE_GOAL
                            and run["focus_rmse"] <= SINGLE_RMSE_GOAL)
    return out


def fft_findings(fft: dict) -> dict:
    """The measured launch parameters' gain per 512² VkFFT (the tuner's own and interleaved)."""
    ms = fft.get("ms_per_frame", {})
    entry = fft.get("tuning_entry") or {}
    out = {}
    if "VkFFT tuned" in ms and "VkFFT default" in ms:
        out["gain_interleaved"] = ms["VkFFT default"] / ms["VkFFT tuned"]
    if entry:
        out["gain_tuner"] = entry.get("gain")
        out["parameters"] = entry.get("parameters")
        out["tuning_s"] = entry.get("tuning_s")
    if "NumPy (complex64, 1 core)" in ms:
        best = min(v for k, v in ms.items() if not k.startswith("NumPy"))
        out["x_numpy"] = ms["NumPy (complex64, 1 core)"] / best
    return out


def derive_defaults(results: dict) -> dict:
    """Every finding of the experiment (stored as ``results['findings']``)."""
    return {"pulse": pulse_findings(results["pulse"]),
            "confocal": confocal_findings(results["confocal"]),
            "single": single_findings(results["single"]),
            "fft": fft_findings(results.get("fft", {}))}
