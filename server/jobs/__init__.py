"""Synthesis jobs: stored in the database, run in worker processes."""
