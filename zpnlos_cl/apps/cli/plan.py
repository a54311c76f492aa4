"""``zpnlos plan``: what fits a memory budget, without reconstructing.
"""

from __future__ import annotations

from ...errors import OptionError, ZpnlosError
from .common import (
    EXIT_USAGE,
    add_read_options,
    human_bytes,
    input_path,
    load_capture,
    print_json,
)
from .reconstructing import add_arguments, command_setup


def cmd_plan(args) -> int:
    """Without reconstructing: every lens × storage that fits the budget, its predicted device
    bytes, bank bytes and relative time (FFT passes), and the plan it would pick."""
    from ...physics import storage as storages
    from ...physics.lenses import LENS_NAMES, Lens

    _, capture = load_capture(args, input_path(args.capture))
    chosen = command_setup(capture, args)
    budget = chosen.options.memory_budget
    lenses = [chosen.lens] + [Lens(name) for name in LENS_NAMES if name != chosen.lens.name]
    rows = [plan_row(chosen, lens, mode, budget) for lens in lenses
            for mode in storages.storages_for(lens)]
    fitting = [r for r in rows if r["fits"]]
    fastest = min((r["passes"] for r in fitting), default=1.0)
    for row in fitting:
        row["relative_time"] = row["passes"] / fastest
    mine = [r for r in fitting if r["lens"] == chosen.lens.label]
    pick = min(mine, key=lambda r: (r["passes"], r["device_bytes"])) if mine else None
    report = {"device": chosen.engine.device_name,
              "budget_bytes": budget,
              "planes": len(chosen.grid.z), "frequencies": len(chosen.frequencies),
              "confocal": bool(getattr(chosen.capture, "confocal", False)),
              "lasers": len(getattr(chosen.capture, "captures", [None])),
              "fft_shape": list(chosen.geometry.fft_shape), "rows": rows, "pick": pick,
              "choices": {name: c.as_dict() for name, c in chosen.choices.items()},
              "pulse_sum": chosen.pulse_sum}
    if args.json:
        print_json(report)
        return 0 if pick else EXIT_USAGE
    print(f"{capture.shape[1]}x{capture.shape[0]} wall, {report['planes']} planes, "
          f"{report['frequencies']} frequencies"
          + (", confocal" if report["confocal"] else
             f" × {report['lasers']} lasers" if report["lasers"] > 1 else "")
          + f", FFT frame {chosen.geometry.fft_shape[1]}x"
          f"{chosen.geometry.fft_shape[0]}, on {report['device']}"
          + (f", {report['pulse_sum']} pulse sum ({inverse_ffts(report)} inverse FFT"
             f"{'' if inverse_ffts(report) == 1 else 's'} per plane)"
             if chosen.frequencies.is_pulse else "")
          + ("" if budget is None else f", budget {human_bytes(report['budget_bytes'])}"))
    print(f"{'lens':<14}{'storage':<10}{'device memory':>15}{'bank':>12}{'batch':>7}"
          f"{'group':>7}{'time':>7}")
    for row in fitting:
        mark = "*" if row is pick else " "
        print(f"{mark}{row['lens']:<13}{row['storage']:<10}{human_bytes(row['device_bytes']):>15}"
              f"{human_bytes(row['bank_bytes']):>12}{row['batch']:>7}{row['group']:>7}"
              f"{row['relative_time']:>6.2f}x")
    refused = [f"{r['lens']} {r['storage']}" for r in rows if not r["fits"]]
    if refused:
        print("do not fit: " + ", ".join(refused))
    if pick is None:
        raise OptionError(f"no storage of {chosen.lens.label} fits; "
                          + next(r["reason"] for r in rows if r["lens"] == chosen.lens.label))
    print(f"fastest that fits: {pick['lens']} {pick['storage']}, batch {pick['batch']}, "
          f"{pick['group']} frequencies at a time, {human_bytes(pick['device_bytes'])}"
          + (f", planes in {pick['pieces']} ranges with a bank each" if pick["pieces"] > 1
             else ""))
    print("the reconstruction takes: " + "; ".join(
        f"{name} {c.value} ({c.why})" for name, c in chosen.choices.items()))
    return 0


def inverse_ffts(report: dict) -> int:
    """Inverse FFTs per plane of the report's pulse sum (one per laser and frequency, or one)."""
    from ...physics.pulse_sum import inverse_ffts_per_plane

    return inverse_ffts_per_plane(report["pulse_sum"], report["frequencies"] * report["lasers"])


def plan_row(chosen, lens, mode: str, budget) -> dict:
    """One row of ``zpnlos plan``: the plan of ``lens`` with storage ``mode``, or why none fits."""
    from ...physics import storage as storages

    row = {"lens": lens.label, "storage": mode, "fits": False,
           "bank_bytes": storages.bank_bytes(lens, mode, len(chosen.grid.z),
                                             chosen.geometry.bank_kernel(lens),
                                             chosen.geometry.fft_shape, len(chosen.frequencies))}
    try:
        plan = chosen.plan(budget, lens=lens, storage=mode)
    except ZpnlosError as error:
        return row | {"reason": str(error)}
    return row | {"fits": True, "device_bytes": plan.total, "batch": plan.batch,
                  "group": plan.group, "pieces": plan.pieces, "passes": plan.passes}


def add_parser(commands, common) -> None:
    """The ``zpnlos plan`` subcommand."""
    plan = commands.add_parser("plan", parents=[common], help="what fits a memory budget: "
                               "every lens x storage, its device bytes and relative time")
    plan.add_argument("capture", help="capture file (any format zpnlos info reads)")
    add_arguments(plan)
    add_read_options(plan)
    plan.set_defaults(func=cmd_plan)
