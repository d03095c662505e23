"""``adcs vectors``: golden test vectors for the firmware, as JSON files and C99 headers.

The cases come from :mod:`adcs_cli.core.golden`; this module only writes them: one JSON file
and one C header per step, with fixed formatting (the shortest repr that round-trips, the same
digits in both) so that every run gives the same bytes. Files are written to temporary names
in the output folder and renamed only when all of them are complete.
"""

import json
import os
import secrets
from pathlib import Path

import typer

from adcs_cli.cli.common import JSON_HELP, guarded
from adcs_cli.cli.teaching import unbroken
from adcs_cli.core.errors import AdcsInputError

FORMATS = ("json", "c", "both")
SCHEMA_NAME = "adcs-golden-vectors"
TOLERANCE_RULE = (
    "tolerances are for a float32 port that follows the onboard recipe of `adcs float32`: "
    "|ours - expected| <= tolerance, element by element (angles modulo 360 deg, quaternions "
    "up to their sign); integers, booleans and strings must be equal; null (C: NAN) marks a "
    "value that does not exist (no Sun in the umbra)"
)
_INCLUDE = '#include "adcs_vectors_julian.h";'
USAGE = (
    f"In C: {unbroken(_INCLUDE)} for each case c of adcs_julian_cases (there are "
    "ADCS_JULIAN_CASE_COUNT), run your function on c's inputs and check that "
    f"{unbroken('fabs(ours - c.<output>) <= c.tol_<output>')}. Other languages read julian.json."
)


def register(app):
    """Add ``adcs vectors`` to the main app."""
    app.command("vectors")(vectors_command)


def parse_steps(text):
    """``--steps``: comma-separated step names, or ``all``."""
    from adcs_cli.core import golden

    names = [part.strip().lower() for part in str(text).split(",")]
    if names == ["all"]:
        return list(golden.STEPS)
    for name in names:
        if name not in golden.STEPS:
            raise AdcsInputError(
                f"--steps: unknown step {name!r}; expected all or a comma-separated list of "
                f"{', '.join(golden.STEPS)}"
            )
    return names


def parse_format(text):
    """``--format``: json, c or both."""
    fmt = str(text).strip().lower()
    if fmt not in FORMATS:
        raise AdcsInputError(f"--format: {text!r} is not a format; expected json, c or both")
    return fmt


@guarded
def vectors_command(
    out: str = typer.Option(
        "vectors", "--out", metavar="DIR", help="Folder to write to (created if missing)."
    ),
    fmt: str = typer.Option(
        "both", "--format", metavar="json|c|both", help="JSON files, C99 headers, or both."
    ),
    steps: str = typer.Option(
        "all",
        "--steps",
        metavar="STEP,...",
        help="Steps to write (default all): julian, sun, parallax, sunsensor, eclipse, tle, "
        "sgp4, igrf, magnetometer, svd, a_to_q, chain.",
    ),
    json_output: bool = typer.Option(False, "--json", help=JSON_HELP),
):
    """Golden test vectors for the firmware's unit tests: one JSON file and C99 header per step.

    Each case has its inputs, the outputs of the float64 reference (the core, checked against
    ERFA, astropy, sgp4, ppigrf and scipy: each file names the test), and for each output a
    tolerance for a float32 port (from adcs float32) with its reason. Typical values, edge
    cases (leap days, the poles, near-parallel vectors, 180 deg, shadow edges, Alpha-5) and the
    thesis' examples. The same bytes on every run.

    Examples:
    adcs vectors --out vectors
    adcs vectors --steps julian,a_to_q --format c --out vectors
    """
    from adcs_cli import __version__
    from adcs_cli.core import golden

    names, fmt = parse_steps(steps), parse_format(fmt)
    vectors = golden.step_vectors(names)
    files = {}
    for step in vectors:
        if fmt in ("json", "both"):
            files[json_name(step.name)] = json_text(step, version=__version__)
        if fmt in ("c", "both"):
            files[header_name(step.name)] = header_text(step, version=__version__)
    folder = write_files(out, files)
    summary = [
        {"step": s.name, "cases": len(s.cases), "files": [f for f in files if _of(f, s.name)]}
        for s in vectors
    ]
    if json_output:
        from adcs_cli.cli.common import print_json

        print_json(
            {
                "out": str(folder),
                "format": fmt,
                "schema_version": golden.SCHEMA_VERSION,
                "package_version": __version__,
                "steps": summary,
                "cases": sum(row["cases"] for row in summary),
                "files": list(files),
            }
        )
        return
    _teach(folder, summary, version=__version__)


