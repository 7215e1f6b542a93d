"""The study's tools: bag reports with statistics and plots, the simulation experiments, tuning,
model validation and the stationary wing-raise test.
"""
