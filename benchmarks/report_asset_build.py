"""Write benchmarks/results/asset_build.md from asset_build.json (a readable table of the run)."""

from __future__ import annotations

import json
from pathlib import Path

RESULTS = Path(__file__).parent / "results"


def main() -> None:
    data = json.loads((RESULTS / "asset_build.json").read_text())
    m = data["machine"]
    lines = [
        "# Asset build benchmark",
        "",
        f"Machine: {m['cpu']}, {m['cores']} cores, {m['memory_gb']} GB, {m['platform']}, "
        f"Python {m['python']}; " + ", ".join(f"{k} {v}" for k, v in m["versions"].items()) + ".",
        "",
        "Command: `python -m benchmarks.asset_build` (fresh temporary cache; cold build, then 3 cache hits).",
        "",
        f"Conditions: {data.get('conditions', 'not recorded')}",
        "",
        "| group | object | input faces | faces | CoACD s | threshold (attempts) | hulls | inflation"
        " | cold s | hit ms | hit / cold | volume error |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in data["objects"]:
        if "error" in r:
            lines.append(f"| {r['group']} | {r['name']} | error: {r['error']} |")
            continue
        lines.append(
            f"| {r['group']} | {r['name']} | {r['input_faces']} | {r['faces']} "
            f"| {r['stages_s']['coacd']:.1f} | {r['coacd_threshold']} ({r['coacd_attempts']}) | {r['hulls']} "
            f"| {r['inflation']:.2f} | {r['cold_s']:.1f} | {r['hit_s'] * 1000:.0f} "
            f"| {r['hit_over_cold']:.4f} | {r['volume_error']:+.2%} |"
        )
    lines += ["", "Summary per group:", "", "```json", json.dumps(data["summary"], indent=1), "```", ""]
    (RESULTS / "asset_build.md").write_text("\n".join(lines))


if __name__ == "__main__":
    main()
