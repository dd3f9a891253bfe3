"""``teleimpedance hands``: the registered hands and controllers (``--json`` for scripts)."""

from __future__ import annotations

import argparse
import json
import sys

from controllers.registry import controller_names, get_controller
from sim.hands import get_hand, hand_names


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="teleimpedance hands",
        description="List the registered hands (motors, sensors, default controller) and "
        "controllers (modes, parameters).",
    )
    p.add_argument("--json", action="store_true", help="one JSON document on stdout")
    a = p.parse_args(argv)
    hands = [get_hand(n).as_dict() for n in hand_names()]
    ctls = [get_controller(n).as_dict() for n in controller_names()]
    if a.json:
        sys.stdout.write(json.dumps({"hands": hands, "controllers": ctls}, indent=2) + "\n")
        return 0
    out = ["hands:"]
    for h in hands:
        motors = ", ".join(
            f"{m['name']} (N {m['gear_ratio']:g}, I_max {m['current_limit']:.3g} A, "
            f"{m['holding_torque']:.3g} Nm)"
            for m in h["motors"]
        )
        out.append(f"  {h['name']}: {h['description']}")
        out.append(f"    controller {h['default_controller']}; {len(h['motors'])} motors: {motors}")
    out.append("controllers:")
    for c in ctls:
        out.append(f"  {c['name']}: {c['description']}")
        out.append(f"    modes {c['modes']}; inputs {c['inputs']}; motors {c['motors']}")
    sys.stdout.write("\n".join(out) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
