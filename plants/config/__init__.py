"""Frozen parameter files: the arms' joint friction (``<arm>_friction.yaml``), loaded by
``basesense.plants.friction.LoadFrictionConfig`` through ``importlib.resources``."""
