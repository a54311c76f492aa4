"""``zpnlos devices``: the OpenCL devices and the default.
"""

from __future__ import annotations

from ...errors import ZpnlosError
from .common import EXIT_USAGE, print_json


def cmd_devices(args) -> int:
    """List every OpenCL platform and device, and which is the default and why."""
    from ...backends.opencl.device import choose_device, list_devices

    found = list_devices()
    try:
        default = choose_device(args.device)
    except ZpnlosError as error:
        default = None
        reason = str(error)
    rows = []
    for p, d, device in found:
        chosen = default is not None and (p, d) == (default.platform_index, default.device_index)
        rows.append({"id": f"{p}:{d}", "name": device.name.strip(),
                     "platform": device.platform.name.strip(),
                     "version": device.version.strip(),
                     "memory_gib": round(device.global_mem_size / 2**30, 2),
                     "default": chosen})
    if args.json:
        print_json({"devices": rows, "default": None if default is None else {
            "id": f"{default.platform_index}:{default.device_index}", "reason": default.reason}})
        return 0
    for row in rows:
        mark = "*" if row["default"] else " "
        print(f"{mark} {row['id']}  {row['name']}  [{row['platform']}, {row['version']}, "
              f"{row['memory_gib']} GiB]")
    if default is None:
        print(f"no default device: {reason}")
        return EXIT_USAGE
    print(f"default: {default.platform_index}:{default.device_index} ({default.reason}); "
          "choose another with --device P:D or PYOPENCL_CTX")
    return 0


def add_parser(commands, common) -> None:
    """The ``zpnlos devices`` subcommand."""
    devices = commands.add_parser("devices", parents=[common], help="list OpenCL devices")
    devices.set_defaults(func=cmd_devices)
