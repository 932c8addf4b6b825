"""Share of `slipped` per object family in two runs of the main job (`benchmarks.main_job`).

Reads two main_job.json files, each written by `python -m benchmarks.main_job` (default: the runs
just before and just after the faithful hulls and the grip-force setting, kept from commits 768091c
and a1462db as `main_job_before_hulls.json` and `main_job_after_hulls.json`), and counts per
family, per protocol, the trials aimed at an object (`no_grasp` trials have no target and are left
out) and how many slipped.
Writes benchmarks/results/main_job_slips.md and .json.

Run:  python -m benchmarks.main_job_slips [--before PATH] [--after PATH] [--policy antipodal]
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any

RESULTS = Path(__file__).parent / "results"
PROTOCOLS = ("isolated", "cluttered")
_INDEX = re.compile(r"_\d+$")


def family(object_name: str) -> str:
    """`novel_blob_002` -> `novel/blob`: the source set and the generator family."""
    source, _, rest = object_name.partition("_")
    return f"{source}/{_INDEX.sub('', rest)}"


def slip_counts(main_job: dict[str, Any], policy: str) -> dict[str, dict[str, dict[str, int]]]:
    """protocol -> family -> {"trials", "slipped"} from a main_job.json's summary."""
    protocols = main_job["summary"]["policies"][policy]["protocols"]
    out: dict[str, dict[str, dict[str, int]]] = {}
    for protocol in PROTOCOLS:
        families: dict[str, dict[str, int]] = {}
        for row in protocols[protocol]["objects"]:
            if row["name"] == "(no target)":
                continue
            counts = families.setdefault(family(row["name"]), {"trials": 0, "slipped": 0})
            counts["trials"] += int(row["sr"]["n"])
            counts["slipped"] += int(row["causes"]["slipped"])
        out[protocol] = dict(sorted(families.items()))
    return out


def _share(counts: dict[str, int] | None) -> str:
    if not counts or counts["trials"] == 0:
        return "-"
    return f"{counts['slipped']}/{counts['trials']} ({counts['slipped'] / counts['trials']:.2f})"


def markdown(result: dict[str, Any]) -> str:
    lines = [
        "# `slipped` per family in the main job, before and after",
        "",
        f"Command: `{result['command']}`. Policy `{result['policy']}`; trials aimed at an object of the "
        "family (no_grasp trials have no target and are left out), slipped count and share.",
        "",
        f"- before: `{result['before']['file']}` ({result['before']['note']})",
        f"- after: `{result['after']['file']}` ({result['after']['note']})",
    ]
    for protocol in PROTOCOLS:
        before, after = result["before"]["families"][protocol], result["after"]["families"][protocol]
        lines += ["", f"## {protocol}", "", "| family | before | after |", "|---|---|---|"]
        for name in sorted(set(before) | set(after)):
            lines.append(f"| {name} | {_share(before.get(name))} | {_share(after.get(name))} |")
        totals = [
            {k: sum(c[k] for c in side.values()) for k in ("trials", "slipped")} for side in (before, after)
        ]
        lines.append(f"| all | {_share(totals[0])} | {_share(totals[1])} |")
    return "\n".join(lines) + "\n"


def describe(main_job: dict[str, Any]) -> str:
    versions = main_job.get("versions", {})
    version = versions.get("graspbench", "?") if isinstance(versions, dict) else "?"
    conditions = main_job.get("conditions", "not stated")
    return f"graspbench {version}, {main_job['wall_s']} s, conditions: {conditions}"


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--before", type=Path, default=RESULTS / "main_job_before_hulls.json")
    parser.add_argument("--after", type=Path, default=RESULTS / "main_job_after_hulls.json")
    parser.add_argument("--policy", default="antipodal")
    args = parser.parse_args()
    sides = {}
    for side, path in (("before", args.before), ("after", args.after)):
        data = json.loads(path.read_text(encoding="utf-8"))
        sides[side] = {"file": path.name, "note": describe(data), "families": slip_counts(data, args.policy)}
    result = {
        "command": "python -m benchmarks.main_job_slips "
        f"--before {args.before.name} --after {args.after.name} --policy {args.policy}",
        "policy": args.policy,
        **sides,
    }
    (RESULTS / "main_job_slips.json").write_text(json.dumps(result, indent=2) + "\n", encoding="utf-8")
    (RESULTS / "main_job_slips.md").write_text(markdown(result), encoding="utf-8")
    print(markdown(result))


if __name__ == "__main__":
    main()
