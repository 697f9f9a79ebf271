"""``python -m server [serve] [--host] [--port] [--db URL] [--load FILE...]``."""

import sys

from server.cli import main

if __name__ == "__main__":  # not when a spawned worker process imports it
    sys.exit(main(sys.argv[1:]))
