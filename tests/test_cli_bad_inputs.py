"""Every verb against a table of bad inputs: the CLI's one error boundary and convention.

Each case runs ``handyman ARGV`` in-process and asserts what ``docs/reliability.md``
promises: exit 1 (bad input, failed write) or 2 (an argument mistake), exactly one line on
standard error that names the thing and the problem (a verb that had started its work may
have printed progress lines before it; the error is then still the only error line, and
the last), no traceback, nothing written to standard output, and no output, partial or
temporary, left behind: the working folder holds exactly what it held before.
"""

from __future__ import annotations

import hashlib
import io
import os
import sys
import tempfile
import warnings
from dataclasses import dataclass
from pathlib import Path

import pytest

from handyman.cli import main
from handyman.core.sensors import sensor_names
from handyman.errors import HandymanWarning

EXAMPLES = Path(__file__).parents[1] / "examples"
BINARY = bytes(range(256)) * 4  # NULs, and its first non-UTF-8 byte (0x80) is on line 2
UNWRITABLE = "/sys"  # a folder where no one, root included, may create files


@dataclass(frozen=True)
class Case:
    """One bad invocation.

    Attributes:
        argv: the arguments; ``{name}`` fields are filled from the fixtures' paths.
        code: the exit code expected (1 bad input, 2 argument mistake).
        says: fragments the error line must contain (formatted like ``argv``): the thing
            named and the problem.
        started: the verb may print progress lines before the error (the failure can
            only show once the work has started, e.g. a full disk).
        stdin: bytes on standard input.
    """

    argv: str
    code: int
    says: tuple[str, ...]
    started: bool = False
    stdin: bytes | None = None


def case(argv: str, code: int, *says: str, started: bool = False, stdin: bytes | None = None):
    return pytest.param(Case(argv, code, says, started, stdin), id=argv)


