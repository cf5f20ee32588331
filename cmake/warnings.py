#!/usr/bin/python3
"""Lists the compiler warnings of the whole project without building it.

usage: /usr/bin/python3 cmake/warnings.py BUILD_DIR [-jN] [FLAG...]
e.g.   /usr/bin/python3 cmake/warnings.py build -j2 -Wshadow

Runs every compile command of BUILD_DIR/compile_commands.json with -fsyntax-only (no code
generation, no object written, ccache bypassed) plus FLAG..., and prints each warning in this
repository's files once (a header's warning is reported once, not per includer), sorted.
Exit status: 1 when there is a warning or a compile error, else 0.
"""
import json
import os
import re
import shlex
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor


def syntax_only(entry, extra):
    args = shlex.split(entry["command"])
    if os.path.basename(args[0]) == "ccache":
        args = args[1:]
    out, skip = [], False
    for a in args:
        if skip:
            skip = False
        elif a in ("-o", "-MF", "-MT", "-MQ"):
            skip = True
        elif a in ("-c", "-MD", "-MMD"):
            pass
        else:
            out.append(a)
    r = subprocess.run(out + ["-fsyntax-only"] + extra, cwd=entry["directory"],
                       stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    return r.returncode, r.stderr


def main():
    if len(sys.argv) < 2:
        sys.exit(__doc__)
    build = sys.argv[1]
    jobs, extra = 2, []
    for a in sys.argv[2:]:
        if a.startswith("-j"):
            jobs = int(a[2:])
        else:
            extra.append(a)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    with open(os.path.join(build, "compile_commands.json")) as f:
        entries = json.load(f)
    with ThreadPoolExecutor(jobs) as pool:
        results = list(pool.map(lambda e: syntax_only(e, extra), entries))
    found, failed = set(), 0
    pattern = re.compile(r"^(\S+?):(\d+):(\d+): (warning|error): (.*)$")
    for entry, (rc, err) in zip(entries, results):
        failed += rc != 0
        for line in err.splitlines():
            m = pattern.match(line)
            if not m:
                continue
            path = os.path.realpath(os.path.join(entry["directory"], m.group(1)))
            if path.startswith(root + os.sep):
                found.add((os.path.relpath(path, root), int(m.group(2)), m.group(4), m.group(5)))
    for path, line, kind, text in sorted(found):
        print(f"{path}:{line}: {kind}: {text}")
    print(f"{len(found)} diagnostics in {len(entries)} translation units", file=sys.stderr)
    sys.exit(1 if found or failed else 0)


if __name__ == "__main__":
    main()
