"""Shared by the Python suites: a scratch folder, one printed line per failed check, and an exit
code that counts the failures (at most 100)."""
import os
import shutil
import sys
import tempfile


class Checks:
    def __init__(self, suite):
        self.suite = suite
        self.failures = []
        self.dir = tempfile.mkdtemp(prefix=f"haze_{suite}.")

    def __call__(self, ok, what):
        """Records `what` as a failure unless ok."""
        if not ok:
            self.failures.append(what)
            print("FAIL:", what)

    def path(self, name):
        return os.path.join(self.dir, name)

    def finish(self):
        """Removes the scratch folder, prints the count and exits with it."""
        shutil.rmtree(self.dir, ignore_errors=True)
        n = len(self.failures)
        print(f"{self.suite}: {n} failure(s)" if n else f"{self.suite}: all checks passed")
        sys.exit(min(n, 100))
