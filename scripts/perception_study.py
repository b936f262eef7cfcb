#!/usr/bin/env python3
"""What typical coastal perception does to the BC-MPC: Case 1, Case 2 and four
Imazu situations with the truth and with the "typical coastal" perception and current.

The command line is ``test_manager.cli.perception_study`` (``--help``); this script
sets up the environment (``autosim_env.py``) and calls it.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

from test_manager.cli.checkout import Checkout  # noqa: E402
from test_manager.cli.perception_study import main  # noqa: E402

sys.exit(main(sys.argv[1:], Checkout(autosim_env.ROOT, autosim_env.runtime_env())))
