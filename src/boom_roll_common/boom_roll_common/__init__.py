"""The contract every boom_roll package shares: sample types, the MR damper table, message and
stamp conversions, config lookup, the program lifecycle and the lock-step driver.
"""
