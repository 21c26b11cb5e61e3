"""Write a SUMO corridor (network and demand) for a scenario; regenerates the shipped one.

Usage::

    python tools/make_sumo_network.py [--scenario arcadia|PATH] [--out src/ecoacc/data/sumo]

The generator is :mod:`ecoacc.envs.sumo.build` (its docstring says what it writes and where the
demand figures come from); the SUMO environment runs it by itself, on first use and cached, for
any scenario that does not fit the shipped corridor, so this tool is needed only to regenerate
the shipped files. Needs ``netconvert``: ``pip install "ecoacc[sumo]"``.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ecoacc.config.scenario import load_scenario
from ecoacc.envs.sumo import network as sn
from ecoacc.envs.sumo.build import build_corridor
from ecoacc.errors import EcoAccError


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="arcadia")
    ap.add_argument("--out", type=Path, default=Path(__file__).resolve().parents[1]
                    / "src" / "ecoacc" / "data" / "sumo")
    args = ap.parse_args(argv)
    try:
        net_path = build_corridor(load_scenario(args.scenario), args.out, verbose=True)
    except EcoAccError as exc:
        sys.exit(f"make_sumo_network: error: {exc}")
    print(f"wrote {net_path} and {args.out / sn.ROUTE_FILE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
