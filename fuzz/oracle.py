"""What the differential checks share (fuzz/vtk_differential.py against VTK,
fuzz/exr_differential.py against OpenEXR): the reference library runs in a
worker process that answers one JSON line per request, so that a crash of
the library is counted rather than fatal; and psi's own reading of the
files, from an example that prints one JSON line per file."""

import json
import os
import select
import subprocess
import sys

TIMEOUT = "timeout"
"""What `Worker.ask` gives in place of an exit status when the worker took
longer than its limit over one file (and was killed)."""


class Worker:
    """`python3 SCRIPT --worker`, restarted after a crash, and killed (then
    restarted) when one request takes longer than `timeout` seconds (session
    18: VTK 9.7.2 spent more than three minutes on a 16 kB `.vtu` that
    psi-render refuses in 30 ms)."""

    def __init__(self, script, timeout=None):
        self.script = script
        self.timeout = timeout
        self.proc = None

    def ask(self, request):
        """The worker's answer to `request`, or (None, exit status), or
        (None, TIMEOUT)."""
        if self.proc is None or self.proc.poll() is not None:
            self.proc = subprocess.Popen(
                [sys.executable, self.script, "--worker"],
                stdin=subprocess.PIPE,
                stdout=subprocess.PIPE,
                stderr=subprocess.DEVNULL,
                text=True,
            )
        try:
            self.proc.stdin.write(json.dumps(request) + "\n")
            self.proc.stdin.flush()
            # One line a request, so nothing is left buffered between them
            # and the pipe's descriptor says when the answer has begun.
            ready, _, _ = select.select([self.proc.stdout], [], [], self.timeout)
            if not ready:
                self.proc.kill()
                self.proc.wait()
                self.proc = None
                return None, TIMEOUT
            line = self.proc.stdout.readline()
        except BrokenPipeError:
            line = ""
        if not line:
            code = self.proc.wait()
            self.proc = None
            return None, code
        return json.loads(line), None


def serve(answer):
    """The worker's loop: one JSON request per stdin line, `answer(request)`
    as one JSON line on the original stdout; whatever the library itself
    prints there goes to stderr instead."""
    protocol = os.fdopen(os.dup(1), "w")
    os.dup2(2, 1)
    for line in sys.stdin:
        protocol.write(json.dumps(answer(json.loads(line))) + "\n")
        protocol.flush()


def add_timeout(ap, library):
    """The `--timeout SECONDS` option of a differential check."""
    ap.add_argument(
        "--timeout",
        type=float,
        default=60.0,
        help=f"seconds {library} may spend on one file before it is killed (default 60)",
    )


def mutant_args(doc):
    """A mutant generator's command line, `[--salt S] OUT_DIR N SEEDS...`:
    the salt (empty by default), the output directory (made) and count, and
    the seed files."""
    args = sys.argv[1:]
    salt = ""
    if args[:1] == ["--salt"] and len(args) > 1:
        salt, args = args[1], args[2:]
    if len(args) < 3:
        sys.exit(doc)
    os.makedirs(args[0], exist_ok=True)
    return salt, args[0], int(args[1]), files(args[2:])


def files(paths):
    """The files named, directories expanded (sorted; their regular files
    only: an AFL++ queue holds a `.state` directory)."""
    out = []
    for p in paths:
        if os.path.isdir(p):
            inside = sorted(os.path.join(p, f) for f in os.listdir(p))
            out.extend(f for f in inside if os.path.isfile(f))
        else:
            out.append(p)
    return out


def ours(command, paths, batch=200):
    """Each JSON line `command FILE...` prints, in batches of files."""
    for start in range(0, len(paths), batch):
        out = subprocess.run(
            command + paths[start : start + batch], capture_output=True, text=True, check=True
        )
        # (Split at line feeds only: `splitlines` also splits at U+2028,
        # U+0085 and others, which a message quoting the file may hold.)
        for line in out.stdout.split("\n"):
            if line:
                yield json.loads(line)


def tally(counts, kind, path, what):
    """Count a file's outcome and print its line."""
    counts[kind] += 1
    print(f"{kind:9} {path}" + (f"  {what}" if what else ""), flush=True)


def summary(counts, files, refused, reader):
    """The last line: what was read, refused and found."""
    total = sum(counts.values())
    print(
        f"{files}, {refused} refused by {reader}, {total} accepted: "
        + ", ".join(f"{v} {k}" for k, v in counts.items())
    )
