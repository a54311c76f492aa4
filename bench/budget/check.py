"""``--check`` of the memory-budget runs (``results.json``'s ``budget``)."""

from __future__ import annotations

from bench.core.config import BACKEND_TOLERANCE


def check_budget(results, problems) -> None:
    """Within a budget, the measured device peak never exceeds it (nor the plan), and the volume
    equals the unbudgeted one."""
    budget = results.get("budget")
    if budget is None:
        return
    if {r.get("case") for r in budget.get("runs", [])} != {"single", "pulse", "file"}:
        problems.append("budget: the single, pulse and file cases are not all there")
    for r in budget.get("runs", []):
        where = f"budget {r.get('case')}/{r.get('lens')}"
        for name in ("allocated_bytes", "planned_bytes", "budget_bytes", "budget_s", "free_s",
                     "max_difference"):
            problems.finite(r.get(name), f"{where}.{name}")
        used, planned = r.get("allocated_bytes", 0), r.get("planned_bytes", 0)
        if not used <= planned <= r.get("budget_bytes", 0):
            problems.wrong(f"{where}: allocated {r.get('allocated_bytes')} B, planned "
                           f"{r.get('planned_bytes')} B, budget {r.get('budget_bytes')} B")
        if not r.get("max_difference", 1.0) <= BACKEND_TOLERANCE:
            problems.wrong(f"{where}: the budgeted volume differs from the unbudgeted one by "
                           f"{r.get('max_difference')} of its maximum (> {BACKEND_TOLERANCE})")
