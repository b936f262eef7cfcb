"""The generated blocks of docs/RESULTS.md (studies/results_doc.py)."""
from __future__ import annotations

import pytest

from test_manager.studies.results_doc import ResultsDocError, update_block

BEGIN, END = "<!-- BEGIN x -->", "<!-- END x -->"


def test_the_block_is_replaced_and_the_hand_written_text_kept(tmp_path):
    path = tmp_path / "RESULTS.md"
    path.write_text(f"# R\n\nbefore\n{BEGIN}\n\nold\n{END}\nafter\n", encoding="utf-8")
    update_block(path, "new", BEGIN, END)
    assert path.read_text(encoding="utf-8") == f"# R\n\nbefore\n{BEGIN}\n\nnew\n{END}\nafter\n"


def test_without_markers_it_refuses_or_appends_a_section(tmp_path):
    path = tmp_path / "RESULTS.md"
    path.write_text("# R\n\nhand-written\n", encoding="utf-8")
    with pytest.raises(ResultsDocError, match="RESULTS.md has no generated block"):
        update_block(path, "new", BEGIN, END)
    assert path.read_text(encoding="utf-8") == "# R\n\nhand-written\n"
    update_block(path, "new", BEGIN, END, new_section="Study")
    assert path.read_text(encoding="utf-8") == (
        f"# R\n\nhand-written\n\n## Study\n\n{BEGIN}\n\nnew\n{END}\n")


def test_a_missing_file_gets_just_the_block(tmp_path):
    path = tmp_path / "RESULTS.md"
    update_block(path, "new", BEGIN, END)
    assert path.read_text(encoding="utf-8") == f"# Results\n\n{BEGIN}\n\nnew\n{END}\n"
