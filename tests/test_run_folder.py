"""Run folders under crashes, races and hostile input (issue 12 items 2-6): torn metrics
logs, the writers' lock, refused commands that leave no trace, exit codes on signals, and one
clear line (exit 2, no traceback) for every bad input that used to crash or mislead."""

from __future__ import annotations

import errno
import json
import os
import shutil
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import orbax.checkpoint as ocp
import pytest
from tiny import TINY

from antjax import cli, provenance, startup
from antjax.config import load_run, to_toml
from antjax.evolve import champion, checkpoint, code_record, loop
from antjax.evolve import folder as run_folder
from antjax.evolve import run as runs
from antjax.evolve.checkpoint import CheckpointStore


def tiny_toml(tmp_path, *extra) -> Path:
    path = tmp_path / "tiny.toml"
    path.write_text(to_toml(load_run(None, TINY + list(extra)).to_dict()))
    return path


@pytest.fixture(scope="module")
def done(tmp_path_factory):
    """A finished 3-generation run (checkpoints 0, 2, 3)."""
    folder = tmp_path_factory.mktemp("runs") / "done"
    runs.start(load_run(None, TINY), folder, 3, progress=None)
    return folder


def copy(done, tmp_path) -> Path:
    folder = tmp_path / "run"
    shutil.copytree(done, folder)
    return folder


def one_error_line(capsys, *needles) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("antjax: error:") and "\n" not in err, err
    assert "Traceback" not in err
    for needle in needles:
        assert needle in err, (needle, err)
    return err


def files(path: Path) -> dict[str, bytes]:
    return {str(p.relative_to(path)): p.read_bytes() for p in sorted(path.rglob("*"))
            if p.is_file()}


# --- item 2: a torn metrics.jsonl ----------------------------------------------------------

def test_torn_last_metrics_line_is_skipped_and_cut_with_a_warning_naming_the_file(tmp_path):
    for g in range(3):
        run_folder.append_metrics(tmp_path, {"generation": g, "best_fitness": g / 4}, 0.1)
    path = tmp_path / run_folder.METRICS_FILE
    whole = path.read_text()
    path.write_text(whole + '{"generation": 3, "best_fi')  # a full disk, mid-line
    with pytest.warns(UserWarning, match=f"{path}: its last line is torn"):
        cols = run_folder.read_metrics(tmp_path)
    assert cols["generation"].tolist() == [0, 1, 2]
    assert run_folder.last_generation(tmp_path) == 2
    with pytest.warns(UserWarning, match="torn"):
        run_folder.truncate_metrics(tmp_path, 1)
    assert path.read_text() == "".join(whole.splitlines(keepends=True)[:2])
    path.write_text(whole.replace('"generation": 1', '"generation": 1.5'))  # not the last line
    with pytest.raises(ValueError, match=f"{path}, line 2: not a metrics record"):
        run_folder.read_metrics(tmp_path)


def test_plot_and_resume_get_past_a_torn_last_line(done, tmp_path, capsys):
    folder = copy(done, tmp_path)
    path = folder / run_folder.METRICS_FILE
    before = path.read_text()
    path.write_text(before + '{"generation": 4, "best_fitness": 0.')
    assert cli.main(["plot", str(folder)]) == 0
    assert f"antjax: warning: {path}: its last line is torn" in capsys.readouterr().err
    with pytest.warns(UserWarning, match="torn"):
        runs.resume(folder, 3, progress=None)  # nothing to do, but the log is cut back
    assert path.read_text() == before


def test_plot_of_metrics_without_the_expected_columns_is_one_line(done, tmp_path, capsys):
    folder = copy(done, tmp_path)
    (folder / run_folder.METRICS_FILE).write_text('{"generation": 0, "loss": 1.0}\n')
    assert cli.main(["plot", str(folder)]) == 2
    one_error_line(capsys, "metrics.jsonl lacks the column(s) best_fitness")


# --- item 3: one writer at a time ----------------------------------------------------------

HOLD = ("import sys, time; from antjax.evolve.folder import locked\n"
        "with locked(sys.argv[1], wait=False):\n"
        "    print('held', flush=True); time.sleep(60)\n")


