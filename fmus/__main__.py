"""Command line: build the FMUs, or bake a trained network into a copy of the estimator FMU.

python -m fmus build [--fmi {2,3}] [--out DIR] [--force] [NAME ...]
python -m fmus bake NETWORK.npz --out ESTIMATOR.fmu [--estimator FMU]
python -m fmus ports [--fmi {2,3}] [NAME ...]   (a Markdown table of every FMU's variables)
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from . import build


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m fmus", description=__doc__.splitlines()[0])
    commands = parser.add_subparsers(dest="command", required=True)
    build_cmd = commands.add_parser("build", help="build the FMUs (all four unless named)")
    build_cmd.add_argument("names", nargs="*", metavar="NAME", help=f"any of {', '.join(build.FMU_SPECS)}")
    build_cmd.add_argument(
        "--out",
        type=Path,
        help="output folder (default: the user's cache, $XDG_CACHE_HOME/phri-cosim/fmus/<content key>)",
    )
    build_cmd.add_argument("--force", action="store_true", help="rebuild even when up to date")
    build_cmd.add_argument(
        "--fmi",
        type=int,
        choices=build.FMI_VERSIONS,
        default=2,
        help="the FMI version: 2 (default) or 3 (arrays for vectors; the default folder's fmi3/)",
    )
    bake_cmd = commands.add_parser("bake", help="copy the estimator FMU with a trained network inside")
    bake_cmd.add_argument("network", type=Path, help="trained network file (.npz)")
    bake_cmd.add_argument("--out", type=Path, required=True, help="the new FMU file")
    bake_cmd.add_argument("--estimator", type=Path, help="estimator FMU to copy (default: build it)")
    ports_cmd = commands.add_parser("ports", help="print the variables of the FMUs as a Markdown table")
    ports_cmd.add_argument("names", nargs="*", metavar="NAME", help=f"any of {', '.join(build.FMU_SPECS)}")
    ports_cmd.add_argument("--fmi", type=int, choices=build.FMI_VERSIONS, default=2, help="the FMI version")
    args = parser.parse_args(argv)

    try:
        if args.command == "build":
            unknown = [n for n in args.names if n not in build.FMU_SPECS]
            if unknown:
                raise ValueError(f"unknown FMU {', '.join(unknown)}: choose from {', '.join(build.FMU_SPECS)}")
            for name in args.names or list(build.FMU_SPECS):
                if args.force or build.is_stale(name, args.out, args.fmi):
                    print(f"built {build.build(name, args.out, args.fmi)}")
                else:
                    print(f"up to date {build.fmu_path(name, args.out, args.fmi)}")
        elif args.command == "ports":
            paths = build.ensure_built(args.names or None, fmi=args.fmi)
            for name, path in paths.items():
                print(port_table(name, path))
        else:
            estimator = args.estimator or build.ensure_built(["estimator"])["estimator"]
            if not estimator.is_file():
                raise ValueError(f"{estimator}: estimator FMU not found")
            print(f"baked {build.bake_network(estimator, args.network, args.out)}")
    except (ValueError, OSError) as error:
        print(f"python -m fmus {args.command}: {error}", file=sys.stderr)
        return 2
    return 0


def port_table(name: str, path: Path) -> str:
    """The FMU's variables as a Markdown table: an FMI 2.0 vector ``x[1]``, ``x[2]`` folded to one row ``x[1..2]``;
    an FMI 3.0 array one row of type ``Float64[2]``."""
    import re

    from fmpy import read_model_description

    element = re.compile(r"^(?P<base>.+)\[(?P<index>\d+)\]$")
    groups: dict[str, list] = {}
    for v in read_model_description(str(path)).modelVariables:
        match = element.match(v.name)
        groups.setdefault(match["base"] if match else v.name, []).append(v)
    lines = [
        f"**{name}** (`{path.name}`)",
        "",
        "| name | causality | type | unit | start | meaning |",
        "|---|---|---|---|---|---|",
    ]
    for base, variables in groups.items():
        first = variables[0]
        label = f"{base}[1..{len(variables)}]" if element.match(first.name) else base
        dimensions = [str(d.start) for d in getattr(first, "dimensions", None) or []]
        kind = f"{first.type}[{','.join(dimensions)}]" if dimensions else first.type
        values = [value for v in variables for value in (str(v.start).split() if dimensions and v.start else [v.start])]
        starts = "" if first.causality in ("output", "independent") else ", ".join(_readable(x) for x in values)
        meaning = re.sub(r" \(component \d+\)$", "", first.description or "")
        lines.append(f"| `{label}` | {first.causality} | {kind} | {first.unit or ''} | {starts} | {meaning} |")
    return "\n".join(lines) + "\n"


def _readable(value: str | None) -> str:
    try:
        return f"{float(value):.6g}"
    except (TypeError, ValueError):
        return "" if value is None else f"'{value}'"


if __name__ == "__main__":
    sys.exit(main())
