"""What a battle is made of.

The unit table (``units``), the SMAC maps and custom maps (``maps``) and the walled maps' terrain
grids (``layouts``).
"""