def test_a_second_writer_is_refused_with_one_line_naming_the_holder(done, tmp_path, capsys):
    folder = copy(done, tmp_path)
    before = files(folder)
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(folder)], env=env,
                              stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        assert cli.main(["evolve", "--resume", str(folder), "--generations", "5"]) == 75
        err = capsys.readouterr().err.strip()
        assert err.startswith("antjax: error: run folder") and "\n" not in err
        assert f"in use by pid {holder.pid} on {os.uname().nodename}" in err
        assert "-c" in err  # the holder's command line
        with pytest.raises(run_folder.Busy):
            runs.resume(folder, 5, progress=None)
    finally:
        holder.kill()
        holder.wait()
    assert files(folder) == before
    with run_folder.locked(folder, wait=False), run_folder.locked(folder, wait=False):
        pass  # released when the holder died; re-entrant within a process


def test_cached_evaluations_written_at_once_are_all_kept(tmp_path):
    """The cache is re-read under the lock before it is replaced: an evaluation that another
    process cached while this one was evaluating is kept."""
    def evaluate_while_another_process_caches():
        path = tmp_path / run_folder.EVALUATIONS_FILE
        path.write_text(json.dumps({json.dumps({"n": 2}): {"fitness": 2}}))
        return {"fitness": 1}

    assert run_folder.cached_evaluation(tmp_path, {"n": 1},
                                        evaluate_while_another_process_caches) == {"fitness": 1}
    cache = json.loads((tmp_path / run_folder.EVALUATIONS_FILE).read_text())
    assert sorted(cache) == [json.dumps({"n": 1}), json.dumps({"n": 2})]


# --- item 4: a refused command leaves no trace ---------------------------------------------

@pytest.mark.parametrize("extra, needle", [
    (["--set", "evaluation.batch_size=3"], "evaluation.batch_size"),
    (["--generations", "-1"], "ga.generations"),
    (["--set", "ga.tournament=nan"], "ga.tournament"),
    (["--set", f"seed={2**64}"], "run.seed"),
    (["--set", f"ga.population={10**12}"], "ga.population"),
    (["--set", f"evaluation.scenarios={10**12}"], "evaluation.scenarios"),
])
def test_a_refused_new_run_leaves_nothing(tmp_path, capsys, extra, needle):
    config = tiny_toml(tmp_path)
    out = tmp_path / "out"
    assert cli.main(["evolve", str(config), "--out", str(out), "--no-render", *extra]) == 2
    one_error_line(capsys, needle)
    assert not out.exists() and sorted(p.name for p in tmp_path.iterdir()) == ["tiny.toml"]


def test_memory_refusal_gives_the_figure(capsys, tmp_path):
    config = tiny_toml(tmp_path)
    assert cli.main(["evolve", str(config), "--out", str(tmp_path / "o"),
                     "--set", f"ga.population={10**12}"]) == 2
    err = one_error_line(capsys, "ga.population = 1000000000000", "need at least")
    assert "PiB of memory, more than the" in err  # 2e12 genomes of 44 KiB: ~80 PiB


def test_a_run_that_fails_before_its_first_checkpoint_is_removed(tmp_path, monkeypatch):
    def broken(self, asked):
        raise RuntimeError("out of memory while compiling")

    monkeypatch.setattr(loop.Run, "generation", broken)
    with pytest.raises(RuntimeError):
        runs.start(load_run(None, TINY), tmp_path / "new", 3, progress=None)
    assert not (tmp_path / "new").exists()
    (tmp_path / "empty").mkdir()  # a folder the user made: kept, and empty again
    with pytest.raises(RuntimeError):
        runs.start(load_run(None, TINY), tmp_path / "empty", 3, progress=None)
    assert list((tmp_path / "empty").iterdir()) == []


def test_a_refused_resume_changes_nothing(done, tmp_path, capsys):
    folder = copy(done, tmp_path)
    before = files(folder)
    assert cli.main(["evolve", "--resume", str(folder), "--force", "--set", "ga.population=16",
                     "--generations", "4", "--no-render"]) == 2
    one_error_line(capsys, "--force overrides change the shape")
    assert cli.main(["evolve", "--resume", str(folder), "--generations", "1"]) == 2
    one_error_line(capsys, "--generations 1 is below the 3 generations")
    assert cli.main(["evolve", "--resume", str(folder), "--generations", "-1"]) == 2
    one_error_line(capsys, "ga.generations")
    assert files(folder) == before
    assert int(runs.open_run(folder).load_latest().generation) == 3  # still resumable


