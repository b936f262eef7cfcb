"""Fixtures of the reliability suite: the undisturbed reference campaign."""
from __future__ import annotations

from pathlib import Path

import pytest

from campaign_util import GATE_FAILED, run_dir_of
from rel_util import REL_CAMPAIGN, run_campaign


@pytest.fixture(scope="session")
def reference(tmp_path_factory) -> Path:
    """The run folder of tests/reliability/data/rel.yaml run undisturbed over DDS."""
    result = run_campaign("--campaign", str(REL_CAMPAIGN), "--out",
                          str(tmp_path_factory.mktemp("reference")))
    assert result.returncode == GATE_FAILED, result.stdout + result.stderr
    return run_dir_of(result.stdout)
