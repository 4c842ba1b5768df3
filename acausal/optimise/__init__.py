"""The optimiser: generic search over integer design codes, its evaluation store and ranking."""
