"""Grasp: pick one of several objects out of a tray with a top-down parallel-jaw grasp (KukaDiverseObjectEnv)."""
