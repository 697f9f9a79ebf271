"""DMPL Studio's service: policies, sessions and chat over HTTP (FastAPI)."""
