"""Neural dead reckoning (DL1, DL2)."""
