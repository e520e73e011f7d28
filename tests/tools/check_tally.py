"""What the Python test scripts share: the skip-or-fail rule for missing inputs and a tally of
named checks that decides the exit code.

    from check_tally import require_inputs, Tally
"""
import os
import sys


def require_inputs(paths, why):
    """Exit 77 (CTest's skip) when an input is missing, or 1 when EXOT_REQUIRE_FIXTURES=1 (CI)."""
    for p in paths:
        if not os.path.exists(p):
            if os.environ.get("EXOT_REQUIRE_FIXTURES") == "1":
                print("FAIL: %s missing (%s)" % (p, why))
                sys.exit(1)
            print("skipped: %s missing (%s)" % (p, why))
            sys.exit(77)


class Tally:
    """Named checks: each failure is printed as it happens, finish() prints the count and exits."""

    def __init__(self):
        self.passed = 0
        self.failures = []

    def check(self, cond, what):
        if cond:
            self.passed += 1
        else:
            self.failures.append(what)
            print("FAIL: " + what)

    def finish(self):
        print("%d checks passed, %d failed" % (self.passed, len(self.failures)))
        sys.exit(1 if self.failures else 0)
