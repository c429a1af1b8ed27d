"""Where units can go: terrain (walkability, cliff levels) and the global path planning over it."""
