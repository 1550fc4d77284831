"""Try symmuscle's OpenSim importer on every .osim file under a directory.

Run from the repository root with symmuscle's environment::

    python tools/check_osim_files.py DIR [--opensim /path/to/opensim-venv/bin/python]
                                         [--json report.json]

For each file it reports whether the XML parses (symmuscle.opensim_io.xml),
how many muscles ``read_osim_muscles`` reads (by OpenSim class) and how many
import warnings it gives, or the error. With ``--opensim PYTHON`` it also
opens every file with OpenSim in a separate process (OpenSim bundles its own
CasADi and never shares a process with symmuscle) and compares: the files
OpenSim opens must all be read, with the same names of the supported muscle
classes. The exit status is 1 if a file that OpenSim opens (or, without
``--opensim``, any file) is not read, or if the muscle names differ.
"""

import argparse
import collections
import json
import os
import pathlib
import subprocess
import sys
import warnings

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1]))

from symmuscle.opensim_io import SUPPORTED_CLASSES, read_osim_muscles  # noqa: E402
from symmuscle.opensim_io.xml import parse_xml  # noqa: E402

# Run by the OpenSim interpreter: file names on stdin (one a line), one JSON
# record a line on stdout.
OPENSIM_SCRIPT = r"""
import json, sys
import opensim as osim
osim.Logger.removeFileSink()
osim.Logger.setLevelString("off")
supported = set(sys.argv[1].split(","))
for line in sys.stdin:
    path = line.rstrip("\n")
    record = {"file": path}
    try:
        model = osim.Model(path)
        model.finalizeFromProperties()
        muscles = model.getMuscles()
        record["opens"] = True
        record["muscles"] = [muscles.get(i).getName() for i in range(muscles.getSize())
                             if muscles.get(i).getConcreteClassName() in supported]
    except Exception as error:
        record["opens"] = False
        record["error"] = str(error).strip().splitlines()[-1][:300]
    print(json.dumps(record), flush=True)
"""


def osim_files(directory):
    return sorted(str(p) for p in pathlib.Path(directory).rglob("*")
                  if p.suffix.lower() == ".osim" and p.is_file())


def check_file(path):
    """What symmuscle makes of one file."""
    record = {"file": path}
    try:
        parse_xml(path)
        record["xml"] = True
    except (ValueError, OSError) as error:
        record.update(xml=False, read=False, error=str(error))
        return record
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            muscles = read_osim_muscles(path)
        except (ValueError, OSError) as error:
            record.update(read=False, error=str(error))
            return record
    record.update(read=True, muscles=[m.name for m in muscles],
                  classes=dict(collections.Counter(m.opensim_class for m in muscles)),
                  warnings=len(caught))
    return record


def opensim_records(python, paths):
    """{file: record} from OpenSim, opened in a separate process."""
    result = subprocess.run([python, "-c", OPENSIM_SCRIPT, ",".join(SUPPORTED_CLASSES)],
                            input="\n".join(paths) + "\n", capture_output=True, text=True,
                            check=False)
    records = {}
    for line in result.stdout.splitlines():
        if line.startswith("{"):
            record = json.loads(line)
            records[record["file"]] = record
    missing = [p for p in paths if p not in records]
    if missing:
        sys.exit(f"OpenSim did not report on {len(missing)} file(s), first {missing[0]}; "
                 f"stderr: {result.stderr[-500:]}")
    return records


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("directory")
    parser.add_argument("--opensim", metavar="PYTHON",
                        help="Python interpreter with the opensim package, to compare")
    parser.add_argument("--json", metavar="FILE", help="write the per-file records here")
    args = parser.parse_args()
    paths = osim_files(args.directory)
    if not paths:
        sys.exit(f"no .osim files under {args.directory}")
    records = [check_file(p) for p in paths]
    reference = opensim_records(args.opensim, paths) if args.opensim else {}
    failures = 0
    for record in records:
        name = os.path.relpath(record["file"], args.directory)
        theirs = reference.get(record["file"])
        if theirs is not None:
            record["opensim"] = theirs
        if record["read"]:
            line = (f"ok   {name}: {len(record['muscles'])} muscles {record['classes']}, "
                    f"{record['warnings']} warnings")
            if theirs is not None and theirs["opens"] and theirs["muscles"] != record["muscles"]:
                failures += 1
                line = (f"DIFF {name}: symmuscle {len(record['muscles'])} muscles, OpenSim "
                        f"{len(theirs['muscles'])} of the supported classes")
        else:
            expected = theirs is None or theirs["opens"]
            failures += expected
            line = f"{'FAIL' if expected else 'both'} {name}: {record['error']}"
        if theirs is not None and not theirs["opens"]:
            line += f"  [OpenSim does not open it: {theirs['error']}]"
        print(line)
    read = [r for r in records if r["read"]]
    print(f"\n{len(paths)} files: {sum(r['xml'] for r in records)} parse as XML, "
          f"{len(read)} read, {sum(len(r['muscles']) for r in read)} muscles, "
          f"{failures} failure(s)")
    if reference:
        opened = sum(r["opens"] for r in reference.values())
        print(f"OpenSim opens {opened} of {len(paths)}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(records, f, indent=1)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
