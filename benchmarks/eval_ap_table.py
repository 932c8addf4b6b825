"""The GraspNet AP table of policies on the evaluation splits, as `graspbench eval-ap` computes it.

For each split (made first by `python -m benchmarks.datagen_splits` or `graspbench datagen`),
evaluates the policies on every stored scene and writes the per-scene rows to
benchmarks/results/eval_ap_<split>.jsonl and the table (both protocols, AP, AP0.8, AP0.4, and the
mean planning time) to benchmarks/results/eval_ap.md, with the machine and the commands.

Run:  python -m benchmarks.eval_ap_table [--policies antipodal random] [--splits seen similar novel] [--add]

`--add` evaluates only the given policies and keeps the stored rows of the others (the splits are
regenerated bit for bit from their seed, so rows of different invocations compare).
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

from benchmarks.machine import machine_info
from harness.ap.evaluate import EvalRow, evaluate_split, summarise
from harness.ap.metrics import PROTOCOLS
from harness.datagen.split import default_split_dir
from policies.csjo.weights import NETS, shipped_path
from policies.learned.card import with_results
from policies.learned.policy import SHIPPED, weights_path
from policies.registry import get_policy

RESULTS = Path(__file__).parent / "results"
EVAL_SPLITS = ("seen", "similar", "novel")


def table(by_split: dict[str, list[EvalRow]], policies: list[str], machine: dict) -> str:
    """The markdown report."""
    names = " ".join(policies)
    lines = [
        "# GraspNet AP on the evaluation splits",
        "",
        f"Commands: `python -m benchmarks.datagen_splits --splits {' '.join(by_split)}`, then "
        f"`python -m benchmarks.eval_ap_table --policies {names} --splits {' '.join(by_split)}` "
        f"(per split the same as `graspbench eval-ap --policies {names} --split SPLIT`).",
        "",
        f"Machine: {machine['cpu']}, {machine['cores']} cores.",
        "",
        "AP in percent, mean over the split's scenes. Standard: top 10 per object, then the top 50 of "
        "the scene; object-balanced (the authors' evaluate.py): top 5 per object. Grasps judged on the "
        "true meshes (docs/labels.md, GraspNet AP).",
        "",
        "| split | scenes | policy | standard AP | AP0.8 | AP0.4 | balanced AP | AP0.8 | AP0.4 | plan s |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    for split, rows in by_split.items():
        summary = summarise(rows)
        for policy, by in summary.items():
            st, ba = by[PROTOCOLS[0]], by[PROTOCOLS[1]]
            mine = [r.plan_s for r in rows if r.policy == policy and r.protocol == PROTOCOLS[0]]
            plan = statistics.mean(mine)
            lines.append(
                f"| {split} | {int(st['scenes'])} | {policy} | {st['AP']:.2f} | {st['AP0.8']:.2f} | "
                f"{st['AP0.4']:.2f} | {ba['AP']:.2f} | {ba['AP0.8']:.2f} | {ba['AP0.4']:.2f} | {plan:.2f} |"
            )
    return "\n".join(lines) + "\n"


def stored_rows(path: Path) -> list[EvalRow]:
    """The rows a previous run wrote to `path` (none if it does not exist)."""
    if not path.is_file():
        return []
    return [EvalRow(**json.loads(line)) for line in path.read_text().splitlines() if line.strip()]


def main() -> None:
    formatter = argparse.RawDescriptionHelpFormatter
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=formatter)
    parser.add_argument("--policies", nargs="*", default=["antipodal", "random"])
    parser.add_argument("--splits", nargs="*", default=list(EVAL_SPLITS), choices=EVAL_SPLITS)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument(
        "--add",
        action="store_true",
        help="keep the other policies' rows of the stored results (same splits and seed) and add these",
    )
    args = parser.parse_args()
    policies = [get_policy(name) for name in args.policies]
    pairs = zip(args.policies, policies, strict=True)
    renamed = [f"{name} (named {policy.name!r})" for name, policy in pairs if policy.name != name]
    if renamed:  # rows are stored and kept (--add) by the policy's own name
        sys.exit(
            f"these policies name themselves differently, so their rows would mix: {', '.join(renamed)}; "
            "ask for each by the name it gives itself, or give the variant a name of its own"
        )
    by_split: dict[str, list[EvalRow]] = {}
    for split in args.splits:
        path = RESULTS / f"eval_ap_{split}.jsonl"
        kept = [r for r in stored_rows(path) if r.policy not in args.policies] if args.add else []
        rows = kept + evaluate_split(default_split_dir(split, args.seed), policies, args.seed)
        with path.open("w") as fh:
            fh.writelines(json.dumps(r.to_json()) + "\n" for r in rows)
        by_split[split] = rows
        print(json.dumps({split: summarise(rows)}), flush=True)
    report = table(by_split, policy_names(by_split), machine_info())
    (RESULTS / "eval_ap.md").write_text(report)
    print(report)
    update_cards(report, args.policies)


def policy_names(by_split: dict[str, list[EvalRow]]) -> list[str]:
    """Every policy with rows in any split, each once, in the order the rows first name them."""
    return list(dict.fromkeys(r.policy for rows in by_split.values() for r in rows))


def update_cards(report: str, policies: list[str]) -> None:
    """Put each shipped detector's AP rows (and the command) into its model card's Results, and
    the C-SJO rows (every `+csjo` policy, and the detectors they refine) into the cards of
    ContactNet and ScoreNet, which every one of those policies runs."""
    lines = report.splitlines()
    header = [i for i, line in enumerate(lines) if line.startswith("| split |")]
    if not header:
        return
    head = lines[header[0] : header[0] + 2]
    # (policy, row) of every table row: the policy is the row's third cell.
    rows = [(line.split("|")[3].strip(), line) for line in lines[header[0] + 2 :] if line.startswith("|")]
    command = next(line for line in lines if line.startswith("Commands:"))
    intro = f"GraspNet AP (%) on the evaluation splits (benchmarks/results/eval_ap.md; {command}):"
    physics = (
        "Physical trials under the paper's protocol at 5x its trials (`python -m "
        "benchmarks.paper_protocol`): benchmarks/results/paper_protocol_realworld_5x*.md, "
        "discussed in docs/detector.md and docs/csjo.md."
    )
    cards = {weights_path(name).with_suffix(".md"): [name] for name in policies if name in SHIPPED}
    if any("+csjo" in name for name in policies):  # the C-SJO cards show every C-SJO row kept
        refined = list(dict.fromkeys(name for name, _ in rows if "+csjo" in name))
        detectors = [name for name in SHIPPED if any(r.startswith(f"{name}+csjo") for r in refined)]
        for net in NETS:
            cards[shipped_path(net).with_suffix(".md")] = [*detectors, *refined]
    for card, names in cards.items():
        if not card.is_file():
            continue
        mine = [line for name, line in rows if name in names]
        card.write_text(with_results(card.read_text(), [intro, "", *head, *mine, "", physics]))


if __name__ == "__main__":
    main()
