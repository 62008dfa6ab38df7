import sys

from telesurg.cli import main

sys.exit(main())
