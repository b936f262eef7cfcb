"""Compare two run folders of one campaign: ``python3 scripts/compare_runs.py RUN_A RUN_B``.

Per case and requirement: the verdict change from A (before, e.g. last
night) to B (after), the simulations, min LCB and min observed robustness
of each. Every counterexample of B is re-scored, with B's requirement
definition, on A's recorded run at the same grid point, which tells a
changed CA behaviour from a changed requirement. Markdown goes to stdout
(or ``--markdown FILE``), JSON to ``--json FILE``.

Exit status: 0 when no verdict regressed (VERIFIED > INCONCLUSIVE >
FALSIFIED), 1 when one did, 2 when a folder cannot be compared (one line
on stderr naming it). To start a new campaign from an earlier one's
observations instead, see ``run_campaign.py --warm-start``.
"""
from __future__ import annotations

import argparse
import json
import sys

from ..analysis.compare import CompareError, compare_runs, regressions, render_markdown
from ..runs.journal import JournalError
from ..runs.run_folder import WarmStartError
from ..search.case import CampaignError
from .checkout import Checkout
from .outputs import OutputError, output_file
from .parser import ArgumentParser, input_path

EXIT_NO_REGRESSION, EXIT_REGRESSION, EXIT_BAD_INPUT = 0, 1, 2


def parse_args(argv: list[str]) -> argparse.Namespace:
    parser = ArgumentParser(prog="compare_runs.py", description=__doc__.split("\n\n")[1],
                            formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("run_a", type=input_path, metavar="RUN_A", help="the earlier run folder")
    parser.add_argument("run_b", type=input_path, metavar="RUN_B", help="the later run folder")
    parser.add_argument("--json", metavar="FILE", help="also write the comparison as JSON")
    parser.add_argument("--markdown", metavar="FILE",
                        help="write the Markdown to FILE instead of stdout")
    return parser.parse_args(argv)


def main(argv: list[str], checkout: Checkout) -> int:
    """``compare_runs.py ARGV``: the exit status (module docstring); ``checkout`` is
    not needed."""
    args = parse_args(argv)
    try:
        outputs = {"json": output_file("--json", args.json),
                   "markdown": output_file("--markdown", args.markdown)}
        comparison = compare_runs(args.run_a, args.run_b)
    except (CompareError, CampaignError, JournalError, WarmStartError, OSError,
            OutputError) as error:
        print(f"compare_runs: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    text = render_markdown(comparison)
    documents = {"json": json.dumps(comparison, indent=2, allow_nan=False) + "\n",
                 "markdown": text}
    try:
        for kind, path in outputs.items():
            if path is not None:
                path.parent.mkdir(parents=True, exist_ok=True)
                path.write_text(documents[kind], encoding="utf-8")
        if outputs["markdown"] is None:
            print(text, end="")
    except OSError as error:
        print(f"compare_runs: cannot write {error.filename}: {error.strerror}", file=sys.stderr)
        return EXIT_BAD_INPUT
    return EXIT_REGRESSION if regressions(comparison) else EXIT_NO_REGRESSION
