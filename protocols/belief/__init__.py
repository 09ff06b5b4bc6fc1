"""Stage 1: internal belief formation rules (each maps local and heard values to a one-hot-or-zero b_i)."""