def test_a_forced_override_is_written_once_the_checkpoint_restored(done, tmp_path):
    folder = copy(done, tmp_path)
    runs.resume(folder, 3, ["ga.p_crossover=0.5"], force=True, progress=None)
    assert runs.read_config(folder).ga.p_crossover == 0.5


# --- which code made the run (antjax.evolve.code_record) -----------------------------------

def other_code(monkeypatch, **change) -> dict:
    """This process seen as running other code: its provenance record with ``change``."""
    other = provenance.record() | change
    monkeypatch.setattr(provenance, "record", lambda: other)
    return other


def test_a_run_records_the_code_that_made_it(done):
    assert code_record.segments(done) == [{"from_generation": 0, **provenance.record()}]


def test_a_resume_by_other_code_is_refused_and_changes_nothing(done, tmp_path, monkeypatch,
                                                               capsys):
    folder = copy(done, tmp_path)
    before = files(folder)
    numba = provenance.record()["libraries"]["numba"]
    other_code(monkeypatch, libraries=provenance.record()["libraries"] | {"numba": "0.1.0"})
    assert cli.main(["evolve", "--resume", str(folder), "--generations", "4",
                     "--no-render"]) == 2
    one_error_line(capsys, "was evolved by other code", f"numba {numba} → 0.1.0",
                   "code.json", "must not mix code versions", "--force")
    assert files(folder) == before
    assert not run_folder.lock_path(folder).exists()


def test_a_forced_resume_by_other_code_records_from_which_generation(done, tmp_path,
                                                                    monkeypatch):
    folder = copy(done, tmp_path)
    first = code_record.segments(folder)
    other = other_code(monkeypatch, recorded_bits="b" * 64)
    runs.resume(folder, 4, force=True, progress=None)
    assert code_record.segments(folder) == [*first, {"from_generation": 4, **other}]
    runs.resume(folder, 5, progress=None)  # the code of the last generations: not refused
    assert code_record.segments(folder) == [*first, {"from_generation": 4, **other}]


def test_a_folder_without_a_code_record_gets_one_at_its_resume(done, tmp_path):
    folder = copy(done, tmp_path)
    (folder / code_record.CODE_FILE).unlink()
    runs.resume(folder, 3, progress=None)  # nothing left to make: nothing recorded
    assert code_record.segments(folder) == []
    runs.resume(folder, 4, progress=None)
    assert code_record.segments(folder) == [{"from_generation": 4, **provenance.record()}]


def test_a_torn_code_record_is_one_line_naming_it(done, tmp_path, capsys):
    folder = copy(done, tmp_path)
    (folder / code_record.CODE_FILE).write_text('{"segm')
    before = files(folder)
    assert cli.main(["evolve", "--resume", str(folder), "--generations", "4"]) == 2
    one_error_line(capsys, "code.json is not a code record", "remove it")
    assert files(folder) == before


# --- item 5: interrupts --------------------------------------------------------------------

def signal_at_generation(monkeypatch, generation, *signals):
    """Send ``signals`` to this process once ``generation`` has been logged."""
    real = loop.Run.log

    def log(self, metrics, seconds):
        real(self, metrics, seconds)
        if int(metrics["generation"]) == generation:
            for sig in signals:
                os.kill(os.getpid(), sig)

    monkeypatch.setattr(loop.Run, "log", log)


