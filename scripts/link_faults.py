"""Link faults, measured: what the slave does under each fault, and how fast it resyncs.

Runs the virtual operator's whole session (``sim://session``) through the master once,
then plays the master's bytes through a seeded :class:`~handyman.core.link.faults.FaultModel`
into the slave, in process, many times per fault: with different seeds, and with the
fault ending at different frames of the session's manipulations (so the resync is
measured while the operator is moving). Prints one Markdown table row per fault.

    python scripts/link_faults.py [--runs 10] [--mode 3]
"""

from __future__ import annotations

import argparse
import statistics
import time
from dataclasses import replace

import numpy as np

from handyman.apps.experiments import trace_master
from handyman.apps.reliability import LinkRun, run_link
from handyman.core.link.codec import StateWord, ValueWord
from handyman.core.link.faults import FaultModel
from handyman.core.master.session import LinkConfig
from handyman.core.recognizers import make_recognizer
from handyman.core.slave import SlaveMachine, SlaveState, TaskTarget
from handyman.core.vocabulary import MODE_DOFS, Dof
from handyman.edges.library import load_library
from handyman.sim.operator import simulate
from handyman.sim.scenarios import resolve_scenario

BOUND = LinkConfig().resync_frames


class PreviousRule(SlaveMachine):
    """The slave's value rule before single-bit flips were analysed, for comparison: an
    active DoF's value acted at once, a held DoF's when it equalled the last value heard
    for that DoF (not necessarily in the datagram just before)."""

    def __init__(self, *args: object, **kwargs: object) -> None:
        super().__init__(*args, **kwargs)  # type: ignore[arg-type]
        self.heard: dict[Dof, int] = {}

    def tick(self, t: float) -> TaskTarget:
        was_lost = self._link_lost
        target = super().tick(t)
        if target.link_lost and not was_lost:
            self.heard.clear()
        return target

    def _on_state(self, word: StateWord) -> None:
        before = self._status.state
        super()._on_state(word)
        if not (before is SlaveState.MANIPULATION and self._status.state is before):
            self.heard.clear()

    def _on_value(self, word: ValueWord) -> None:
        s = self._status
        if not (self._synced and s.state is SlaveState.MANIPULATION and s.mode is not None):
            super()._on_value(word)
            return
        confirmed = self.heard.get(word.dof) == word.level
        self.heard[word.dof] = word.level
        if word.dof in MODE_DOFS[s.mode] and (word.dof is s.manipulation or confirmed):
            self._task = self._task.with_value(word.dof, word.value)


class MedianRule(SlaveMachine):
    """The slave's value rule before the no-overshoot invariant, for comparison: the active
    DoF went to the median of its value, the previous datagram's value of that DoF and
    this one; a held DoF's value acted on any adjacent pair."""

    def _end_run(self, after: StateWord | ValueWord | None) -> None:
        return  # held values act at once below, not when their run ends

    def _on_value(self, word: ValueWord) -> None:
        if not self._applies(word):
            self._counts["ignored"] += 1
            return
        before = self._run if self._run_length >= 2 else self._before_run
        previous = before if isinstance(before, ValueWord) and before.dof is word.dof else None
        if word.dof is not self._status.manipulation:
            if previous == word:
                self._task = self._task.with_value(word.dof, word.value)
            return
        if previous is not None:
            x = self._task[word.dof]
            self._task = self._task.with_value(word.dof, sorted((x, previous.value, word.value))[1])