def _of(filename, step):
    return filename in (json_name(step), header_name(step))


def _teach(folder, summary, *, version):
    from adcs_cli.cli.common import one_line
    from adcs_cli.cli.teaching import prose, show
    from adcs_cli.core import golden

    lines = [
        prose(
            f"Golden test vectors (schema {golden.SCHEMA_VERSION}, adcs {version}) in "
            f"{one_line(folder)}"
        ),
        f"{'step':<14}{'cases':>6}  files",
    ]
    for row in summary:
        lines.append(f"{row['step']:<14}{row['cases']:>6}  {'  '.join(row['files'])}")
    total = sum(row["cases"] for row in summary)
    files = sum(len(row["files"]) for row in summary)
    lines += [f"{total} cases in {files} files.", ""]
    lines += [
        prose(
            "Each case: its inputs, the float64 outputs, and per output a float32 tolerance "
            f"with its reason; {TOLERANCE_RULE}."
        ),
        prose(USAGE),
    ]
    show(lines, markup=False)


# --- file names and writing ---------------------------------------------------------------------


def json_name(step):
    return f"{step}.json"


def header_name(step):
    return f"adcs_vectors_{step}.h"


def write_files(out, files):
    """Write ``{name: text}`` into folder ``out``: all complete, or none (temporary names first).

    Raises :class:`AdcsInputError` (nothing left behind) if the folder cannot be made or written.
    """
    folder = Path(out)
    if folder.exists() and not folder.is_dir():
        raise AdcsInputError(f"--out {out}: exists and is not a folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise AdcsInputError(f"--out {out}: cannot create the folder ({_why(exc)})") from None
    contents = {name: text.encode("ascii") for name, text in files.items()}  # fails before writing
    written = []
    try:
        for name, data in contents.items():
            # A name of our own beside the final one, created exclusively ("x"), so the usual
            # permissions apply (mkstemp would make it private).
            temporary = folder / f".{name}.{os.getpid()}.{secrets.token_hex(4)}.tmp"
            written.append((temporary, folder / name))
            with open(temporary, "xb") as stream:
                stream.write(data)
        for temporary, final in written:
            os.replace(temporary, final)
    except OSError as exc:
        for temporary, _ in written:
            temporary.unlink(missing_ok=True)
        raise AdcsInputError(f"--out {out}: cannot write the vectors ({_why(exc)})") from None
    return folder


def _why(exc):
    return exc.strerror or type(exc).__name__


# --- JSON ---------------------------------------------------------------------------------------


def json_document(step, *, version):
    """The JSON object of one step (plain Python values)."""
    from adcs_cli.core import golden

    def field_entry(f):
        entry = {
            "name": f.name,
            "role": "output" if f.output else "input",
            "type": f.kind,
            "shape": list(f.shape),
            "unit": f.unit,
            "doc": f.doc,
        }
        if f.output:
            entry["reference"] = f.reference
        if f.has_tolerance:
            entry["tolerance"] = f.tolerance
        return entry

    return {
        "schema": SCHEMA_NAME,
        "schema_version": golden.SCHEMA_VERSION,
        "step": step.name,
        "title": step.title,
        "source": step.source,
        "generated_by": step.command,
        "package_version": version,
        "tolerance_rule": TOLERANCE_RULE,
        "fields": [field_entry(f) for f in step.fields],
        "cases": [
            {
                "name": case.name,
                "comment": case.comment,
                "inputs": {f.name: case.values[f.name] for f in step.inputs},
                "outputs": {f.name: case.values[f.name] for f in step.outputs},
                "tolerances": case.tolerances,
                "tolerance_reason": case.tolerance_reason,
            }
            for case in step.cases
        ],
    }


def _dump(value, indent=0):
    """JSON with objects on separate lines and arrays of numbers on one line (fixed format)."""
    pad, inner = "  " * indent, "  " * (indent + 1)
    if isinstance(value, dict):
        if not value:
            return "{}"
        items = [f"{inner}{json.dumps(k)}: {_dump(v, indent + 1)}" for k, v in value.items()]
        return "{\n" + ",\n".join(items) + f"\n{pad}}}"
    if isinstance(value, list) and any(isinstance(v, dict) for v in value):
        items = [f"{inner}{_dump(v, indent + 1)}" for v in value]
        return "[\n" + ",\n".join(items) + f"\n{pad}]"
    return json.dumps(value, allow_nan=False, ensure_ascii=True)


def json_text(step, *, version):
    """The JSON file of one step."""
    return _dump(json_document(step, version=version)) + "\n"


# --- C99 ----------------------------------------------------------------------------------------

_C_TYPES = {"int": "long", "float": "double", "bool": "int", "str": "const char *"}


def _comment(text):
    """Text made safe inside a C block comment (ASCII, no comment terminator)."""
    return str(text).replace("*/", "* /")


def _c_string(text):
    out = []
    for ch in str(text):
        if ch in '"\\':
            out.append("\\" + ch)
        elif " " <= ch <= "~":
            out.append(ch)
        else:
            out.append(f"\\{ord(ch):03o}")
    return '"' + "".join(out) + '"'


def c_value(value, kind):
    """A C99 initialiser for a value: the same digits as the JSON (repr), NAN for null."""
    if isinstance(value, list):
        return "{" + ", ".join(c_value(v, kind) for v in value) + "}"
    if value is None:
        return "NAN"
    if kind == "str":
        return _c_string(value)
    if kind == "bool":
        return "1" if value else "0"
    if kind == "int":
        return str(int(value))
    return repr(float(value))


def _declaration(name, kind, shape):
    dims = "".join(f"[{n}]" for n in shape)
    c_type = _C_TYPES[kind]
    sep = "" if c_type.endswith("*") else " "
    return f"{c_type}{sep}{name}{dims};"


def header_text(step, *, version):
    """The C99 header of one step: a struct type and a ``static const`` array of cases."""
    from adcs_cli.core import golden

    guard = f"ADCS_VECTORS_{step.name.upper()}_H"
    struct = f"adcs_{step.name}_case"
    array = f"adcs_{step.name}_cases"
    count = f"ADCS_{step.name.upper()}_CASE_COUNT"
    lines = [
        f"/* Golden test vectors of adcs: {_comment(step.title)} ({_comment(step.source)}).",
        " *",
        f" * Generated by `{step.command}` (adcs {version}, schema {golden.SCHEMA_VERSION}):"
        " do not edit.",
        f" * {len(step.cases)} cases. The outputs are the float64 reference (the core), each "
        "checked",
        " * against an independent reference (listed below). The tol_ fields are for a float32",
        " * port that follows the onboard recipe of `adcs float32`: |ours - expected| <= tol,",
        " * element by element (angles modulo 360 deg, quaternions up to their sign).",
        " * Integers, flags (0/1) and strings must be equal; NAN marks a value that does not",
        " * exist (no Sun in the umbra).",
        " *",
        " * References:",
    ]
    for f in step.outputs:
        lines.append(f" *   {f.name}: {_comment(f.reference)}")
    lines += [" */", f"#ifndef {guard}", f"#define {guard}", "", "#include <math.h> /* NAN */", ""]
    lines += ["typedef struct {", "    const char *name;", "    /* inputs */"]
    for f in step.inputs:
        unit = f" [{f.unit}]" if f.unit else ""
        lines.append(f"    {_declaration(f.name, f.kind, f.shape)} /* {_comment(f.doc)}{unit} */")
    lines.append("    /* expected outputs (float64 reference) */")
    for f in step.outputs:
        unit = f" [{f.unit}]" if f.unit else ""
        lines.append(f"    {_declaration(f.name, f.kind, f.shape)} /* {_comment(f.doc)}{unit} */")
    lines.append("    /* tolerances for a float32 port, in the output's unit */")
    for f in step.outputs:
        if f.has_tolerance:
            lines.append(f"    double tol_{f.name}; /* {_comment(f.tolerance)} */")
    lines += ["    const char *tolerance_reason;", f"}} {struct};", ""]
    lines.append(f"static const {struct} {array}[] = {{")
    for case in step.cases:
        lines.append(f"    /* {_comment(case.name)}: {_comment(case.comment)} */")
        lines.append("    {")
        lines.append(f"        {_c_string(case.name)}, /* name */")
        for f in step.fields:
            lines.append(f"        {c_value(case.values[f.name], f.kind)}, /* {f.name} */")
        for f in step.outputs:
            if f.has_tolerance:
                lines.append(
                    f"        {c_value(case.tolerances[f.name], 'float')}, /* tol_{f.name} */"
                )
        lines.append(f"        {_c_string(case.tolerance_reason)} /* tolerance_reason */")
        lines.append("    },")
    lines += [
        "};",
        "",
        f"#define {count} (sizeof {array} / sizeof {array}[0])",
        "",
        f"#endif /* {guard} */",
        "",
    ]
    return "\n".join(lines)
