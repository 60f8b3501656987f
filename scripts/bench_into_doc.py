"""Puts a run of scripts/bench-side-by-side.sh into its document.

    python3 scripts/bench_into_doc.py DOC LOG

DOC's section "## The latest run of the script" becomes LOG's text (what the
script printed, the machine line with its date first), in place of the one
there, or at the end if there is none; the rest of DOC is left as it was.
"""

import re
import sys

HEAD = "## The latest run of the script"


def main() -> None:
    doc, log = sys.argv[1], sys.argv[2]
    with open(log, encoding="utf-8") as f:
        printed = f.read().rstrip()
    with open(doc, encoding="utf-8") as f:
        text = f.read()
    section = (
        f"{HEAD}\n\nWritten by `scripts/bench-side-by-side.sh` itself: everything it "
        f"printed, as it printed it (its date is the machine line's).\n\n"
        f"```text\n{printed}\n```\n"
    )
    at = text.find(HEAD)
    if at < 0:
        text = text.rstrip() + "\n\n" + section
    else:
        rest = re.search(r"^## ", text[at + len(HEAD) :], re.M)
        end = at + len(HEAD) + rest.start() if rest else len(text)
        text = text[:at] + section + ("\n" + text[end:] if rest else "")
    with open(doc, "w", encoding="utf-8") as f:
        f.write(text)


if __name__ == "__main__":
    main()
