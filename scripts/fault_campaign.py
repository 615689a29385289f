"""The reliability campaign of docs/reliability.md: kill runs, corrupt checkpoints, feed bad
input, and record what happened; then write the figures section of the doc from the result.

    python scripts/fault_campaign.py                 # run it, write the JSON, render the doc
    python scripts/fault_campaign.py --render-only   # re-render from the JSON
    python scripts/fault_campaign.py --parts corruptions,inputs   # redo some parts

1. **Kills**: for a tiny GA (ant) run and a tiny NEAT run, every metrics write and every
   checkpoint save of a 5-generation run is, in turn, the point where a child
   ``antjax evolve`` is killed with SIGKILL (:mod:`antjax.evolve.faults`); the folder is then
   resumed and compared with the run that was never interrupted (metrics, checkpoint steps,
   newest state bit for bit: :func:`antjax.evolve.crashtest.fingerprint`).
2. **Corruptions**: the newest checkpoint of a finished run is damaged in several ways; the
   run must fall back to the previous step when the damage reaches the checkpoint's data, and
   restore the newest one when it reaches only orbax's bookkeeping, with no traceback.
3. **Inputs**: for every config field, boundary values that its checks must refuse (below /
   above its range, NaN, ±inf, another type, another choice), plus the command-line cases of
   issue 12; each must end with one ``antjax: error:`` line naming the field, exit status 2,
   and no file created.

Results: ``docs/benchmarks/reliability.json``; the doc's text between ``reliability:begin``
and ``reliability:end`` is generated from it.
"""

from __future__ import annotations

import argparse
import contextlib
import dataclasses
import io
import json
import math
import platform
import shutil
import signal
import sys
import tempfile
import time
import typing
import warnings
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RESULT = ROOT / "docs" / "benchmarks" / "reliability.json"
DOC = ROOT / "docs" / "reliability.md"
BEGIN, END = "<!-- reliability:begin -->", "<!-- reliability:end -->"
TINY = ["ga.population=8", "evaluation.scenarios=3", "world.timesteps=40",
        "ga.checkpoint_every=2", "evaluation.held_out=4", "world.n_resources=20"]
GENERATIONS = 5  # checkpoints at 0, 2, 4, 5: four saves; six metrics lines
KINDS = {"ant": [], "neat": ["controller=neat"]}


# ------------------------------------------------------------------------------ kills

def straight_runs(work: Path) -> None:
    """The uninterrupted 5-generation runs (``WORK/KIND-straight``) and their configs."""
    from antjax.config import load_run, to_toml
    from antjax.evolve import run as runs

    for kind, extra in KINDS.items():
        config = work / f"{kind}.toml"
        config.write_text(to_toml(load_run(None, TINY + extra).to_dict()))
        runs.start(load_run(config), work / f"{kind}-straight", GENERATIONS, progress=None)


def kills(work: Path, env: dict) -> list[dict]:
    from antjax.evolve import crashtest
    from antjax.evolve import run as runs

    out = []
    for kind in KINDS:
        want = crashtest.fingerprint(work / f"{kind}-straight")
        points = [f"metrics:{n}" for n in range(1, GENERATIONS + 2)]
        points += [f"checkpoint:{n}" for n in range(1, 5)]
        for fault in points:
            folder = work / f"{kind}-{fault.replace(':', '-')}"
            status = crashtest.killed_run(work / f"{kind}.toml", folder, GENERATIONS, fault,
                                          env)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                runs.resume(folder, GENERATIONS, progress=None)
            same = crashtest.fingerprint(folder) == want
            out.append({"controller": kind, "fault": fault,
                        "killed": status == -signal.SIGKILL, "resumed_equal": same})
            print(f"kill {kind} {fault}: status {status}, resumed equal: {same}", flush=True)
    return out


# ------------------------------------------------------------------------ corruptions

def _files(step: Path, item: str) -> list[Path]:
    return sorted(p for p in (step / item).rglob("*") if p.is_file())


