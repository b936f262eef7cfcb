"""Studies on ground truths: brute-force robustness of every grid point, and the
searches, certificate settings, batches, flaw hunts and resolutions measured on
them (docs/RESULTS.md). Above ``analysis`` (a study may draw with its figures;
``analysis`` never imports a study) and below ``cli``.
"""
