"""docs/campaigns.md stays true: every campaign file it shows loads on this bench."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from test_manager.orchestration.composition import load_bench_campaign

ROOT = Path(__file__).resolve().parent.parent
PAGE = ROOT / "docs" / "campaigns.md"
BLOCKS = re.findall(r"```yaml\n(.*?)```", PAGE.read_text(encoding="utf-8"), re.S)


def test_the_page_shows_campaign_files():
    assert len(BLOCKS) >= 2


@pytest.mark.parametrize("text", BLOCKS, ids=lambda text: text.split("\n", 1)[0])
def test_every_campaign_file_on_the_page_loads(text):
    # As if the file were in campaigns/: its scenario paths are relative to that folder.
    config = load_bench_campaign(ROOT / "campaigns" / "from_the_docs.yaml", text=text)
    assert config.cases and config.requirements
