"""Graph runner, MCAP recorder, replay, analysis, in-process closed-loop simulator and experiments.
"""
