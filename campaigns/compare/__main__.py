"""``python -m campaigns.compare REF NEW`` (:mod:`campaigns.compare.cli`)."""

import sys

from campaigns.compare.cli import main

sys.exit(main())