@pytest.mark.parametrize("sig, status", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_saves_then_exits_128_plus_its_number(tmp_path, monkeypatch, sig, status):
    signal_at_generation(monkeypatch, 1, sig)
    out = tmp_path / "out"
    assert cli.main(["evolve", str(tiny_toml(tmp_path, "ga.checkpoint_every=100")), "--out",
                     str(out), "--generations", "6"]) == status
    assert int(runs.open_run(out).load_latest().generation) == 1


def test_a_second_signal_stops_at_once_with_one_line(tmp_path, monkeypatch, capfd):
    signal_at_generation(monkeypatch, 1, signal.SIGINT, signal.SIGINT)
    out = tmp_path / "out"
    assert cli.main(["evolve", str(tiny_toml(tmp_path)), "--out", str(out),
                     "--generations", "6"]) == 130
    err = capfd.readouterr().err
    assert err.splitlines()[-1].startswith("antjax: interrupted: stopped at once")
    assert "Traceback" not in err
    assert int(runs.open_run(out).load_latest().generation) == 0  # generation 0 is kept


def test_ctrl_c_during_start_up_removes_the_new_run(tmp_path, monkeypatch, capsys):
    def interrupted(self, asked):
        raise KeyboardInterrupt

    monkeypatch.setattr(loop.Run, "generation", interrupted)
    out = tmp_path / "out"
    assert cli.main(["evolve", str(tiny_toml(tmp_path)), "--out", str(out)]) == 130
    err = capsys.readouterr().err.strip()
    assert err.startswith("antjax: interrupted") and "\n" not in err
    assert not out.exists()


def test_a_signal_during_generation_0_saves_it(tmp_path, monkeypatch):
    real = loop.Run.generation

    def signalled(self, asked):
        os.kill(os.getpid(), signal.SIGTERM)
        monkeypatch.setattr(loop.Run, "generation", real)
        return real(self, asked)

    monkeypatch.setattr(loop.Run, "generation", signalled)
    out = tmp_path / "out"
    assert cli.main(["evolve", str(tiny_toml(tmp_path)), "--out", str(out)]) == 143
    assert int(runs.open_run(out).load_latest().generation) == 0


def test_ctrl_c_during_the_final_render_is_one_line(tmp_path, monkeypatch, capsys):
    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt

    monkeypatch.setattr(champion, "render_champion", interrupted)
    out = tmp_path / "out"
    assert cli.main(["evolve", str(tiny_toml(tmp_path)), "--out", str(out),
                     "--generations", "1"]) == 130
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("antjax: interrupted") and "Traceback" not in "".join(err)
    assert int(runs.open_run(out).load_latest().generation) == 1


# --- item 6: inputs ------------------------------------------------------------------------

@pytest.mark.parametrize("field", ["world.fov", "tissue.mutation_sigma", "ga.p_crossover",
                                   "evaluation.brigade_ratio", "fixed.mutation_sigma",
                                   "ga.tournament"])
@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_non_finite_floats_are_refused_by_name(field, value):
    with pytest.raises(ValueError, match=rf"^{field} = .* must be a finite number$"):
        load_run(None, [f"{field}={value}"])


def test_non_finite_es_clip_is_refused():
    with pytest.raises(ValueError, match=r"^es.clip = .* must be a finite number"):
        load_run(None, ["es.clip=[nan, 1.0]"])


def test_seeds_beyond_32_bits_are_refused():
    assert load_run(None, [f"seed={2**32 - 1}"]).seed == 2**32 - 1
    with pytest.raises(ValueError, match=r"run.seed = 4294967296 .* \[0, 4294967295\]"):
        load_run(None, [f"seed={2**32}"])


@pytest.mark.parametrize("write, needle", [
    (lambda p: p.write_text("[ga]\npopulation = 8\nworld = 5\n"), "ga.world"),
    (lambda p: p.write_text("world = 5\n"), "[world] must be a table"),
    (lambda p: p.write_bytes(b"\x89PNG\r\n\x1a\n\x00\xff\xfe"), "is not a TOML text file"),
    (lambda p: p.mkdir(), "is a folder, not a TOML config file"),
])
def test_bad_config_files_are_one_line_naming_the_file(tmp_path, capsys, write, needle):
    path = tmp_path / "bad.toml"
    write(path)
    assert cli.main(["evolve", str(path), "--out", str(tmp_path / "out")]) == 2
    err = one_error_line(capsys, needle)
    if "ga.world" not in needle and "[world]" not in needle:
        assert str(path) in err
    assert not (tmp_path / "out").exists()


def test_out_that_is_a_file_is_refused(tmp_path, capsys):
    out = tmp_path / "taken"
    out.write_text("mine")
    assert cli.main(["evolve", str(tiny_toml(tmp_path)), "--out", str(out)]) == 2
    one_error_line(capsys, "is a file, not a folder")
    assert out.read_text() == "mine"


@pytest.mark.parametrize("scenarios, needle", [
    ("-5", "must be an integer >= 1"), ("0", "must be an integer >= 1"),
    (str(10**15), "of memory"),
])
def test_evaluate_scenarios_out_of_range(done, capsys, scenarios, needle):
    assert cli.main(["evaluate", str(done), "--scenarios", scenarios]) == 2
    one_error_line(capsys, "scenarios", needle)


@pytest.mark.parametrize("index", ["-1", "4"])
def test_render_scenario_outside_the_held_out_ones(done, tmp_path, capsys, index):
    assert cli.main(["render", str(done), "--scenario", index,
                     "--out", str(tmp_path / "x.gif")]) == 2
    one_error_line(capsys, f"scenario = {index}", "[0, 3]")
    assert not (tmp_path / "x.gif").exists()


def test_corrupted_fallback_prints_one_warning_line_per_bad_step(done, tmp_path, capsys):
    folder = copy(done, tmp_path)
    for manifest in (folder / run_folder.CHECKPOINTS / "3" / "state").rglob("manifest.ocdbt"):
        manifest.write_bytes(b"x")
    with warnings.catch_warnings():
        assert cli.main(["evaluate", str(folder), "--scenarios", "1"]) == 0
    err = capsys.readouterr().err
    assert "Traceback" not in err and "Event loop is closed" not in err
    warned = [line for line in err.splitlines() if "warning" in line]
    assert len(warned) == 1 and warned[0].startswith("antjax: warning: checkpoint step 3")


# --- issue 28 item 1: never a write through a link ----------------------------------------

def outside_file(tmp_path, name="outside.txt") -> Path:
    path = tmp_path / name
    path.write_text("keep me\n")
    return path


def test_a_lock_file_that_is_a_link_is_refused_and_its_target_kept(done, tmp_path, capsys):
    folder = copy(done, tmp_path)
    target = outside_file(tmp_path)
    run_folder.lock_path(folder).symlink_to(target)
    assert cli.main(["evolve", "--resume", str(folder), "--generations", "4",
                     "--no-render"]) == 2
    one_error_line(capsys, f"lock file {run_folder.lock_path(folder)} is a symbolic link")
    assert target.read_text() == "keep me\n"
    assert int(runs.open_run(folder).load_latest().generation) == 3  # nothing ran


def test_a_lock_file_that_is_a_hard_link_is_refused(tmp_path):
    target = outside_file(tmp_path)
    os.link(target, run_folder.lock_path(tmp_path / "run"))
    with pytest.raises(run_folder.LinkRefused, match="a hard link"), \
            run_folder.locked(tmp_path / "run"):
        pass
    assert target.read_text() == "keep me\n"


def test_a_full_disk_at_the_lock_names_the_lock_file_and_leaves_none(tmp_path, monkeypatch):
    """The holder's line is the first write of every command: on a full disk it fails with
    the lock file's path (``[Errno 28] No space left on device`` alone said nothing), and
    the lock file it created is removed again."""
    def full(*_):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(os, "pwrite", full)
    lock = run_folder.lock_path(tmp_path / "run")
    with pytest.raises(OSError, match=f"No space left on device: '{lock}'"), \
            run_folder.locked(tmp_path / "run"):
        pass
    assert not lock.exists()


@pytest.mark.parametrize("name", [run_folder.METRICS_FILE, run_folder.CHECKPOINTS])
def test_a_linked_log_or_checkpoint_folder_is_refused_by_name(done, tmp_path, capsys, name):
    folder = copy(done, tmp_path)
    moved = tmp_path / f"outside-{name}"
    (folder / name).rename(moved)
    (folder / name).symlink_to(moved)
    before = files(moved) if moved.is_dir() else moved.read_bytes()
    for argv in (["evolve", "--resume", str(folder), "--generations", "4", "--no-render"],
                 ["evaluate", str(folder), "--scenarios", "1"], ["plot", str(folder)]):
        assert cli.main(argv) == 2
        one_error_line(capsys, f"run folder {folder} holds symbolic links ({name})")
    assert (files(moved) if moved.is_dir() else moved.read_bytes()) == before
    assert not run_folder.lock_path(folder).exists()


@pytest.mark.parametrize("argv, name", [(["plot"], run_folder.PLOT_FILE),
                                        (["render"], "episode.gif")])
def test_plot_and_render_never_overwrite_a_linked_output(done, tmp_path, capsys, argv, name):
    folder = copy(done, tmp_path)
    target = outside_file(tmp_path, "outside" + Path(name).suffix)
    (folder / name).symlink_to(target)
    assert cli.main([*argv, str(folder)]) == 2
    one_error_line(capsys, "symbolic links", name)
    assert target.read_text() == "keep me\n"


def test_outputs_replace_a_link_at_their_path_instead_of_writing_through_it(tmp_path):
    target = outside_file(tmp_path)
    out = tmp_path / "out.txt"
    out.symlink_to(target)
    run_folder.replace_text(out, "new\n")
    assert not out.is_symlink() and out.read_text() == "new\n"
    assert target.read_text() == "keep me\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.txt", "outside.txt"]


