"""``python -m discor_platform.report <run or sweep dirs...> [--out results/<name>]``: the
results stage's command, kept at the package's top so that users type one short name; the
report itself is analysis/report.py."""
import sys

from discor_platform.analysis.report import main, report  # noqa: F401  (the command and its function)

if __name__ == "__main__":
    sys.exit(main())
