"""The shipped scenario, sweep and paper-experiment files (data only), installed as ``syncsbc.scenarios``
so ``syncsbc reproduce`` finds ``paper/`` through importlib.resources from any install."""