# (fault, parameters, model without window and seed, test that checks it)
FAULTS: list[tuple[str, str, FaultModel, str]] = [
    *(
        (
            "random loss",
            f"{p:.0%}",
            FaultModel(loss=p),
            "test_link_faults.py::test_random_loss",
        )
        for p in (0.0, 0.1, 0.2, 0.3, 0.4, 0.5)
    ),
    (
        "burst loss, fixed",
        "90 datagrams (1 s)",
        FaultModel(),  # the outage is placed per run
        "test_link_faults.py::test_one_second_burst",
    ),
    (
        "burst loss, Gilbert–Elliott",
        "enter 2 %, mean burst 10",
        FaultModel(burst_enter=0.02, burst_exit=0.1),
        "test_link_faults.py::test_gilbert_elliott_bursts",
    ),
    (
        "duplication",
        "30 %",
        FaultModel(duplicate=0.3),
        "test_link_faults.py::test_duplication_and_reordering",
    ),
    (
        "reordering",
        "30 %, depth 1",
        FaultModel(reorder=0.3),
        "test_link_faults.py::test_duplication_and_reordering",
    ),
    (
        "reordering",
        "30 %, depth 4",
        FaultModel(reorder=0.3, reorder_depth=4),
        "test_link_faults.py::test_duplication_and_reordering",
    ),
    (
        "single-bit corruption",
        "1 %",
        FaultModel(corrupt=0.01),
        "test_link_faults.py::test_random_bit_flips",
    ),
    (
        "single-bit corruption",
        "5 %",
        FaultModel(corrupt=0.05),
        "test_link_faults.py::test_random_bit_flips",
    ),
    (
        "delay jitter",
        "0–30 ms",
        FaultModel(jitter=0.03),
        "test_link_faults.py::test_delay_jitter",
    ),
    (
        "delay jitter",
        "0–80 ms",
        FaultModel(jitter=0.08),
        "test_link_faults.py::test_delay_jitter",
    ),
    (
        "all but flips at once",
        "20 % loss, 10 % dup, 10 % reorder d3, 0–30 ms jitter",
        FaultModel(loss=0.2, duplicate=0.1, reorder=0.1, reorder_depth=3, jitter=0.03),
        "test_link_faults.py::test_everything_at_once",
    ),
    (
        "relay of the issue",
        "20 % loss, a 1 s burst mid-manipulation, 10 % dup, 10 % reorder d3, 1 % flips",
        FaultModel(loss=0.2, duplicate=0.1, reorder=0.1, reorder_depth=3, corrupt=0.01),
        "test_link_faults.py::test_the_slave_commands_only_values_the_master_sent_under_any_faults",
    ),
    (
        "all at once, with flips",
        "as above + 1 % flips",
        FaultModel(
            loss=0.2, duplicate=0.1, reorder=0.1, reorder_depth=3, corrupt=0.01, jitter=0.03
        ),
        "measured only",
    ),
]


def master_trace(mode: int) -> tuple[list[int], np.ndarray, list[Dof | None]]:
    """The master's bytes, sent task (n, 7) and active DoF over ``sim://session``."""
    lib = load_library()
    rec = simulate(resolve_scenario("session"), subject=0, seed=0, mode=mode, rate=90.0)
    tr = trace_master(rec, make_recognizer("fuzzy", lib), lib)
    active = [None if m is None else Dof(m) for m in tr.manipulation]
    return [int(b) for b in tr.bytes], tr.sent, active


def fault_ends(active: list[Dof | None], runs: int) -> list[int]:
    """``runs`` frames spread over the session's manipulation frames (BOUND before the end)."""
    frames = [i for i, a in enumerate(active) if a is not None and i < len(active) - 2 * BOUND]
    picks = np.linspace(0, len(frames) - 1, runs + 2)[1:-1]
    return [frames[round(p)] for p in picks]


def summarise(runs: list[LinkRun]) -> dict[str, object]:
    """One row's figures over runs."""
    resync = [r.resync for r in runs]
    done = [x for x in resync if x is not None]
    held = in_step = frames = 0
    for r in runs:  # from the first faulty frame until in step again (or the end)
        stop = r.frames if r.resync is None else r.fault_end + r.resync
        span = slice(r.fault_start, max(r.fault_start, stop))
        frames += span.stop - span.start
        held += int(r.holding[span].sum())
        in_step += int(r.in_step[span].sum())
    return {
        "held": held / frames if frames else 0.0,
        "in_step": in_step / frames if frames else 1.0,
        "resync_median": statistics.median(done) if done else None,
        "resync_max": max(done) if done else None,
        "not_resynced": len(resync) - len(done),
        "unintended": sum(r.unintended for r in runs),
        "over": max(r.over for r in runs),
        "invented": sum(r.invented for r in runs),
        "invented_error": max(r.invented_error for r in runs),
        "lone": sum(r.lone for r in runs),
        "outside": max(r.outside for r in runs),
        "unsent": sum(r.unsent for r in runs),
        "corrupted_state": sum(r.corrupted_state for r in runs),
        "corrupted": sum(r.faults.corrupted for r in runs),
    }


