"""``python -m server [serve] [--host] [--port] [--db URL] [--load FILE...]``."""

import sys

from server.cli import main

sys.exit(main(sys.argv[1:]))
