import sys

from inspector.main import main

sys.exit(main())
