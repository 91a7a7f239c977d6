import sys
from pathlib import Path

TESTS = Path(__file__).resolve().parent.parent
for p in (TESTS.parent, TESTS, TESTS / "companion"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))
