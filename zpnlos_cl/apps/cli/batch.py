"""``zpnlos batch``: many captures on a Dask cluster.
"""

from __future__ import annotations

import sys
from pathlib import Path

from .common import print_json
from .reconstructing import reconstruct_options


def cmd_batch(args) -> int:
    """Reconstruct many captures on a Dask cluster (zpnlos_cl.batch); exit 1 if any failed."""
    from ..batch.run import run_batch
    from ..batch.summary import format_row

    out = Path(args.out)
    bars = []  # the bar, once the number of captures is known

    def progress(row, done: int, total: int) -> None:
        if args.quiet:
            return
        if not bars and sys.stderr.isatty():
            from tqdm import tqdm

            bars.append(tqdm(total=total, desc="batch", unit="capture", leave=False,
                             file=sys.stderr))
        if row is None:  # the tasks are submitted
            return
        if args.verbose:
            line = format_row(row, done, total)
            if bars:
                bars[0].write(line, file=sys.stderr)
            else:
                print(line, file=sys.stderr, flush=True)
        if bars:
            bars[0].update(1)

    try:
        options = reconstruct_options(args)  # the same options as zpnlos reconstruct
        summary = run_batch(args.inputs, out, scheduler=args.scheduler, workers=args.workers,
                            device=options.pop("device"), cpu_threads=args.cpu_threads,
                            progress=progress, lens=args.lens, storage=args.storage,
                            z_min=args.z_min, z_max=args.z_max, planes=args.planes,
                            z_auto=args.z_auto, **options)
    finally:
        for bar in bars:
            bar.close()
    if args.json:
        print_json(summary.as_dict())
    elif not args.quiet:
        counts = summary.counts
        print(f"{len(summary.rows)} captures: {counts['done']} done, {counts['skipped']} skipped, "
              f"{counts['failed']} failed in {summary.elapsed_s:.1f} s on {summary.scheduler}; "
              f"summary in {out / 'summary.csv'} and summary.json")
        for row in summary.failed:
            print(f"failed: {row.capture}: {row.error}")
    return 0 if summary.ok else 1
