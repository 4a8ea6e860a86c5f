"""What the export checkers share: the problems they find, their usage
errors, and the report at the end of a run."""

import sys

# Problems printed before the rest are only counted.
SHOWN = 50

# Every problem found, in the order found.
problems = []


def check(ok, message):
    """Records `message` as a problem unless `ok`; returns `ok`."""
    if not ok:
        problems.append(message)
    return ok


def usage(program, doc, message):
    """Exits with status 2 after `message` and the synopsis, the second
    paragraph of the checker's docstring `doc`."""
    synopsis = doc.split("\n\n")[1]
    print(f"{program}: {message}\n{synopsis}", file=sys.stderr)
    sys.exit(2)


def report(program):
    """Prints the first SHOWN problems and how many there were; True when
    there were any."""
    if not problems:
        return False
    for p in problems[:SHOWN]:
        print(f"{program}: {p}", file=sys.stderr)
    if len(problems) > SHOWN:
        print(f"{program}: ... and {len(problems) - SHOWN} more", file=sys.stderr)
    print(f"{program}: {len(problems)} problem(s)", file=sys.stderr)
    return True