GLOVE = "sim://XT?speed=0"
OUT = "--out {exists}"
CASES = [
    # ---------------------------------------------------------------- fis
    case("fis check {missing}", 1, "{missing}: no such file"),
    case("fis check {folder}", 1, "{folder}: Is a directory"),
    case("fis check {empty}", 1, "{empty}", "[System]"),
    case("fis check {binary}", 1, "{binary}:2: not UTF-8"),
    case("fis check {header_csv}", 1, "{header_csv}:1:", "not a .fis file"),
    case("fis check -", 1, "<stdin>:2: not UTF-8", stdin=BINARY),
    case("fis check {nodir}/x.fis", 1, "{nodir}: no such folder"),
    case("fis eval {missing} --inputs {inputs} --out -", 1, "{missing}: no such file"),
    case("fis eval {fis} --inputs {missing} --out -", 1, "{missing}: no such file"),
    case("fis eval {fis} --inputs {folder} --out -", 1, "{folder}: Is a directory"),
    case("fis eval {fis} --inputs {empty} --out -", 1, "{empty}: empty file"),
    case("fis eval {fis} --inputs {binary} --out -", 1, "{binary}:2: not UTF-8"),
    case("fis eval {fis} --inputs {nul_csv} --out -", 1, "{nul_csv}:2: a NUL byte"),
    case("fis eval {fis} --inputs {header_csv} --out -", 1, "{header_csv}:1:", "missing input"),
    case("fis eval {fis} --inputs {cell_csv} --out -", 1, "{cell_csv}:3: column food", "'x'"),
    case("fis eval {fis} --inputs - --out -", 1, "<stdin>:2: not UTF-8", stdin=BINARY),
    case("fis eval - --inputs - --out -", 1, "both be standard input"),
    case("fis eval {fis} --inputs {inputs} --out - --points 0", 2, "--points", "2..100000"),
    case("fis eval {fis} --inputs {inputs} --out - --points -5", 2, "--points", "got -5"),
    case("fis eval {fis} --inputs {inputs} --out - --points 100000000000", 2, "--points"),
    case("fis eval {fis} --inputs {inputs} --out - --points many", 2, "not an integer"),
    case("fis eval {fis} --inputs {inputs} " + OUT, 1, "{exists}: exists; pass --force"),
    case("fis eval {fis} --inputs {inputs} --out {folder}", 1, "{folder}: is a directory"),
    case("fis eval {fis} --inputs {inputs} --out /dev/full", 1, "/dev/full: No space left"),
    case("fis eval {fis} --inputs {inputs} --out {ro}/o.csv", 1, "/sys: cannot create files"),
    case("fis eval {fis} --inputs {inputs} --out {nodir}/o.csv", 1, "{nodir}: no such folder"),
    case("fis plot {fis} --out {exists}", 1, "{exists}: exists and is not a folder"),
    case("fis plot {fis} --out {full_folder}", 1, "{full_folder}: folder exists and is not empty"),
    case("fis plot {fis} --out {ro}/plots", 1, "/sys: cannot create files"),
    case("fis plot {missing} --out plots", 1, "{missing}: no such file"),
    case("fis convert {fis} --out {fis_copy}", 1, "{fis_copy}: exists; pass --force"),
    case("fis convert {fis} --out /dev/full", 1, "/dev/full: No space left"),
    case("fis convert {binary} --out o.fis", 1, "{binary}:2: not UTF-8"),
    case("fis convert {fis} --out {nodir}/o.fis", 1, "{nodir}: no such folder"),
    # ---------------------------------------------------------------- glove
    case("glove info nope://x", 2, "nope://x: unknown scheme 'nope'"),
    case("glove info sim://XT?mode=7", 2, "sim://XT?mode=7: parameter mode"),
    case("glove info sim://XT?colour=red", 2, "colour"),
    case("glove info sim://nope", 2, "unknown scenario 'nope'"),
    case("glove info replay://{missing}", 1, "{missing}: no such file"),
    case("glove info replay://{binary}", 1, "{binary}:2: not UTF-8"),
    case("glove info replay://{empty}", 1, "{empty}: no header"),
    case("glove info replay://{header_csv}", 1, "{header_csv}:1:"),
    case("glove info replay://{rec_cell}", 1, "{rec_cell}:3:", "column ThumbRotate"),
    case("glove info " + GLOVE + " --frames 0", 2, "--frames", "must be >= 1"),
    case("glove emulate --from nope://x", 2, "unknown scheme"),
    case("glove emulate --from " + GLOVE + " --link {exists}", 1, "{exists}: exists; pass --force"),
    case("glove emulate --from " + GLOVE + " --link {folder}", 1, "{folder}: is a directory"),
    case("glove emulate --from " + GLOVE + " --link /dev/null", 1, "/dev/null: exists and is not"),
    case("glove emulate --from " + GLOVE + " --link -", 1, "--link -: not standard output"),
    # ---------------------------------------------------------------- record
    case("record --glove nope://x --seconds 1 --out r.csv", 2, "unknown scheme"),
    case("record --glove " + GLOVE + " --seconds 0 --out r.csv", 2, "--seconds", "> 0"),
    case("record --glove " + GLOVE + " --seconds -1 --out r.csv", 2, "--seconds"),
    case("record --glove " + GLOVE + " --seconds nan --out r.csv", 2, "--seconds"),
    case("record --glove " + GLOVE + " --seconds inf --out r.csv", 2, "--seconds"),
    case("record --glove " + GLOVE + " --seconds 1 " + OUT, 1, "{exists}: exists; pass --force"),
    case("record --glove " + GLOVE + " --seconds 1 --out {folder}", 1, "is a directory"),
    case("record --glove " + GLOVE + " --seconds 1 --out {ro}/r.csv", 1, "/sys: cannot create"),
    case("record --glove " + GLOVE + " --seconds 1 --out {nodir}/r.csv", 1, "{nodir}: no such"),
    case(
        "record --glove " + GLOVE + " --seconds 1 --out /dev/full", 1, "/dev/full: No", started=True
    ),
    case("record --glove replay://{missing} --seconds 1 --out r.csv", 1, "{missing}: no such"),
    # ---------------------------------------------------------------- gestures
    case("gestures check {missing}", 1, "{missing}: no such file"),
    case("gestures check --library {missing}", 1, "{missing}: no such file"),
    case("gestures check --library {folder}", 1, "{folder}: Is a directory"),
    case("gestures check --library {binary}", 1, "{binary}:2: not UTF-8"),
    case("gestures check --library {empty}", 1, "{empty}"),
    case("gestures check --library {header_csv}", 1, "{header_csv}"),
    case("gestures check --threshold 2", 2, "--threshold"),
    case("gestures check --threshold -0.5", 2, "--threshold"),
    case("gestures list {missing} --library {binary}", 2, "two libraries"),
    case("gestures list --library {missing}", 1, "{missing}: no such file"),
    case("gestures show XX", 1, "XX"),
    case("gestures show standby --library {missing}", 1, "{missing}: no such file"),
    case("gestures export-fis " + OUT, 1, "{exists}: exists; pass --force"),
    case("gestures export-fis --out /dev/full", 1, "/dev/full: No space left"),
    case("gestures export-fis --out {ro}/g.fis", 1, "/sys: cannot create files"),
    case("gestures export-fis --out {folder}", 1, "{folder}: is a directory"),
    # ---------------------------------------------------------------- calibrate
    case("calibrate --glove nope://x --out me.toml --yes", 2, "unknown scheme", started=True),
    case("calibrate --glove " + GLOVE + " --out me.toml --seconds 0", 2, "--seconds"),
    case("calibrate --glove " + GLOVE + " --out me.toml --library {missing}", 1, "{missing}"),
    case("calibrate --glove " + GLOVE + " --out {nodir}/me.toml --yes", 1, "{nodir}: no such"),
    case("calibrate --glove " + GLOVE + " --out {ro}/me.toml --yes", 1, "/sys: cannot create"),
    case("calibrate --glove " + GLOVE + " --out {folder} --yes", 1, "{folder}: is a directory"),
    case(
        "calibrate --glove " + GLOVE + " --out me.toml --save-recording {nodir}/r.csv --yes",
        1,
        "{nodir}: no such folder",
    ),
    case("calibrate --check {missing}", 1, "{missing}: no such file"),
    case("calibrate --check {binary}", 1, "{binary}:2: not UTF-8"),
    # ---------------------------------------------------------------- recognize
    case("recognize {missing} --out f.csv", 1, "{missing}: no such file"),
    case("recognize {folder} --out f.csv", 1, "{folder}: Is a directory"),
    case("recognize {empty} --out f.csv", 1, "{empty}: no header"),
    case("recognize {binary} --out f.csv", 1, "{binary}:2: not UTF-8"),
    case("recognize {header_csv} --out f.csv", 1, "{header_csv}:1:"),
    case("recognize {rec_cell} --out f.csv", 1, "{rec_cell}:3:", "column ThumbRotate"),
    case("recognize - --out f.csv", 1, "<stdin>:2: not UTF-8", stdin=BINARY),
    case("recognize nope://x --out f.csv", 2, "unknown scheme"),
    case("recognize sim://XT?subject=99 --out f.csv", 2, "subject"),
    case("recognize {rec} --out f.csv --debounce -1", 2, "--debounce"),
    case("recognize {rec} --out f.csv --engine magic", 2, "--engine"),
    case("recognize {rec} " + OUT, 1, "{exists}: exists; pass --force"),
    case("recognize {rec} --out f.csv --explain --explain-out {exists}", 1, "{exists}: exists"),
    case("recognize {rec} --out {folder}", 1, "{folder}: is a directory"),
    case("recognize {rec} --out /dev/full", 1, "/dev/full: No space left", started=True),
    case("recognize {rec} --out {ro}/f.csv", 1, "/sys: cannot create files"),
    case("recognize {rec} --out {nodir}/f.csv", 1, "{nodir}: no such folder"),
    case("recognize {rec} --out f.csv --library {binary}", 1, "{binary}:2: not UTF-8"),
    # ---------------------------------------------------------------- coach
    case("coach --glove " + GLOVE + " --scenario nope", 2, "'nope': no such scenario"),
    case("coach --glove " + GLOVE + " --scenario {empty_csv}", 2, "scenario files are .toml"),
    case("coach --glove " + GLOVE + " --scenario {missing}.toml", 1, "{missing}.toml: no such"),
    case("coach --glove " + GLOVE + " --scenario {binary_toml}", 1, "{binary_toml}:2: not UTF-8"),
    case("coach --glove nope://x --gesture standby", 2, "unknown scheme"),
    case("coach --glove " + GLOVE + " --gesture XX", 1, "XX"),
    case("coach --glove " + GLOVE + " --gesture standby --rate 0", 2, "--rate"),
    case("coach --glove " + GLOVE + " --gesture standby --hold -1", 2, "--hold"),
    case("coach --glove " + GLOVE + " --gesture standby --speed -1", 2, "--speed"),
    case("coach --glove " + GLOVE + " --gesture standby --speed 2", 2, "disagree: give one"),
    case("coach --list --library {missing}", 1, "{missing}: no such file"),
    # ---------------------------------------------------------------- master
    case("master --glove " + GLOVE + " --slave foo://x", 2, "--slave", "expected udp://HOST:PORT"),
    case("master --glove " + GLOVE + " --slave udp://127.0.0.1:99999", 2, "--slave", "0..65535"),
    case("master --glove " + GLOVE + " --slave udp://127.0.0.1", 2, "--slave", "no port"),
    case("master --glove " + GLOVE + " --bind nowhere:x", 2, "--bind"),
    case("master --glove " + GLOVE + " --speed -1", 2, "--speed"),
    case("master --glove " + GLOVE + " --status-every -1", 2, "--status-every"),
    case("master --glove " + GLOVE + " --tail 100000000000", 2, "--tail"),
    case("master --glove nope://x", 2, "unknown scheme"),
    case("master --glove replay://{missing}", 1, "{missing}: no such file"),
    case("master --glove " + GLOVE + " --auth {missing}", 1, "{missing}: cannot read the key"),
    case("master --glove " + GLOVE + " --auth {key_open}", 1, "{key_open}", "chmod 600"),
    case("master --glove " + GLOVE + " --auth {key_short}", 1, "{key_short}", "at least 16"),
    case("master --glove " + GLOVE + " --auth -", 2, "--auth -: a key is not read from"),
    case("master --glove " + GLOVE + " --log {exists}", 1, "{exists}: exists; pass --force"),
    case("master --glove " + GLOVE + " --log {ro}/m.jsonl", 1, "/sys: cannot create files"),
    case("master --glove " + GLOVE + " --library {binary}", 1, "{binary}:2: not UTF-8"),
    case("master --glove sim://XT --view-port 8000", 2, "--view-port goes with --view browser"),
    case("master --glove sim://XT --view-port 70000", 2, "--view-port"),
    case("master --glove sim://XT --view window", 2, "--view"),
    # ---------------------------------------------------------------- slave
    case("slave --listen udp://0.0.0.0:{port}", 2, "--listen", "not a loopback address"),
    case("slave --listen udp://127.0.0.1:{port} --idle-exit 0.1", 1, "Address already in use"),
    case("slave --listen foo://x", 2, "--listen", "expected udp://HOST:PORT"),
    case("slave --peer foo://x", 2, "--peer"),
    case("slave --view browser", 2, "--view needs --robot sim"),
    case("slave --robot sim --view-fps 2", 2, "--view-fps goes with --view browser"),
    case("slave --robot sim --view browser --view-fps 90", 2, "--view-fps", "<= 30"),
    case("slave --snapshots {folder}", 2, "--snapshots needs --robot sim"),
    case("slave --poses p.npz", 2, "--poses needs --robot sim"),
    case("slave --robot sim --poses p.npz --poses-rate 0", 2, "--poses-rate"),
    case("slave --auth-state s.json", 2, "--auth-state needs --auth"),
    case("slave --view-port 70000", 2, "--view-port"),
    case("slave --watchdog 0", 2, "--watchdog"),
    case("slave --idle-exit -1", 2, "--idle-exit"),
    case("slave --priority fast", 2, "--priority", "invalid choice"),
    case("slave --status-every x", 2, "--status-every"),
    case("slave --auth {key_open} --idle-exit 0.1", 1, "{key_open}", "chmod 600"),
    case("slave --auth {key_short} --idle-exit 0.1", 1, "{key_short}", "at least 16"),
    case("slave --auth - --idle-exit 0.1", 2, "--auth -: a key is not read from standard input"),
    case("slave --auth {key_short} --auth-state -", 2, "--auth-state -"),
    case("slave --auth {key_short} --auth-state {nodir}/s", 1, "{nodir}: no such folder"),
    case("slave --log {exists} --idle-exit 0.1", 1, "{exists}: exists; pass --force"),
    case("slave --log {ro}/s.jsonl --idle-exit 0.1", 1, "/sys: cannot create files"),
    case("slave --log {nodir}/s.jsonl --idle-exit 0.1", 1, "{nodir}: no such folder"),
    # ---------------------------------------------------------------- link
    case("link keygen --out -", 1, "--out -: not standard output", "secret"),
    case("link keygen --out /dev/full", 1, "/dev/full: not a regular file"),
    case("link keygen " + OUT, 1, "{exists}: exists; pass --force"),
    case("link keygen --out {ro}/k.key", 1, "/sys: cannot create files"),
    case("link keygen --out {nodir}/k.key", 1, "{nodir}: no such folder"),
    case("link keygen --out k.key --bytes 8", 2, "--bytes"),
    case("link keygen --out k.key --bytes 1e9", 2, "--bytes"),
    case("link relay --listen udp://0.0.0.0:1", 2, "not a loopback address"),
    case("link relay --listen udp://127.0.0.1:{port} --idle-exit 0.1", 1, "Address already in"),
    case("link relay --to foo://x", 2, "--to"),
    case("link relay --loss 2", 2, "--loss", "probability"),
    case("link relay --loss -0.1", 2, "--loss"),
    case("link relay --first 10 --stop 5", 2, "--stop 5 is before --first 10"),
    case("link relay --reorder-depth 100000000", 2, "--reorder-depth"),
    case("link relay --outage 5", 2, "FIRST:COUNT"),
    # ---------------------------------------------------------------- demo
    case("demo --scenario nope", 2, "'nope': no such scenario"),
    case("demo --scenario {empty_csv}", 2, "scenario files are .toml"),
    case("demo --out {exists}", 1, "{exists}: exists and is not a folder"),
    case("demo --out {full_folder}", 1, "{full_folder}: folder exists and is not empty"),
    case("demo --out {ro}/demo", 1, "/sys: cannot create files"),
    case("demo --out {nodir}/demo", 1, "{nodir}: no such folder"),
    case("demo --out -", 1, "--out -: a folder is needed"),
    case("demo --subject 99", 2, "--subject"),
    case("demo --speed 0", 2, "--speed"),
    case("demo --seed -1", 2, "--seed"),
    case("demo --fit 99", 2, "--fit"),
    case("demo --out d --library {missing}", 1, "{missing}: no such file"),
    # ---------------------------------------------------------------- eval
    case("eval --out {exists}", 1, "{exists}: exists and is not a folder"),
    case("eval --out {full_folder}", 1, "{full_folder}: folder exists and is not empty"),
    case("eval --out {ro}/e1", 1, "/sys: cannot create files"),
    case("eval --out {nodir}/e1", 1, "{nodir}: no such folder"),
    case("eval --subjects 0,99", 2, "--subjects"),
    case("eval --subject -1", 2, "--subject"),
    case("eval --trials 0", 2, "--trials"),
    case("eval --trials 100000000", 2, "--trials"),
    case("eval --seed -1", 2, "--seed"),
    case("eval --modes 4", 2, "--modes"),
    case("eval --out e --ninapro {missing}", 1, "{missing}: no such file"),
    case("eval --out e --ninapro -", 2, "--ninapro -: a NinaPro .mat file is binary"),
    case("eval --out e --library {missing}", 1, "{missing}: no such file"),
    case("eval --out e --library {binary}", 1, "{binary}:2: not UTF-8"),
]