def test_a_write_that_fails_names_its_file_and_leaves_the_old_one(tmp_path):
    """A plot, a GIF or a JSON whose writer fails on a full disk (matplotlib's and Pillow's
    ``[Errno 28]`` name no file) is one error naming the file; the old file and no
    temporary one are left."""
    out = tmp_path / "fitness.png"
    out.write_text("old")
    with pytest.raises(OSError, match=f"No space left on device: '{out}'"), \
            run_folder.replaced(out) as tmp:
        tmp.write_text("half")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
    assert out.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == [out.name]


def test_the_log_is_never_appended_through_a_link(tmp_path):
    target = outside_file(tmp_path)
    (tmp_path / "run").mkdir()
    (tmp_path / "run" / run_folder.METRICS_FILE).symlink_to(target)
    with pytest.raises(run_folder.LinkRefused, match="metrics.jsonl is a symbolic link"):
        run_folder.append_metrics(tmp_path / "run" / run_folder.METRICS_FILE,
                                  {"generation": 0}, 0.1)
    assert target.read_text() == "keep me\n"


def test_a_refused_resume_leaves_no_lock_file(done, tmp_path, capsys):
    folder = copy(done, tmp_path)
    assert cli.main(["evolve", "--resume", str(folder), "--generations", "1"]) == 2
    one_error_line(capsys, "below the 3 generations")
    assert not run_folder.lock_path(folder).exists()


