"""The battle engine.

The state and orders of every unit and the tick (``sim``), the scripted enemy (``enemy_ai``) and
the compiled kernels (``compiled``).
"""