@pytest.fixture(scope="module")
def inputs(tmp_path_factory) -> dict[str, str]:
    """Input files shared by every case (never written to)."""
    d = tmp_path_factory.mktemp("inputs")
    names = ",".join(sensor_names(22))
    row = ",".join(["0.0"] + ["100"] * 22)
    files = {
        "fis": EXAMPLES / "tipper.fis",
        "inputs": "service,food\n2,1\n",
        "empty": "",
        "binary": BINARY,
        "header_csv": "speed,colour\n1,2\n",
        "cell_csv": "service,food\n2,1\n3,x\n",
        "nul_csv": "service,food\n2,\0\n",
        "rec": f"t,{names}\n{row}\n" + row.replace("0.0", "0.011111", 1) + "\n",
        "rec_cell": f"t,{names}\n{row}\n" + row.replace("100", "lots", 2) + "\n",
        "empty_csv": "",
        "binary_toml": BINARY,
        "key_open": "ab" * 32 + "\n",
        "key_short": "abcd\n",
    }
    suffix = {"fis": ".fis", "empty_csv": ".csv", "binary_toml": ".toml"}
    paths: dict[str, str] = {}
    for name, content in files.items():
        path = d / (name + suffix.get(name, ".csv" if "csv" in name or name == "rec" else ""))
        if isinstance(content, Path):
            path.write_bytes(content.read_bytes())
        elif isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
        paths[name] = str(path)
    os.chmod(paths["key_open"], 0o644)
    os.chmod(paths["key_short"], 0o600)
    folder = d / "a-folder"
    folder.mkdir()
    paths["folder"] = str(folder)
    paths["missing"] = str(d / "no-such-file")
    paths["nodir"] = str(d / "no-such-folder")
    return paths


