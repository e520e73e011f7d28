#!/usr/bin/env python3
"""Every option each `exot` command's parser accepts (the CliArgs lists in
tracker/cli/cmd_*.cpp) is explained in `exot CMD --help`: it appears after the usage synopsis,
not only in it. `exot --help` names every command main.cpp dispatches, and `exot --version`
prints the project's version.

Usage: test_help.py SOURCE_DIR EXOT_BIN VERSION
"""
import glob
import os
import re
import subprocess
import sys

src, exe, version = sys.argv[1:4]
failures = []


def check(cond, what):
    if not cond:
        failures.append(what)
        print("FAIL:", what)


def run(*args):
    p = subprocess.run([exe, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=60)
    return p.returncode, p.stdout


main_cpp = open(os.path.join(src, "tracker/cli/main.cpp")).read()
dispatched = re.findall(r'if \(cmd == "([a-z]+)"\)', main_cpp)
rc, top = run("--help")
check(rc == 0, "exot --help exits 0")
for cmd in dispatched:
    check(re.search(r"^  %s\b" % cmd, top, re.M) is not None, "exot --help lists '%s'" % cmd)
rc, out = run("--version")
check(rc == 0 and out.strip() == "exot " + version, "exot --version prints 'exot %s' (got %r)" % (version, out))

sources = sorted(glob.glob(os.path.join(src, "tracker/cli/cmd_*.cpp")))
check(sorted(os.path.basename(f)[4:-4] for f in sources) == sorted(dispatched), "one cmd_*.cpp per dispatched command")
for path in sources:
    cmd = os.path.basename(path)[4:-4]
    text = open(path).read()
    m = re.search(r"CliArgs\s+\w+\(argc,\s*argv,\s*\{([^}]*)\},\s*\{([^}]*)\}\)", text, re.S)
    check(m is not None, "%s: its CliArgs option lists were found" % path)
    if m is None:
        continue
    options = re.findall(r'"([a-z0-9-]+)"', m.group(1) + m.group(2))
    check("help" in options, "exot %s takes --help" % cmd)
    rc, out = run(cmd, "--help")
    check(rc == 0, "exot %s --help exits 0" % cmd)
    lines = out.splitlines()
    i = 0
    while i < len(lines) and (lines[i].startswith("usage:") or lines[i].startswith(" ")):
        i += 1
    check(0 < i < len(lines), "exot %s --help has a synopsis and an explanation" % cmd)
    explanation = "\n".join(lines[i:])
    for o in options:
        if o == "help":
            continue
        check(re.search(r"--%s(?![a-z0-9-])" % re.escape(o), explanation) is not None,
              "exot %s --help explains --%s" % (cmd, o))
        check(re.search(r"--%s(?![a-z0-9-])" % re.escape(o), "\n".join(lines[:i])) is not None or o in ("child", "progress-file", "weights-fingerprint"),
              "exot %s --help's synopsis shows --%s" % (cmd, o))

if failures:
    print("%d check(s) failed" % len(failures))
    sys.exit(1)
print("help: every option of %d commands explained" % len(sources))
