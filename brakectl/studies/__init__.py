"""Parameter studies under scatter: scatter files, the study run, its summaries.

``scatter`` reads scatter files and draws samples; ``study`` runs the certified critical-speed
analysis of every sample on dask.distributed; ``summary`` turns the labelled result into
squeal propensity and sensitivities. See ``docs/studies.md``.
"""
