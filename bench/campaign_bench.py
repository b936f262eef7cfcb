"""Wall time per simulation of a campaign over DDS against the direct backend.

Runs the same small campaign (Case 1, a coarse grid, six 300 s runs, the
three built-in requirements) through ``scripts/run_campaign.py`` with
``--backend dds`` and ``--backend direct``, and prints the mean wall time
per simulation from each journal and their ratio (target: DDS <= 1.5x
direct). Both backends must give identical robustness; the script says so.

    python3 bench/campaign_bench.py
"""
from __future__ import annotations

import json
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

CAMPAIGN = """
campaign: bench
mode: shared
seed: 5
budget: 6
gp: {n_seed: 6}
requirements: [safety, mission, colreg]
cases:
  - name: case1
    scenario: case1_radial
    parameters:
      theta: {low: -160, high: 160, step: 10, length_scale: 10, unit: deg}
"""


def run(backend: str, folder: Path, campaign: Path) -> list[dict]:
    result = subprocess.run([sys.executable, str(ROOT / "scripts" / "run_campaign.py"),
                             "--campaign", str(campaign), "--out", str(folder),
                             "--backend", backend, "--fail-on", "none"],
                            capture_output=True, text=True)
    if result.returncode != 0:
        sys.exit(f"{backend} campaign failed:\n{result.stdout}\n{result.stderr}")
    run_dir = Path(re.search(r"\) in (\S+)", result.stdout).group(1))
    lines = (run_dir / "journal.jsonl").read_text().splitlines()[1:]
    return [json.loads(line) for line in lines]


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        campaign = Path(tmp) / "bench.yaml"
        campaign.write_text(CAMPAIGN)
        journals = {b: run(b, Path(tmp) / b, campaign) for b in ("direct", "dds")}
    walls = {b: sum(r["timings"]["wall"] for r in j) / len(j) for b, j in journals.items()}
    same = ([r["robustness"] for r in journals["dds"]]
            == [r["robustness"] for r in journals["direct"]])
    for backend, wall in walls.items():
        print(f"{backend:6s}: {len(journals[backend])} simulations, {wall:.2f} s wall each")
    print(f"DDS / direct = {walls['dds'] / walls['direct']:.2f} (target <= 1.5)")
    print(f"identical robustness on every point: {same}")


if __name__ == "__main__":
    main()
