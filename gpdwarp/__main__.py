import sys

from gpdwarp.cli import main

sys.exit(main())
