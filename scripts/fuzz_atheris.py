"""Coverage-guided fuzzing of one parser with atheris (optional: ``pip install atheris``).

    python scripts/fuzz_atheris.py fis -atheris_runs=200000
    python scripts/fuzz_atheris.py recording -max_total_time=300

Targets: ``fis``, ``library``, ``scenario``, ``recording``, ``ninapro`` (needs scipy),
``frames`` (the CyberGlove byte parser). The shipped and test files seed the corpus. A
finding is any exception but the parser's documented one (or that one without the source
in its message); libFuzzer saves the input as ``crash-<hash>`` in the current directory
and stops. ``tests/test_fuzz_parsers.py`` is the hypothesis counterpart that runs with the
test suite; this script adds coverage guidance for long runs.
"""

from __future__ import annotations

import io
import sys
import tempfile
import warnings
from pathlib import Path

import numpy as np

try:
    import atheris
except ImportError:
    sys.exit("fuzz_atheris.py needs atheris: pip install atheris")

import scipy.io  # before instrumenting, so that only handyman is traced

with atheris.instrument_imports(include=["handyman"]):
    from handyman.core.fuzzy.fisfile import loads_fis
    from handyman.core.gestures import loads_library
    from handyman.edges.glove.ninapro import load_ninapro
    from handyman.edges.glove.protocol import FrameLayout, FrameParser
    from handyman.edges.glove.recording import read_recording
    from handyman.edges.library import default_library_path
    from handyman.errors import (
        FisFormatError,
        HandymanWarning,
        LibraryError,
        RecordingError,
        ScenarioError,
    )
    from handyman.sim.scenarios import loads_scenario

ROOT = Path(__file__).resolve().parent.parent
DATA = ROOT / "src" / "handyman" / "data"
TESTS = ROOT / "tests" / "data"
SCRATCH = Path(tempfile.mkdtemp(prefix="handyman-fuzz-"))


def _mat_seed() -> bytes:
    rng = np.random.default_rng(0)
    buf = io.BytesIO()
    scipy.io.savemat(
        buf, {"glove": rng.uniform(0, 255, (12, 22)), "restimulus": rng.integers(0, 3, (12, 1))}
    )
    return buf.getvalue()


def _text(data: bytes) -> str:
    return data.decode("utf-8", errors="replace")


def _file(data: bytes, suffix: str) -> Path:
    path = SCRATCH / f"input{suffix}"
    path.write_bytes(data)
    return path


# target: (parse(bytes) -> None, documented error or None, source name, seed files)
TARGETS = {
    "fis": (
        lambda d: loads_fis(_text(d), source="fuzz.fis"),
        FisFormatError,
        "fuzz.fis",
        [*TESTS.glob("fis/*.fis"), DATA / "fis" / "handyman.fis"],
    ),
    "library": (
        lambda d: loads_library(_text(d), source="fuzz.toml"),
        LibraryError,
        "fuzz.toml",
        [*TESTS.glob("gestures/*.toml"), Path(default_library_path())],
    ),
    "scenario": (
        lambda d: loads_scenario(_text(d), name="fuzz", source="fuzz.toml"),
        ScenarioError,
        "fuzz.toml",
        list(DATA.glob("scenarios/*.toml")),
    ),
    "recording": (
        lambda d: read_recording(_file(d, ".csv")),
        RecordingError,
        str(SCRATCH / "input.csv"),
        [TESTS / "recording-small.csv"],
    ),
    "ninapro": (
        lambda d: load_ninapro(_file(d, ".mat")),
        RecordingError,
        str(SCRATCH / "input.mat"),
        [],
    ),
    "frames": (
        lambda d: FrameParser(FrameLayout(status=True)).feed(d),
        None,
        "",
        [],
    ),
}


def main() -> None:
    if len(sys.argv) < 2 or sys.argv[1] not in TARGETS:
        sys.exit(f"usage: fuzz_atheris.py {{{','.join(TARGETS)}}} [libFuzzer options]")
    name = sys.argv[1]
    parse, error, source, seeds = TARGETS[name]
    corpus = SCRATCH / "corpus"
    corpus.mkdir()
    for i, seed in enumerate(seeds):
        (corpus / f"seed{i}").write_bytes(seed.read_bytes())
    if name == "ninapro":
        (corpus / "seed").write_bytes(_mat_seed())
    warnings.simplefilter("error")
    warnings.simplefilter("ignore", HandymanWarning)  # warnings are part of the contract

    def one_input(data: bytes) -> None:
        try:
            parse(data)
        except Exception as exc:
            if error is None or not isinstance(exc, error):
                raise
            if not str(exc).startswith(source):
                raise AssertionError(f"message does not name {source}: {exc}") from exc

    atheris.Setup([sys.argv[0], *sys.argv[2:], str(corpus)], one_input)
    atheris.Fuzz()


if __name__ == "__main__":
    main()