# name: (damage to the newest step, whether it damages the checkpoint's data: then the run
# must fall back a step; else, orbax's own bookkeeping only, the newest step still restores)
CORRUPTIONS = {
    "state data overwritten": (lambda s: [p.write_bytes(b"\xff" * p.stat().st_size)
                                          for p in _files(s, "state") if p.parent.name == "d"],
                               True),
    "state files truncated": (lambda s: [p.write_bytes(p.read_bytes()[:5])
                                         for p in _files(s, "state")], True),
    "manifest garbage": (lambda s: [p.write_bytes(b"x") for p in _files(s, "state")
                                    if p.name == "manifest.ocdbt"], True),
    "meta deleted": (lambda s: (s / "meta" / "metadata").unlink(), True),
    "meta torn": (lambda s: (s / "meta" / "metadata").write_text('{"meta": {'), True),
    "orbax step metadata garbage": (
        lambda s: (s / "_CHECKPOINT_METADATA").write_text("garbage"), False),
    "document torn": (lambda s: (s / "document" / "metadata").write_text('{"format": 1, "po'),
                      True),
    "document digit changed": (lambda s: _change_digit(s / "document" / "metadata"), True),
}
NEAT_ONLY, BOTH = ("document",), ("meta", "orbax")


def _change_digit(path: Path) -> None:
    """One digit of the best fitness changed: still valid JSON, a wrong checksum."""
    text = path.read_text()
    i = text.index('"best_fitness":') + len('"best_fitness":')
    i += len(text[i:]) - len(text[i:].lstrip())
    path.write_text(text[:i] + ("1" if text[i] != "1" else "2") + text[i + 1:])


def corruptions(work: Path) -> list[dict]:
    from antjax.evolve import folder as run_folder
    from antjax.evolve import run as runs

    out = []
    for kind in KINDS:
        for name, (damage, data) in CORRUPTIONS.items():
            neat_only, both = name.startswith(NEAT_ONLY), name.startswith(BOTH)
            if not both and neat_only != (kind == "neat"):
                continue
            folder = work / f"corrupt-{kind}-{len(out)}"
            shutil.copytree(work / f"{kind}-straight", folder)
            steps = runs.open_run(folder).store.steps()
            damage(folder / run_folder.CHECKPOINTS / str(steps[-1]))
            err = io.StringIO()
            with contextlib.redirect_stderr(err), warnings.catch_warnings():
                warnings.simplefilter("ignore")
                got = int(runs.open_run(folder).load_latest().generation)
            want = steps[-2] if data else steps[-1]
            ok = got == want and "Traceback" not in err.getvalue()
            out.append({"controller": kind, "corruption": name, "data_damaged": data,
                        "restored": got, "expected": want, "ok": ok})
            print(f"corrupt {kind} {name}: restored {got}, expected {want}", flush=True)
    return out


# ----------------------------------------------------------------------------- inputs

def _bad_scalars(kind, meta) -> list:
    lo, hi, choices = meta.get("lo"), meta.get("hi"), meta.get("choices")
    bad = {int: [True, 1.5, "x"], float: [True, "x", math.nan, math.inf, -math.inf],
           bool: [1, "yes", 0.5], str: [5, True]}[kind]
    if choices is not None:
        bad.append("nonsense" if kind is str else 999)
    if lo is not None:
        bad.append(int(lo) - 1 if kind is int else lo - 1e-3)
    if hi is not None:
        bad.append(int(hi) + 1 if kind is int else hi + 1e-3)
    return bad


def bad_values(annotation, meta) -> list:
    """Boundary values that a field's own checks must refuse."""
    args = [a for a in typing.get_args(annotation) if a is not type(None)]
    if type(None) in typing.get_args(annotation):
        annotation = args[0]
        args = list(typing.get_args(annotation))
    if typing.get_origin(annotation) is tuple:
        inner, n = args[0], (None if args[-1] is Ellipsis else len(args))
        good = inner(meta.get("lo") if meta.get("lo") is not None else 1)
        lists = [[b] + [good] * ((n or 1) - 1) for b in _bad_scalars(inner, meta)]
        return ["x"] + lists + ([] if n is None else [[good] * (n + 1)])
    return _bad_scalars(annotation, meta)


def _toml(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, float) and not math.isfinite(v):
        return "nan" if math.isnan(v) else ("inf" if v > 0 else "-inf")
    if isinstance(v, list):
        return "[" + ", ".join(_toml(x) for x in v) + "]"
    return repr(v)


def _cli(argv: list[str], needle: str, cwd: Path) -> dict:
    """Run ``antjax ARGV`` in this process: clean when it exits 2 with one ``antjax: error:``
    line holding ``needle`` as its whole stderr, and ``cwd`` unchanged."""
    from antjax import cli

    before = sorted(p.name for p in cwd.iterdir())
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        try:
            status = cli.main(argv)
        except SystemExit as e:  # argparse
            status = e.code
    text = err.getvalue().strip()
    clean = (status == 2 and text.startswith("antjax: error:") and "\n" not in text
             and needle in text and sorted(p.name for p in cwd.iterdir()) == before)
    return {"argv": argv[:1] + [a for a in argv[1:] if "/" not in a], "needle": needle,
            "status": status, "clean": clean}


