#!/usr/bin/env python3
"""Ground truth of a case: the robustness of every grid point, by brute force.

The command line is ``test_manager.cli.ground_truth`` (``--help``); this script sets up
the environment (``autosim_env.py``) and calls it.
"""
import os
import sys
from pathlib import Path

# One BLAS thread per worker, set before numpy loads (and passed to Ray's
# workers): the workers already use every core.
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

sys.path.insert(0, str(Path(__file__).resolve().parent))
import autosim_env  # noqa: E402

autosim_env.ensure_environment()

from test_manager.cli.checkout import Checkout  # noqa: E402
from test_manager.cli.ground_truth import main  # noqa: E402

sys.exit(main(sys.argv[1:], Checkout(autosim_env.ROOT, autosim_env.runtime_env())))
