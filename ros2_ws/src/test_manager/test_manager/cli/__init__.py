"""The command lines of ``scripts/``: their options, messages and exit status.

Each module here is one script's ``main(argv, checkout)``; the script in
``scripts/`` only sets up the environment (``autosim_env.py``) and calls it,
so tests run the very code of the command line in-process. This is the top
layer: it composes studies, analysis, orchestration, runs and search, and
nothing imports it.
"""