def inputs(work: Path) -> list[dict]:
    from antjax.config import SECTIONS, load_run, to_toml

    cwd = work / "inputs"
    cwd.mkdir()
    config = work / "inputs.toml"
    config.write_text(to_toml(load_run(None, TINY).to_dict()))
    out = []
    cases = [(f"{s}.{f.name}", v) for s, cls in SECTIONS.items()
             for f in dataclasses.fields(cls)
             for v in bad_values(typing.get_type_hints(cls)[f.name], f.metadata)]
    cases += [("run.controller", "nonsense"), ("run.algorithm", "nonsense"),
              ("run.seed", -1), ("run.seed", 2**64), ("run.seed", "x"),
              ("ga.population", 10**12), ("evaluation.scenarios", 10**12)]
    for name, value in cases:
        out.append(_cli(["evolve", str(config), "--out", str(cwd / "out"), "--no-render",
                         "--set", f"{name}={_toml(value)}"], name, cwd))
    files = {"world = 5": "world = 5\n", "binary": b"\x89PNG\x00\xff"}
    for label, content in files.items():
        path = work / f"{label.replace(' ', '')}.toml"
        (path.write_bytes if isinstance(content, bytes) else path.write_text)(content)
        out.append(_cli(["evolve", str(path), "--out", str(cwd / "out")],
                        "world" if "world" in label else str(path), cwd))
    out.append(_cli(["evolve", str(work), "--out", str(cwd / "out")], "is a folder", cwd))
    done = work / "ant-straight"
    for args, needle in ((["--scenarios", "-5"], "scenarios"), (["--scenarios", "0"],
                         "scenarios"), (["--scenarios", str(10**15)], "memory")):
        out.append(_cli(["evaluate", str(done), *args], needle, cwd))
    out.append(_cli(["render", str(done), "--scenario", "-1", "--out", str(cwd / "x.gif")],
                    "scenario", cwd))
    out.append(_cli(["evolve", "--resume", str(done), "--generations", "1"], "below", cwd))
    print(f"inputs: {sum(r['clean'] for r in out)} of {len(out)} refused cleanly", flush=True)
    return out


# ------------------------------------------------------------- hostile folders (issue 28)

def _kept(target: Path) -> bytes | dict:
    """The bytes of a file, or of every file under a folder (to check it was not written)."""
    if target.is_dir():
        return {str(p.relative_to(target)): p.read_bytes() for p in target.rglob("*")
                if p.is_file()}
    return target.read_bytes()


def links(work: Path) -> list[dict]:
    """A link inside a run folder (or as its lock) to a file or folder outside it: every
    command refuses it with one line, and the outside target is never written."""
    from antjax.evolve import folder as run_folder

    cases = {"RUN.lock": None, run_folder.METRICS_FILE: ["evolve", "--resume"],
             run_folder.CHECKPOINTS: ["evolve", "--resume"], run_folder.PLOT_FILE: ["plot"],
             "episode.gif": ["render"]}
    out = []
    for kind in KINDS:
        for name, command in cases.items():
            folder = work / f"link-{kind}-{len(out)}"
            shutil.copytree(work / f"{kind}-straight", folder)
            outside = work / f"outside-{len(out)}"
            if (folder / name).exists():
                (folder / name).rename(outside)
            else:
                outside.write_text("someone else's file\n")
            link = run_folder.lock_path(folder) if name == "RUN.lock" else folder / name
            link.symlink_to(outside)
            before = _kept(outside)
            argv = (command or ["evolve", "--resume"]) + [str(folder)]
            if argv[0] == "evolve":
                argv += ["--generations", str(GENERATIONS + 1), "--no-render"]
            row = _cli(argv, "symbolic link", work)
            row.update(case=f"{kind}: linked {name}", kept=_kept(outside) == before)
            row["clean"] = row["clean"] and row["kept"]
            out.append(row)
            print(f"link {kind} {name}: {row['status']}, kept {row['kept']}", flush=True)
    return out