# --- issue 28 items 2-3: every size bounded before it allocates ----------------------------

HUGE_HELD_OUT = "evaluation.held_out=1000000000000"


def test_a_new_run_whose_held_out_evaluation_cannot_fit_is_refused(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["evolve", str(tiny_toml(tmp_path)), "--out", str(out), "--no-render",
                     "--set", HUGE_HELD_OUT]) == 2
    one_error_line(capsys, "evaluation.held_out = 1000000000000 scenarios need at least")
    assert not out.exists()


@pytest.fixture(scope="module")
def huge_held_out(tmp_path_factory):
    """A run folder written before held_out was bounded: 10**12 held-out scenarios."""
    folder = tmp_path_factory.mktemp("runs") / "huge"
    run = load_run(None, TINY + [HUGE_HELD_OUT])
    folder.mkdir()
    run_folder.write_config(folder, run)
    runs.make_run(folder, run).start(0, progress=None)
    return folder


@pytest.mark.parametrize("argv", [["evaluate"], ["render", "--scenario", str(10**11)],
                                  ["render"]])
def test_held_out_sizes_read_from_a_folder_are_bounded(huge_held_out, capsys, argv):
    assert cli.main([argv[0], str(huge_held_out), *argv[1:]]) == 2
    one_error_line(capsys, "evaluation.held_out = 1000000000000 scenarios need at least")
    assert not (huge_held_out / "episode.gif").exists()


@pytest.mark.parametrize("argv, needle", [
    (["episode", "--p", "2"], "argument --p: 2 is not allowed: must be a number in [0, 1]"),
    (["episode", "--p", "nan"], "argument --p: nan is not allowed"),
    (["episode", "--seed", "-1"], "argument --seed: -1 is not allowed: must be an integer in "
                                  "[0, 4294967295]"),
    (["episode", "--seed", str(2**64)], f"argument --seed: {2**64} is not allowed"),
    (["episode", "--every", "0"], "argument --every: 0 is not allowed: must be an integer >= 1"),
    (["render", "DIR", "--every", "-2"], "argument --every: -2 is not allowed"),
    (["evolve", "C", "--every", "0"], "argument --every: 0 is not allowed"),
    (["evolve", "C", "--generations", "1.5"], "argument --generations: invalid int value"),
    (["evaluate", "DIR", "--scenarios", "x"], "argument --scenarios: invalid int value"),
])
def test_flags_out_of_range_or_of_another_type_are_one_line(tmp_path, monkeypatch, capsys,
                                                           argv, needle):
    monkeypatch.chdir(tmp_path)  # episode's default --out is runs/episode
    assert cli.main(argv) == 2
    one_error_line(capsys, needle)
    assert list(tmp_path.iterdir()) == []


