import sys

from dmpl_core.cli import main

sys.exit(main())