def sizes(work: Path) -> list[dict]:
    """Numbers read from a folder or a flag that would allocate without bound."""
    from antjax.config import load_run
    from antjax.evolve import folder as run_folder
    from antjax.evolve import run as runs
    from antjax.evolve.checkpoint import CheckpointStore, Document

    out = []
    neat = work / "size-neat"
    shutil.copytree(work / "neat-straight", neat)
    store = CheckpointStore(neat / run_folder.CHECKPOINTS)
    step = store.steps()[-1]
    data = json.loads(json.dumps(store.restore_latest(Document)[1]))
    data["capacity"] = [10**9, 10**9]
    store.save(step, Document(data), {"generation": step})
    store.close()
    out.append(_cli(["evolve", "--resume", str(neat), "--generations", str(GENERATIONS + 1),
                     "--no-render"], "capacity", work))
    huge = work / "size-held-out"
    run = load_run(None, TINY + ["evaluation.held_out=1000000000000"])
    huge.mkdir()
    run_folder.write_config(huge, run)
    runs.make_run(huge, run).start(0, progress=None)
    for argv in (["evaluate", str(huge)], ["render", str(huge), "--scenario", str(10**11)]):
        out.append(_cli(argv, "evaluation.held_out", work))
    out.append(_cli(["evolve", str(work / "ant.toml"), "--out", str(work / "inputs" / "x"),
                     "--set", "evaluation.held_out=1000000000000"], "evaluation.held_out",
                    work))
    out.append(_cli(["evolve", str(work / "ant.toml"), "--out", str(work / "inputs" / "x"),
                     "--set", "ga.population=250000", "--set", "evaluation.scenarios=4"],
                    "ga.population", work))  # the case: its phenotypes do not fit
    for args, needle in ((["--seed", str(2**64)], "--seed"), (["--seed", "-1"], "--seed"),
                         (["--p", "2"], "--p"), (["--p", "nan"], "--p"),
                         (["--every", "0"], "--every")):
        out.append(_cli(["episode", *args, "--out", str(work / "inputs" / "ep")], needle,
                        work))
    for row in out:
        row["case"] = " ".join(row["argv"])
    print(f"sizes: {sum(r['clean'] for r in out)} of {len(out)} refused cleanly", flush=True)
    return out


