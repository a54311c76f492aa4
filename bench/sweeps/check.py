"""``--check`` of the failure sweeps (``results.json``'s ``sweeps``): every sweep there,
every number finite."""

from __future__ import annotations


def check_sweeps(results, problems) -> None:
    sweeps = results.get("sweeps")
    if not results.get("meta", {}).get("sweeps"):
        return
    if not sweeps:
        problems.append("sweeps section missing")
        return
    needed = {"near": ("rmse", "artifact", "gt_corr"), "offset": ("rmse", "artifact"),
              "wavelength": ("rmse",), "trimmed": ("rmse", "gt_corr"),
              "photons": ("rmse", "gt_corr")}
    for name, fields in needed.items():
        rows = sweeps.get(name, [])
        if not rows:
            problems.append(f"sweeps.{name} empty")
        for r in rows:
            for f in fields:
                if f in r or f == "rmse":
                    problems.finite(r.get(f), f"sweeps.{name}.{r['sweep']}.{r['param']}."
                                    f"{r['lens']}.{f}", nullable=(f != "rmse"))
