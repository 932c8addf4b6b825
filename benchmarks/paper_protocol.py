"""The paper's physics protocol (isolated + cluttered) at a multiple of its trials, for chosen policies.

Run:  python -m benchmarks.paper_protocol [--policies baseline pcr antipodal] [--times 5]
          [--set realworld] [--out runs/paper-5x]

The paper ran 60 isolated trials (20 objects x 3) and 10 five-object clutter scenes per method;
`--times 5` runs 5 placements per (object, pose) and 50 clutter scenes, which narrows each interval
by about sqrt(5). It is `graspbench run --policies ... --trials T --scenes 10T --no-record --out OUT
--resume`: trials are committed as they finish, so a killed run is continued by running this again
with the same arguments. Writes benchmarks/results/paper_protocol_<set>_<T>x.md (the run's report:
rates with intervals, paired tests against the first policy) and .json (command, wall time of
this invocation, machine, outcome-deciding versions, summary). Where the run holds both a detector
X and X+csjo, the refinement's own effect is added: X+csjo paired with X on the same trials.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from benchmarks.machine import machine_info
from harness.report.summary import compare_with_baseline
from harness.report.tables import clutter_comparison_table, isolated_comparison_table, summarize_policy
from harness.runner.run import STORE_FILE
from harness.store import TrialStore
from harness.versions import outcome_versions

RESULTS = Path(__file__).parent / "results"
PAPER_CLUTTER_SCENES = 10
"""Clutter scenes per method in the paper's real-robot protocol."""


def run_args(
    policies: list[str], times: int, object_set: str, out: Path, seed: int, workers: int
) -> list[str]:
    """The `graspbench run` arguments this benchmark runs."""
    return [
        "run",
        "--set",
        object_set,
        "--policies",
        *policies,
        "--seed",
        str(seed),
        "--trials",
        str(times),
        "--scenes",
        str(PAPER_CLUTTER_SCENES * times),
        "--workers",
        str(workers),
        "--no-record",
        "--out",
        str(out),
        "--resume",
    ]


def refinement_comparisons(store_path: Path, policies: list[str]) -> tuple[str, list[dict]]:
    """(markdown, JSON rows) of every X+csjo paired with X, where both ran."""
    pairs = [(f"{name}+csjo", name) for name in policies if f"{name}+csjo" in policies]
    if not pairs:
        return "", []
    with TrialStore(store_path) as store:
        records = {name: list(store.records(name)) for pair in pairs for name in pair}
    isolated, clutter, rows = [], [], []
    for refined, plain in pairs:
        chosen = {plain: records[plain], refined: records[refined]}
        summaries = [summarize_policy(name, recs) for name, recs in chosen.items()]
        comparisons = compare_with_baseline(chosen, summaries)
        isolated += comparisons.isolated
        clutter += comparisons.clutter
        rows += comparisons.to_json()["isolated"] + comparisons.to_json()["clutter"]
    text = "\n".join([
        "## C-SJO's own effect: each refined policy paired with its detector",
        "",
        isolated_comparison_table(isolated).strip(),
        "",
        clutter_comparison_table(clutter).strip(),
        "",
    ])  # fmt: skip
    return text, rows


def main() -> None:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--policies", nargs="+", default=["baseline", "pcr", "antipodal"])
    parser.add_argument("--times", type=int, default=5, help="multiple of the paper's trials")
    parser.add_argument("--set", default="realworld", dest="object_set")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=None, help="run folder (default runs/paper-<set>-<T>x)")
    parser.add_argument("--workers", type=int, default=0, help="worker processes (0: all cores)")
    parser.add_argument("--conditions", default="", help="what else ran on the machine, for the record")
    args = parser.parse_args()
    out = args.out or Path("runs") / f"paper-{args.object_set}-{args.times}x"
    cli = run_args(args.policies, args.times, args.object_set, out, args.seed, args.workers)
    start = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "harness.cli", *cli], check=False)
    wall = time.perf_counter() - start
    if proc.returncode != 0:
        sys.exit(f"graspbench run failed ({proc.returncode}); rerun this command to resume it")
    stem = RESULTS / f"paper_protocol_{args.object_set}_{args.times}x"
    report = (out / "report.md").read_text()
    command = "graspbench " + " ".join(cli)
    extra, refinement_rows = refinement_comparisons(out / STORE_FILE, args.policies)
    stem.with_suffix(".md").write_text(f"Command: `{command}`\n\n{report}" + (f"\n{extra}" if extra else ""))
    result = {
        "command": command,
        "wall_s_this_invocation": round(wall, 1),
        "machine": machine_info(),
        "versions": outcome_versions(),
        "conditions": args.conditions or "not stated",
        "summary": json.loads((out / "summary.json").read_text()),
        "refinement_comparisons": refinement_rows,
    }
    stem.with_suffix(".json").write_text(json.dumps(result, indent=1))
    print(f"wrote {stem}.md and .json ({wall:.0f} s)")


if __name__ == "__main__":
    main()