def readers(work: Path, reads: int) -> list[dict]:
    """``load_champion`` again and again while a child ``antjax evolve`` writes and prunes a
    checkpoint every generation: every read must succeed."""
    import os
    import subprocess

    from antjax.evolve import champion

    folder = work / "reader-run"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    child = subprocess.Popen([sys.executable, "-m", "antjax", "evolve", str(work / "ant.toml"),
                              "--out", str(folder), "--generations", "100000", "--no-render",
                              "--set", "ga.checkpoint_every=1", "--set", "ga.keep_checkpoints=1"],
                             env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    out = []
    try:
        while child.poll() is None and len(out) < reads:
            if not any(p.name.isdigit() for p in (folder / "checkpoints").glob("*")):
                time.sleep(0.05)
                continue
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    generation = champion.load_champion(folder).generation
                out.append({"case": f"read {len(out)}", "clean": True, "read": generation})
            except Exception as e:  # noqa: BLE001 - what the campaign counts
                out.append({"case": f"read {len(out)}", "clean": False, "error": repr(e)[:200]})
    finally:
        child.kill()
        child.wait()
    print(f"readers: {sum(r['clean'] for r in out)} of {len(out)} reads succeeded", flush=True)
    return out


def _cut_back(work: Path, kind: str, folder: Path) -> None:
    """``folder``: a copy of the straight ``kind`` run cut back to generation 3 (log and
    checkpoints), its programs compiled (in this process and the campaign's cache)."""
    from antjax.evolve import run as runs

    shutil.copytree(work / f"{kind}-straight", folder)
    run = runs.open_run(folder)  # compiles before the disk fills
    metrics = folder / "metrics.jsonl"
    metrics.write_text("".join(metrics.read_text().splitlines(keepends=True)[:4]))
    for step in run.store.steps():
        if step > 3:
            shutil.rmtree(folder / "checkpoints" / str(step))


def _failed_resume(folder: Path, case: str, env: dict, file_size: int | None = None) -> dict:
    """``antjax evolve --resume FOLDER`` in a child process (everything it prints is seen)
    while its writes fail — past ``file_size`` bytes per file when given (``RLIMIT_FSIZE``,
    inherited from this process at the spawn; Python ignores SIGXFSZ, so writes fail with
    EFBIG). Clean when it exits 2 and its stderr ends with one ``antjax: error:`` line
    naming the file that failed, with only progress lines and one-line
    ``antjax: warning:``s (a compilation-cache write failing too) before it."""
    import os
    import resource
    import subprocess

    soft, hard = resource.getrlimit(resource.RLIMIT_FSIZE)
    if file_size is not None:
        resource.setrlimit(resource.RLIMIT_FSIZE, (file_size, hard))
    try:
        child = subprocess.Popen([sys.executable, "-m", "antjax", "evolve", "--resume",
                                  str(folder), "--generations", str(GENERATIONS), "--no-render"],
                                 env={**os.environ, **env, "PYTHONPATH": str(ROOT)},
                                 stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    finally:
        resource.setrlimit(resource.RLIMIT_FSIZE, (soft, hard))
    _, stderr = child.communicate(timeout=900)
    *first, last = stderr.strip().splitlines() or [""]
    others = [line for line in first if not line.startswith("gen ")]
    clean = (child.returncode == 2 and last.startswith("antjax: error:")
             and str(folder.parent) in last  # it names the file (the folder's or its lock)
             and all(line.startswith("antjax: warning:") for line in others))
    return {"case": case, "status": child.returncode, "clean": clean,
            "warnings": [line[:200] for line in others], "error": last[:300]}


def _finish(row: dict, kind: str, folder: Path, work: Path) -> dict:
    """``row`` once ``folder`` has been resumed with room again: held when the failed command
    was clean and the folder then ends equal to the straight run."""
    from antjax.evolve import crashtest
    from antjax.evolve import run as runs

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        runs.resume(folder, GENERATIONS, progress=None)
    equal = crashtest.fingerprint(folder) == crashtest.fingerprint(work / f"{kind}-straight")
    row.update(resumed_equal=equal, clean=row["clean"] and equal)
    print(f"{row['case']}: {row['status']}, resumed equal {equal}", flush=True)
    return row


def disk_full(work: Path, env: dict) -> list[dict]:
    """A file-size limit (EFBIG) hit while the log or a checkpoint is written: one line,
    exit 2, and the folder then resumes to the uninterrupted run."""
    out = []
    for kind in KINDS:
        for where, slack in (("metrics", 0), ("checkpoint", 2048)):
            folder = work / f"full-{kind}-{where}"
            _cut_back(work, kind, folder)
            row = _failed_resume(folder, f"{kind}: limit hit during a {where} write", env,
                                 (folder / "metrics.jsonl").stat().st_size + slack)
            out.append(_finish(row, kind, folder, work))
    return out


NO_SPACE_FREE = (0, 16 << 10, 128 << 10)  # bytes left free on the file system


def no_space(work: Path, env: dict) -> list[dict] | None:
    """A file system that is really full (ENOSPC): the cut-back folder on a tmpfs of its own
    whose free space is filled down to ``NO_SPACE_FREE`` bytes; resumed (and, with none free,
    plotted and rendered: one line naming the file), then the filler removed and the folder
    resumed to the end. Needs root for ``mount`` (None otherwise)."""
    import os
    import subprocess

    if os.geteuid() != 0:
        print("no space: skipped (mounting a tmpfs needs root)", flush=True)
        return None
    out = []
    for kind in KINDS:
        for free in NO_SPACE_FREE:
            mount = work / f"tmpfs-{kind}-{free}"
            mount.mkdir()
            subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64m", "tmpfs", str(mount)],
                           check=True)
            try:
                folder = mount / "run"
                _cut_back(work, kind, folder)
                stat = os.statvfs(mount)
                with open(mount / "filler", "wb") as fh:  # leave ``free`` bytes
                    fh.truncate(0)
                    fh.write(b"\0" * max(stat.f_bavail * stat.f_frsize - free, 0))
                row = _failed_resume(folder, f"{kind}: {free // 1024} KiB free on the file "
                                     "system", env)
                if free == 0:
                    for argv in (["plot", str(folder)], ["render", str(folder), "--every", "10"]):
                        out.append(_cli(argv, str(folder), mount)
                                   | {"case": f"{kind}: {argv[0]} on a full file system"})
                (mount / "filler").unlink()
                out.append(_finish(row, kind, folder, work))
            finally:
                subprocess.run(["umount", str(mount)], check=True)
    return out


# ----------------------------------------------------------------------------- report

def render(result: dict) -> str:
    k, c, i = result["kills"], result["corruptions"], result["inputs"]
    by = {}
    for r in k:
        where = r["fault"].split(":")[0]
        by.setdefault(where, []).append(r)
    lines = [f"Generated by `scripts/fault_campaign.py` from `docs/benchmarks/reliability.json` "
             f"({result['machine']}).", "",
             "| what was tried | tried | held | lost |", "|---|---:|---:|---:|"]
    for where, rows in sorted(by.items()):
        held = sum(r["killed"] and r["resumed_equal"] for r in rows)
        during = "a metrics write" if where == "metrics" else "a checkpoint save"
        lines.append(f"| SIGKILL during {during} (GA and NEAT), then resume | {len(rows)} | "
                     f"{held} | {len(rows) - held} |")
    held = sum(r["ok"] for r in c)
    lines.append(f"| corrupted newest checkpoint (GA and NEAT), restore the right step | "
                 f"{len(c)} | {held} | {len(c) - held} |")
    held = sum(r["clean"] for r in i)
    lines.append(f"| invalid input: one line, exit 2, no file | {len(i)} | {held} | "
                 f"{len(i) - held} |")
    for part, what in HOSTILE.items():
        rows = result.get(part)
        if rows is not None:
            held = sum(r["clean"] for r in rows)
            lines.append(f"| {what} | {len(rows)} | {held} | {len(rows) - held} |")
    lines += ["", "*held*: killed runs resumed to the uninterrupted run's metrics, checkpoints "
              "and newest state bit for bit; corrupted checkpoints restored the newest step whose "
              "data is intact (the previous one when the data was damaged), without a "
              "traceback; invalid inputs were refused cleanly; links and sizes were refused "
              "with one line and the outside file was not written; reads during a run "
              "returned a champion; a write past the size limit or onto a full file system was "
              "one error line naming the file that failed (after one warning line per failed "
              "write of JAX's compilation cache when it shares the disk, or per truncated "
              "entry such a write left behind, which JAX then compiles again) and the folder "
              "then resumed to the uninterrupted run. *lost*: the rest."]
    if "reads" in result:
        lines.append(f"\nReaders: {result['reads']} reads asked for, during a child run that "
                     "checkpoints and prunes every generation.")
    return "\n".join(lines)


def write_doc(result: dict) -> None:
    text = DOC.read_text()
    head, rest = text.split(BEGIN, 1)
    _, tail = rest.split(END, 1)
    DOC.write_text(f"{head}{BEGIN}\n{render(result)}\n{END}{tail}")


PARTS = ("kills", "corruptions", "inputs", "links", "sizes", "readers", "disk_full",
         "no_space")
HOSTILE = {"links": "a symbolic link in a run folder or as its lock (GA and NEAT)",
           "sizes": "an unbounded size in a folder or a flag: one line, exit 2",
           "readers": "`load_champion` while a run checkpoints and prunes every generation",
           "disk_full": "a write past a file-size limit (GA and NEAT), then resume",
           "no_space": "a full file system (ENOSPC on a tmpfs; GA and NEAT): resume, plot, render"}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--render-only", action="store_true")
    parser.add_argument("--reads", type=int, default=200,
                        help="load_champion calls of the readers part")
    parser.add_argument("--parts", default=",".join(PARTS),
                        help="comma-separated parts to run again (the others are kept from "
                             "the JSON); default all")
    args = parser.parse_args()
    if not args.render_only:
        import jax

        parts = args.parts.split(",")
        result = json.loads(RESULT.read_text()) if RESULT.exists() else {}
        with tempfile.TemporaryDirectory(prefix="antjax-faults-") as tmp:
            work = Path(tmp)
            cache = {"JAX_COMPILATION_CACHE_DIR": str(work / "jax-cache"),
                     "JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS": "0"}
            jax.config.update("jax_compilation_cache_dir", cache["JAX_COMPILATION_CACHE_DIR"])
            jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.0)
            result["machine"] = (f"{platform.machine()}, Python {sys.version.split()[0]}, "
                                 f"JAX {jax.__version__}")
            straight_runs(work)
            if "readers" in parts:
                result["reads"] = args.reads
            steps = {"kills": lambda: kills(work, cache), "corruptions": lambda: corruptions(work),
                     "inputs": lambda: inputs(work), "links": lambda: links(work),
                     "sizes": lambda: sizes(work),
                     "readers": lambda: readers(work, args.reads),
                     "disk_full": lambda: disk_full(work, cache),
                     "no_space": lambda: no_space(work, cache)}
            for part in PARTS:
                if part in parts:
                    rows = steps[part]()
                    if rows is not None:  # a part this machine cannot run keeps its rows
                        result[part] = rows
        RESULT.parent.mkdir(parents=True, exist_ok=True)
        RESULT.write_text(json.dumps(result, indent=1) + "\n")
    write_doc(json.loads(RESULT.read_text()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
