#!/usr/bin/env python3
"""Every place that sends a reader to a heading of the README or of a document in doc/ (a hint
in a message, a comment, a unit file) names a heading that exists there (issue 26: a hint named
"Provisioning a fleet" in a README whose heading is "Provision a fleet").

    check_headings.py SOURCE_DIR

Looks for README, "Heading" and doc/NAME.md, "Heading" (also with ( or : before the quote, and
the quotes escaped as in a C++ string literal) in the code, scripts and units, and checks each
heading against the markdown headings of that file (or its bold list items, "- **Retries.** ...")."""
import os
import re
import sys

# The heading may wrap onto the next comment line ("// " or "# " in front).
REF = re.compile(r'(README|doc/[a-z0-9-]+\.md)[,:]? ?\(?\\?"([A-Z](?:[^"\\\n]|\n\s*(?://|#)\s*){2,80})\\?"')
WRAP = re.compile(r"\s*\n\s*(?://|#)\s*")
HEADING = re.compile(r"^#+\s+(.*?)\s*$")
# A bold list item is an anchor too: "- **Handshake slots.** At most 16 ...".
BOLD_ITEM = re.compile(r"^\s*- \*\*([^*]+?)\.?\*\*")


def headings(path):
    with open(path, encoding="utf-8") as f:
        return [m.group(1) for line in f for m in (HEADING.match(line), BOLD_ITEM.match(line)) if m]


def names(heading, known):
    """A reference names a heading by its text, which may go on with " (...)" or ": ..."."""
    return any(h == heading or h.startswith(heading + " (") or h.startswith(heading + ":")
               for h in known)


def main():
    root = sys.argv[1]
    known, bad, refs = {}, [], 0
    for top in ("core", "daemon", "scripts", "systemd", "tools", "etc", "packaging", "tests"):
        for dirpath, _, files in os.walk(os.path.join(root, top)):
            for name in files:
                path = os.path.join(dirpath, name)
                if name.endswith((".o", ".a", ".deb")) or os.path.realpath(path) == os.path.realpath(__file__):
                    continue
                try:
                    text = open(path, encoding="utf-8").read()
                except (UnicodeDecodeError, OSError):
                    continue
                for m in REF.finditer(text):
                    doc = "README.md" if m.group(1) == "README" else m.group(1)
                    if doc not in known:
                        full = os.path.join(root, doc)
                        known[doc] = headings(full) if os.path.exists(full) else None
                    refs += 1
                    line = text.count("\n", 0, m.start()) + 1
                    where = f"{os.path.relpath(path, root)}:{line}"
                    if known[doc] is None:
                        bad.append(f"{where}: {doc} does not exist")
                    elif not names(WRAP.sub(" ", m.group(2)), known[doc]):
                        bad.append(f"{where}: {doc} has no heading \"{WRAP.sub(' ', m.group(2))}\"")
    for b in bad:
        print(b)
    if bad:
        print(f"FAIL: {len(bad)} of {refs} references name a heading that does not exist")
        return 1
    print(f"PASS: {refs} references, every heading exists")
    return 0


if __name__ == "__main__":
    sys.exit(main())
