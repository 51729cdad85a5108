import sys

from ballcatch.cli.main import main

sys.exit(main())
