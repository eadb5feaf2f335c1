"""Makes the shared scene builders in tests/validation and tests/parallel importable from
runs/validation."""
import pathlib
import sys

TESTS = pathlib.Path(__file__).resolve().parents[2] / "tests"
sys.path[:0] = [str(TESTS / "validation"), str(TESTS / "parallel")]