def test_a_step_pruned_under_a_reader_gives_the_next_newest_without_a_warning(
        done, tmp_path, monkeypatch):
    """A writer with checkpoint_every = 1 prunes a step between a reader's listing and its
    read (simulated: the first read removes the step it is about to read)."""
    folder = copy(done, tmp_path)
    real = CheckpointStore._restore
    pruned = []

    def prune_then_read(self, step, like):
        if not pruned:
            pruned.append(step)
            shutil.rmtree(self.directory / str(step))
        return real(self, step, like)

    monkeypatch.setattr(CheckpointStore, "_restore", prune_then_read)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "unreadable or corrupted" warning
        champ = champion.load_champion(folder)
    assert pruned == [3] and champ.generation == 2


def test_a_step_vanishing_while_the_steps_are_listed_is_listed_again(done, tmp_path,
                                                                     monkeypatch):
    folder = copy(done, tmp_path)
    real = ocp.CheckpointManager.reload
    calls = []

    def vanishing(self):
        calls.append(1)
        if len(calls) == 1:
            raise FileNotFoundError("checkpoints/3/_CHECKPOINT_METADATA")
        return real(self)

    monkeypatch.setattr(ocp.CheckpointManager, "reload", vanishing)
    assert champion.load_champion(folder).generation == 3 and len(calls) >= 2


def test_evaluate_of_a_folder_with_only_its_config_creates_nothing(tmp_path, capsys):
    folder = tmp_path / "run"
    folder.mkdir()
    run_folder.write_config(folder, load_run(None, TINY))
    assert cli.main(["evaluate", str(folder)]) == 2
    one_error_line(capsys, "no checkpoints found")
    assert [p.name for p in folder.iterdir()] == [run_folder.CONFIG_FILE]


def test_resume_removes_the_unfinished_steps_a_killed_writer_left(done, tmp_path):
    folder = copy(done, tmp_path)
    leftover = folder / run_folder.CHECKPOINTS / "4.orbax-checkpoint-tmp-1734500000"
    (leftover / "state").mkdir(parents=True)
    champion.load_champion(folder)  # a reader leaves it (it may be a save in flight)
    assert leftover.exists()
    runs.resume(folder, 3, progress=None)
    assert not leftover.exists()


# --- issue 28 item 6: damage reported as what it is ----------------------------------------

@pytest.mark.parametrize("edit, line, got, expected", [
    (lambda lines: lines[:2] + lines[3:], 3, 3, 2),  # a record missing
    (lambda lines: lines[:2] + lines[1:], 3, 1, 2),  # a record duplicated
    (lambda lines: [lines[0], lines[2], lines[1], lines[3]], 2, 2, 1),  # out of order
])
def test_a_log_out_of_sequence_is_one_line_naming_the_line(done, tmp_path, capsys, edit, line,
                                                           got, expected):
    folder = copy(done, tmp_path)
    path = folder / run_folder.METRICS_FILE
    path.write_text("".join(edit(path.read_text().splitlines(keepends=True))))
    before = files(folder)
    for argv in (["plot", str(folder)], ["evolve", "--resume", str(folder), "--generations",
                                         "4", "--no-render"]):
        assert cli.main(argv) == 2
        one_error_line(capsys, f"{path}, line {line}: generation {got} where {expected} was "
                               "expected")
    assert files(folder) == before


def test_a_checkpoint_newer_than_the_log_resumes_from_one_the_log_covers(done, tmp_path):
    """A power cut after the checkpoint of generation 3 but before its metrics line reached
    the disk (possible before the line was fsynced): the resume goes back to step 2 and
    redoes generation 3, so the log has no gap and equals the uninterrupted run's."""
    folder = copy(done, tmp_path)
    path = folder / run_folder.METRICS_FILE
    whole = path.read_text()
    lines = whole.splitlines(keepends=True)
    path.write_text("".join(lines[:3]) + lines[3][:10])  # generation 3's line torn
    with pytest.warns(UserWarning, match="checkpoint step 3 .* is newer than the last record"):
        runs.resume(folder, 3, progress=None)
    assert [json.loads(x)["generation"] for x in path.read_text().splitlines()] == [0, 1, 2, 3]
    assert [{k: v for k, v in json.loads(x).items() if k != "seconds"}
            for x in path.read_text().splitlines()] == [
        {k: v for k, v in json.loads(x).items() if k != "seconds"} for x in lines]


