#!/usr/bin/env python3
"""Repair the include paths that the ros-jazzy-* pip wheels bake into their CMake exports.

The wheels were built in a manylinux container whose Python lived at /opt/python/cp311-cp311, and their
exported targets (share/<pkg>/cmake/*__rosidl_generator_pyExport.cmake) still name that interpreter's
include dir and its numpy include dir. Those paths do not exist on a user's machine, so CMake's generate
step fails for any package that calls rosidl_generate_interfaces. We rewrite them, inside the venv only,
to the include dirs of the Python that runs this script (the venv's) and of its numpy.

Idempotent: a file that no longer names /opt/python/... is left alone.
Usage: python fix_ros_wheel_cmake.py <venv-prefix>
"""
import pathlib
import re
import sys
import sysconfig

import numpy

BROKEN_PREFIX = re.compile(r"/opt/python/cp3\d+-cp3\d+")


def replacements():
    """Map each broken include path (as a regex) to this interpreter's real one."""
    return [
        (re.compile(r"/opt/python/cp3\d+-cp3\d+/include/python3\.\d+"), sysconfig.get_paths()["include"]),
        (re.compile(r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/_core/include"),
         numpy.get_include()),
        (re.compile(r"/opt/python/cp3\d+-cp3\d+/lib/python3\.\d+/site-packages/numpy/core/include"),
         numpy.get_include()),
    ]


def fix_file(path: pathlib.Path, rules) -> bool:
    text = path.read_text()
    if not BROKEN_PREFIX.search(text):
        return False
    new = text
    for pattern, real in rules:
        new = pattern.sub(real, new)
    if BROKEN_PREFIX.search(new):
        raise SystemExit(f"fix_ros_wheel_cmake: {path} names an /opt/python path this script does not know: "
                         f"{BROKEN_PREFIX.search(new).group(0)}")
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(new)
    tmp.replace(path)  # atomic: an interrupted run never leaves a half-written export file
    return True


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 1:
        print(__doc__.strip().splitlines()[-1], file=sys.stderr)
        return 2
    prefix = pathlib.Path(argv[0])
    rules = replacements()
    for real in (rules[0][1], rules[1][1]):
        if not pathlib.Path(real).is_dir():
            print(f"fix_ros_wheel_cmake: include dir {real} does not exist; install the Python headers "
                  f"(Debian: apt-get install python3-dev)", file=sys.stderr)
            return 1
    fixed = [p for p in sorted(prefix.glob("share/*/cmake/*Export*.cmake")) if fix_file(p, rules)]
    print(f"fix_ros_wheel_cmake: rewrote {len(fixed)} CMake export file(s) under {prefix}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
