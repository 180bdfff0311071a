import sys

from nodgaze.report import main

sys.exit(main())