def _unwritable() -> bool:
    try:
        fd, path = tempfile.mkstemp(dir=UNWRITABLE)
    except OSError:
        return True
    os.close(fd)
    os.unlink(path)
    return False


def _snapshot(root: Path) -> dict[str, str]:
    """Every file and folder under ``root`` with a digest of its content."""
    out = {}
    for path in sorted(root.rglob("*")):
        rel = str(path.relative_to(root))
        out[rel] = "dir" if path.is_dir() else hashlib.sha256(path.read_bytes()).hexdigest()
    return out


@pytest.mark.parametrize("bad", CASES)
def test_a_bad_input_is_one_line_and_leaves_nothing(
    bad: Case, inputs, udp_listener, tmp_path, monkeypatch, capsys
):
    if "{ro}" in bad.argv and not _unwritable():
        pytest.skip(f"needs a folder where no file can be created ({UNWRITABLE}, as on Linux)")
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    (work / "exists.csv").write_text("precious\n", encoding="utf-8")
    (work / "tipper-copy.fis").write_bytes(Path(inputs["fis"]).read_bytes())
    (work / "full").mkdir()
    (work / "full" / "old.txt").write_text("precious\n", encoding="utf-8")
    fields = {
        **inputs,
        "exists": "exists.csv",
        "fis_copy": "tipper-copy.fis",
        "full_folder": "full",
        "ro": UNWRITABLE,
        "port": str(udp_listener.getsockname()[1]),  # a taken port
    }
    before = _snapshot(work)
    if bad.stdin is not None:
        monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(bad.stdin)))
    argv = [part.format(**fields) for part in bad.argv.split()]
    with warnings.catch_warnings():
        warnings.simplefilter("always", HandymanWarning)
        try:
            code = main(argv)
        except SystemExit as exc:  # argparse's way out
            code = exc.code
    out, err = capsys.readouterr()
    assert "Traceback" not in err
    assert code == bad.code, err
    lines = err.splitlines()
    errors = [ln for ln in lines if ": error: " in ln]
    assert len(errors) == 1, err
    assert lines[-1] == errors[0]
    if not bad.started:
        assert len(lines) == 1, err
    line = errors[0]
    assert line.startswith("handyman"), line
    for fragment in bad.says:
        assert fragment.format(**fields) in line, line
    assert out == ""
    assert _snapshot(work) == before  # nothing new, nothing changed, no temporary file