def measure(mode: int, nruns: int) -> list[tuple[str, str, str, dict[str, object]]]:
    """Every fault's row."""
    stream, sent, active = master_trace(mode)
    ends = fault_ends(active, nruns)
    rows = []
    for name, params, model, test in FAULTS:
        runs = []
        for seed, end in enumerate(ends):
            if name == "burst loss, fixed":
                m = replace(model, outages=((end - 90, 90),), seed=seed)
            elif name == "relay of the issue":  # the burst ends where the faults end
                m = replace(model, outages=((end - 90, 90),), stop=end, seed=seed)
            else:
                m = replace(model, stop=end, seed=seed)
            runs.append(run_link(stream, sent, active, m))
        rows.append((name, params, test, summarise(runs)))
    # The same flips against the previous value rule.
    old = [
        run_link(
            stream,
            sent,
            active,
            FaultModel(corrupt=p, stop=end, seed=seed),
            slave_type=PreviousRule,
        )
        for p in (0.01, 0.05)
        for seed, end in enumerate(ends)
    ]
    for i, p in enumerate((0.01, 0.05)):
        rows.append(
            (
                "single-bit corruption, previous rule",
                f"{p:.0%}",
                "test_link_faults.py::test_the_checks_catch_the_previous_rule",
                summarise(old[i * len(ends) : (i + 1) * len(ends)]),
            )
        )
    # The faults with flips against the median rule the invariant replaced.
    for name, params, model, _ in FAULTS:
        if name not in ("relay of the issue", "all at once, with flips"):
            continue
        runs = []
        for seed, end in enumerate(ends):
            m = replace(model, stop=end, seed=seed)
            if name == "relay of the issue":
                m = replace(m, outages=((end - 90, 90),))
            runs.append(run_link(stream, sent, active, m, slave_type=MedianRule))
        rows.append(
            (
                f"{name}, median rule",
                params,
                "test_link_faults.py::test_the_invariant_check_catches_the_median_rule",
                summarise(runs),
            )
        )
    # The master dies: nothing arrives from the kill on.
    kills = [run_link(stream, sent, active, FaultModel(outages=((k, len(stream)),))) for k in ends]
    to_hold = [int(np.flatnonzero(r.holding[k:])[0]) for r, k in zip(kills, ends, strict=True)]
    kill = summarise(kills) | {"to_hold": to_hold}
    rows.append(
        ("master killed", "mid-manipulation", "test_link_faults.py::test_master_killed", kill)
    )
    restarts = [run_link(stream, sent, active, FaultModel(), restart=k) for k in ends]
    rows.append(
        (
            "slave restarted",
            "fresh slave mid-manipulation",
            "test_link_faults.py::test_slave_restarted",
            summarise(restarts),
        )
    )
    return rows


def _fmt(x: object, pct: bool = False) -> str:
    if x is None:
        return "—"
    if pct and isinstance(x, float):
        return f"{x:.0%}"
    if isinstance(x, float):
        return f"{x:g}"
    return str(x)


def main() -> None:
    """Print the table."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=10, help="runs per fault (default 10)")
    ap.add_argument("--mode", type=int, choices=(2, 3, 5), default=3, help="finger mode")
    args = ap.parse_args()
    t0 = time.perf_counter()
    rows = measure(args.mode, args.runs)
    print(
        f"sim://session?mode={args.mode}, {args.runs} runs per fault (seeds 0..{args.runs - 1}, "
        "fault ending at frames spread over the manipulations); resync bound "
        f"{BOUND} frames\n"
    )
    print(
        "| fault | parameters | slave from the fault until resync: held / in step | resync frames "
        "median / max | unintended-DoF moves | max over-displacement (steps) | "
        "invented values (max error, steps) | values not sent in the manipulation "
        "(max steps outside their range) | state changes on a flipped datagram | "
        "acted on one flipped bit | test |"
    )
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for name, params, test, s in rows:
        if "to_hold" in s:
            hold = s["to_hold"]
            assert isinstance(hold, list)
            did = f"holds {min(hold)}–{max(hold)} frames after the kill (watchdog)"
            resync = "—"
        else:
            did = f"{_fmt(s['held'], True)} / {_fmt(s['in_step'], True)}"
            resync = f"{_fmt(s['resync_median'])} / {_fmt(s['resync_max'])}"
            if s["not_resynced"]:
                resync += f" ({s['not_resynced']} not in step at the end)"
        print(
            f"| {name} | {params} | {did} | {resync} | {s['unintended']} | "
            f"{_fmt(s['over'])} | {s['invented']} ({_fmt(s['invented_error'])}) | "
            f"{s['unsent']} ({_fmt(s['outside'])}) | "
            f"{s['corrupted_state']} of {s['corrupted']} flipped | {s['lone']} | `{test}` |"
        )
    print(f"\n({time.perf_counter() - t0:.1f} s)")


if __name__ == "__main__":
    main()
