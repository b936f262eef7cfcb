"""Determinism under load: a campaign run with the machine's other core busy gives
the same journal as the undisturbed reference, apart from wall-clock timings.

(The reference and the isolation test's copy of the same campaign, run
beside another campaign, are the other two runs of the same campaign.)
"""
from __future__ import annotations

import pytest

from campaign_util import GATE_FAILED, journal, run_dir_of
from rel_util import REL_CAMPAIGN, run_campaign, verdicts, without_timings

pytestmark = [pytest.mark.dds, pytest.mark.slow]


def test_same_journal_with_a_busy_core(spawn, tmp_path, reference):
    busy = spawn("busy_loop", "-c", "while True: pass")
    result = run_campaign("--campaign", str(REL_CAMPAIGN), "--out", str(tmp_path))
    assert busy.poll() is None, "the busy loop ended early"
    assert result.returncode == GATE_FAILED, result.stdout + result.stderr
    run_dir = run_dir_of(result.stdout)
    records, expected = journal(run_dir), journal(reference)
    assert without_timings(records) == without_timings(expected)
    assert [r["timings"].keys() for r in records] == [r["timings"].keys() for r in expected]
    assert verdicts(run_dir) == verdicts(reference)
