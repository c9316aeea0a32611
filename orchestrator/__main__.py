import sys

from orchestrator.launch import main

sys.exit(main())
