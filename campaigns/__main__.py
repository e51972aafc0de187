"""``python -m campaigns`` is ``python -m campaigns.run``."""

import sys

from campaigns.run import main

sys.exit(main())
