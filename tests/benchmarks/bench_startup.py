"""Start-up time of ``adcs julian 2018-03-13T15:21 --json`` against ``import numpy, typer``.

Target (issue 2): the command's wall time is at most 1.3x that of
``python -c "import numpy, typer"``. Each is run RUNS times, interleaved so that a burst of load
on the machine hits both alike, and the medians are compared. Run by hand:

    .venv/bin/python tests/benchmarks/bench_startup.py

Extra rows show where the time goes. typer 0.29 (the first release that depends on pydantic)
coerces every command-line parameter, the built-in --help included, through a pydantic
TypeAdapter: importing typer._adapters with pydantic and building the first adapter costs about
110 ms of CPU on every invocation, which no command module can avoid. With typer 0.28 the same
command runs at about 1.1x the baseline (measured with ``PYTHONPATH`` pointing at a 0.28 copy).

Shell completion (``--install-completion``): typer imports its completion modules with
``import typer`` itself (so the baseline pays for them too); what is left is building the two
options when typer builds the command line, a few milliseconds. The "without completion" row and
the last lines measure it in the same run (the whole process; the build alone, which is not
drowned in the noise of process start-up).

Bytecode: ``pip install .`` compiles every module to ``.pyc`` at install time, so a user's
process never compiles ``adcs_cli``. An editable install in an environment that sets
``PYTHONDONTWRITEBYTECODE`` (as this machine does) compiles some 30 modules on every start,
about 130 ms. The runs here therefore keep their bytecode in a temporary
``PYTHONPYCACHEPREFIX`` (nothing is written into the checkout), warmed once before timing.
"""

import importlib.util
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

RUNS = 15
PYTHON = sys.executable
# The children's environment: bytecode cached, as after an installation (module docstring).
ENV = {key: value for key, value in os.environ.items() if key != "PYTHONDONTWRITEBYTECODE"}
ENV["PYTHONPYCACHEPREFIX"] = tempfile.mkdtemp(prefix="adcs-bench-pycache-")

CASES = {
    "baseline: import numpy, typer": [PYTHON, "-c", "import numpy, typer"],
    "adcs julian 2018-03-13T15:21 --json": [
        PYTHON,
        "-m",
        "adcs_cli",
        "julian",
        "2018-03-13T15:21",
        "--json",
    ],
    "adcs julian --jd 2458191.139583 --json": [
        PYTHON,
        "-m",
        "adcs_cli",
        "julian",
        "--jd",
        "2458191.139583",
        "--json",
    ],
    # The same command with typer's completion options switched off (a private attribute,
    # read when typer builds the command line): the cost of --install-completion.
    "diagnostic: the same without completion": [
        PYTHON,
        "-c",
        "import sys\n"
        "sys.argv = ['adcs', 'julian', '2018-03-13T15:21', '--json']\n"
        "from adcs_cli.cli import app\n"
        "app.app._add_completion = False\n"
        "app.main()",
    ],
    "diagnostic: import numpy, typer, rich.console": [
        PYTHON,
        "-c",
        "import numpy, typer, rich.console",
    ],
    "diagnostic: import adcs_cli.cli.app": [PYTHON, "-c", "import numpy, adcs_cli.cli.app"],
}

# typer 0.29 depends on pydantic; with typer 0.28 it is usually not installed at all.
if importlib.util.find_spec("pydantic") is not None:
    CASES["diagnostic: import numpy, typer, pydantic"] = [
        PYTHON,
        "-c",
        "import numpy, typer, pydantic",
    ]


def run_times_s(command):
    """Wall and CPU (user + system) time of one run of ``command``, in seconds.

    The CPU time is printed too because it hardly changes when other jobs share the machine,
    while the wall time does.
    """
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL, env=ENV)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


BUILD_TIME = """
import time, typer.main
from adcs_cli.cli import app
app.app._add_completion = {completion}
start = time.perf_counter()
typer.main.get_command(app.app)
print(time.perf_counter() - start)
"""


def build_time_s(completion):
    """Time typer takes, in a fresh process, to build the command line (with or without the
    completion options): the part of start-up that completion can change, without the noise
    of the whole process."""
    code = BUILD_TIME.format(completion=completion)
    done = subprocess.run([PYTHON, "-c", code], check=True, capture_output=True, text=True, env=ENV)
    return float(done.stdout)


def imported_modules(command):
    """The top-level packages that ``command`` imports (from ``python -X importtime``)."""
    traced = [command[0], "-X", "importtime", *command[1:]]
    stderr = subprocess.run(traced, check=True, capture_output=True, text=True, env=ENV).stderr
    names = set()
    for line in stderr.splitlines():
        if line.startswith("import time:") and "|" in line:
            names.add(line.rsplit("|", 1)[1].strip().split(".")[0])
    return names


def main():
    wall = {name: [] for name in CASES}
    cpu = {name: [] for name in CASES}
    for command in CASES.values():  # one warm-up each: the first run fills the disk cache
        run_times_s(command)
    for _ in range(RUNS):
        for name, command in CASES.items():
            wall_s, cpu_s = run_times_s(command)
            wall[name].append(wall_s)
            cpu[name].append(cpu_s)
    wall_median = {name: statistics.median(values) for name, values in wall.items()}
    cpu_median = {name: statistics.median(values) for name, values in cpu.items()}
    base = "baseline: import numpy, typer"
    print(f"median of {RUNS} runs each (python {sys.version.split()[0]})")
    print(f"  {'':48s} {'wall':>9s} {'ratio':>6s} {'cpu':>9s} {'ratio':>6s}")
    for name in CASES:
        w, c = wall_median[name], cpu_median[name]
        w_ratio, c_ratio = w / wall_median[base], c / cpu_median[base]
        print(f"  {name:48s} {w * 1e3:6.1f} ms {w_ratio:5.2f}x {c * 1e3:6.1f} ms {c_ratio:5.2f}x")
    ratio = wall_median["adcs julian 2018-03-13T15:21 --json"] / wall_median[base]
    verdict = "meets" if ratio <= 1.3 else "MISSES"
    print(f"adcs julian --json / baseline, wall time = {ratio:.2f}x ({verdict} the 1.3x target)")
    with_completion = "adcs julian 2018-03-13T15:21 --json"
    without = "diagnostic: the same without completion"
    print(
        "shell completion, whole process: "
        f"{(wall_median[with_completion] - wall_median[without]) * 1e3:+.1f} ms wall, "
        f"{(cpu_median[with_completion] - cpu_median[without]) * 1e3:+.1f} ms cpu"
    )
    builds = {True: [], False: []}
    for _ in range(RUNS):
        for completion in builds:
            builds[completion].append(build_time_s(completion))
    on, off = (statistics.median(builds[c]) * 1e3 for c in (True, False))
    print(
        f"building the command line: {on:.2f} ms with completion, {off:.2f} ms without "
        f"({on - off:+.2f} ms)"
    )
    modules = imported_modules(CASES["adcs julian 2018-03-13T15:21 --json"])
    for heavy in ("rich", "pydantic", "sgp4", "viser", "astropy", "scipy"):
        print(f"  imports {heavy}: {'yes' if heavy in modules else 'no'}")


if __name__ == "__main__":
    main()
