"""Command-line entry points: ``quadgym-train`` and ``quadgym-evaluate``."""