def test_an_edited_config_is_refused_by_name_not_blamed_on_the_checkpoints(done, tmp_path,
                                                                          capsys):
    folder = copy(done, tmp_path)
    path = folder / run_folder.CONFIG_FILE
    path.write_text(path.read_text().replace("timesteps = 40", "timesteps = 48"))
    assert cli.main(["evaluate", str(folder), "--scenarios", "1"]) == 2
    one_error_line(capsys, f"{path} is not the config its checkpoints were written with")


def test_a_truncated_config_is_reported_as_such(done, tmp_path, capsys):
    folder = copy(done, tmp_path)
    path = folder / run_folder.CONFIG_FILE
    text = path.read_text()
    path.write_text(text[: text.index(" = ", len(text) // 2) + 3])  # cut in the middle of a line
    assert cli.main(["evolve", "--resume", str(folder), "--no-render"]) == 2
    one_error_line(capsys, f"{path} is truncated")
    path.write_text(text[: text.index("\n", len(text) // 2) + 1])  # cut at a line's end
    assert cli.main(["evaluate", str(folder)]) == 2
    one_error_line(capsys, f"{path} is not the config its checkpoints were written with")


# --- issue 28 item 5: one line for every failure -------------------------------------------

def test_a_second_signal_during_a_checkpoint_save_is_one_line(tmp_path, monkeypatch, capfd):
    """Both signals arrive while orbax's write of generation 2 is in flight."""
    def signalled(where, path):
        calls.append(where)
        if len(calls) == 2:  # the second save: generation 2's
            os.kill(os.getpid(), signal.SIGINT)
            os.kill(os.getpid(), signal.SIGINT)

    calls = []
    monkeypatch.setattr(checkpoint, "fault_point", signalled)
    out = tmp_path / "out"
    assert cli.main(["evolve", str(tiny_toml(tmp_path)), "--out", str(out),
                     "--generations", "6"]) == 130
    err = capfd.readouterr().err
    assert err.splitlines()[-1].startswith("antjax: interrupted: stopped at once")
    assert "Traceback" not in err and "Finalize" not in err
    assert int(runs.open_run(out).load_latest().generation) in (0, 2)


def no_space(*args, **kwargs):
    raise OSError(errno.ENOSPC, "No space left on device")


@pytest.mark.parametrize("where", ["metrics", "checkpoint"])
def test_a_full_disk_is_one_line_and_loses_nothing(done, tmp_path, monkeypatch, capsys, where):
    folder = copy(done, tmp_path)
    before = files(folder)
    if where == "metrics":
        monkeypatch.setattr(run_folder.os, "write", no_space)
    else:
        monkeypatch.setattr(ocp.CheckpointManager, "save", no_space)
    assert cli.main(["evolve", "--resume", str(folder), "--generations", "5",
                     "--no-render"]) == 2
    err = one_error_line(capsys, "No space left on device")
    if where == "checkpoint":
        assert "checkpoint step 4 could not be written" in err
    monkeypatch.undo()
    assert int(runs.open_run(folder).load_latest().generation) == 3
    assert files(folder).keys() >= before.keys() - {run_folder.METRICS_FILE}


def test_ctrl_c_while_the_command_line_imports_is_one_line_once_they_are_done(monkeypatch,
                                                                             capsys):
    monkeypatch.setattr(startup, "is_command_line", lambda: True)
    monkeypatch.setattr(startup, "_PENDING", [])
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        startup.defer_interrupts()
        os.kill(os.getpid(), signal.SIGINT)  # no KeyboardInterrupt in the middle of an import
        with pytest.raises(SystemExit) as done:
            startup.started()
        assert done.value.code == 130
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, previous)
    assert capsys.readouterr().err == "antjax: interrupted while starting\n"


def test_the_command_line_is_told_from_other_programs(monkeypatch):
    for orig, argv0, cli_ in ([["python", "-m", "antjax", "plot"], "-m", True],
                              [["/venv/bin/antjax", "plot"], "/venv/bin/antjax", True],
                              [["python", "-m", "antjax.experiments.fig8"], "-m", False],
                              [["python", "-m", "pytest"], "-m", False]):
        monkeypatch.setattr(sys, "orig_argv", orig)
        monkeypatch.setattr(sys, "argv", [argv0])
        assert startup.is_command_line() is cli_, orig
