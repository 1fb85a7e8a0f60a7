import os
import sys

# Allow running pytest directly from a checkout: `PYTHONPATH=build/python pytest testsuite/python`
sys.path.insert(0, os.path.dirname(__file__))
