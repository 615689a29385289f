"""The evolution loop, one for every algorithm: ask → score → tell, log, checkpoint, resume.

:class:`Run` drives any :class:`antjax.evolve.algorithm.Algorithm` (GA, ES, NEAT) in a run
folder (:mod:`antjax.evolve.folder`): generation 0 is drawn, scored, logged and checkpointed;
every later generation is asked, scored and told, logged as one line of ``metrics.jsonl``,
reported on one progress line, and checkpointed every ``checkpoint_every`` generations, at the
end, and on SIGINT / SIGTERM (the current generation finishes first, generation 0 included;
``on_stop(signum)`` is then called, e.g. to exit 128 + signum; a second signal stops at once
with ``KeyboardInterrupt``). GA and ES compile each of their calls once for the whole run; a
resumed run continues from the newest readable checkpoint and is bit-for-bit the run that was
never interrupted.
"""

from __future__ import annotations

import sys
import time
import warnings
from pathlib import Path

import jax

from antjax.config import RunConfig
from antjax.evolve import folder as run_folder
from antjax.evolve import processes
from antjax.evolve.checkpoint import CheckpointError, GracefulExit


class Stopped(Exception):
    """A run stopped by a signal once its checkpoint was saved (raise it from ``on_stop`` to
    end the command with exit status 128 + signum)."""

    def __init__(self, signum: int):
        super().__init__(f"stopped by signal {signum}")
        self.signum = signum

    @classmethod
    def raise_for(cls, signum: int):
        """An ``on_stop`` callback."""
        raise cls(signum)


class Run:
    """An open run folder: its algorithm, checkpoints and metrics log.

    ``seed`` draws generation 0 (``jax.random.key(seed)``); ``config``, when the run has one,
    is the run's config, whose hash goes into every checkpoint. A folder holding a symbolic
    link is refused (:func:`antjax.evolve.folder.check_no_links`)."""

    def __init__(self, folder: str | Path, algorithm, *, seed: int = 0,
                 checkpoint_every: int = 10, keep_checkpoints: int = 3,
                 config: RunConfig | None = None):
        self.folder, self.algorithm, self.config = Path(folder), algorithm, config
        run_folder.check_no_links(self.folder)
        self.seed, self.checkpoint_every = seed, checkpoint_every
        self.store = algorithm.checkpoints(self.folder / run_folder.CHECKPOINTS,
                                           keep_checkpoints)
        self.calls = algorithm.compiled()
        self.writes = processes.is_writer()  # one of several processes: only process 0 writes

    @property
    def metrics_path(self) -> Path:
        return self.folder / run_folder.METRICS_FILE

    def _config_hash(self) -> dict:
        return {} if self.config is None else {"config_hash": run_folder.config_hash(self.config)}

    def save(self, state) -> None:
        """Checkpoint ``state`` (every process gathers it; the writer saves it)."""
        state = processes.host(state)
        if not self.writes:
            return
        gen = int(state.generation)
        self.store.save(gen, state, {"generation": gen, **self._config_hash(),
                                     "saved_at": time.time(),
                                     "tissue_arithmetic": run_folder.EXACT_TISSUE})

    def load_latest(self, at_most: int | None = None):
        """The newest readable checkpoint's state (of a step ``<= at_most`` when given): a
        clear error when there is none, when the folder's ``config.toml`` is not the config
        its checkpoints were written with (edited since: scoring or continuing them would
        silently use another world), or when it holds grid genes written before SPEC §6.8
        (off the 1/128 grid, so continuing it or scoring its champion with the exact tissue
        would silently change the run)."""
        self._check_config()
        try:
            _, state, meta = self.store.restore_latest(self.algorithm.like(), at_most)
        except CheckpointError as err:
            raise ValueError(str(err)) from None
        if (self.algorithm.controller.grid_genes
                and meta.get("tissue_arithmetic") != run_folder.EXACT_TISSUE):
            raise ValueError(f"checkpoint of {self.folder} predates SPEC §6.8 exact tissue "
                             "arithmetic (genes off the 1/128 grid); start a new run")
        return state

    def _check_config(self) -> None:
        """Refuse a ``config.toml`` whose hash differs from the one in the newest checkpoint
        whose meta reads (the file's, not this run's: a forced resume's overrides are
        written only once its checkpoint is restored)."""
        if not run_folder.is_run(self.folder):
            return
        ours = run_folder.config_hash(run_folder.read_config(self.folder))
        for step in reversed(self.store.steps()):
            meta = self.store.meta(step)
            if meta is None:
                continue
            if meta.get("config_hash", ours) != ours:
                raise ValueError(
                    f"{self.folder / run_folder.CONFIG_FILE} is not the config its checkpoints "
                    "were written with (edited since?): restore the config the run was "
                    "started with, or start a new run")
            return

    def log(self, metrics: dict, seconds: float) -> None:
        if self.writes:
            run_folder.append_metrics(self.metrics_path, metrics, seconds)

    def generation(self, asked):
        """(scored state, metrics) of an asked ``(population, pending state)``."""
        population, pending = asked
        return self.calls.tell(pending, population,
                               self.calls.score(population, pending.scenarios))

    def start(self, generations: int, progress=sys.stderr, on_stop=None):
        """Score the initial population, checkpoint it as generation 0, then evolve."""
        if self.writes:
            run_folder.clear_metrics(self.metrics_path)
        with GracefulExit(progress) as stop:
            t0 = time.perf_counter()
            state, metrics = self.generation(self.calls.ask_init(jax.random.key(self.seed)))
            jax.block_until_ready(state)
            self.log(metrics, time.perf_counter() - t0)
            self.save(state)
            return self._evolve(state, generations, progress, stop, on_stop)

    def restore(self):
        """The state a resume continues from: the newest readable checkpoint that the
        metrics log covers (a checkpoint newer than the log's last record, whose records a
        power cut lost, is passed over with a warning: resuming from it would leave a gap in
        the log), or None when there is no checkpoint yet (nothing is written)."""
        steps = self.store.steps()
        if not steps:
            return None
        state = self.load_latest()
        newest, logged = int(state.generation), run_folder.last_generation(self.metrics_path)
        if newest <= logged:
            return state
        if logged < steps[0]:
            raise ValueError(f"{self.metrics_path} covers none of the checkpoints (it ends "
                             f"at generation {logged}, the oldest is {steps[0]}): restore the "
                             "log, or start the run again")
        warnings.warn(f"checkpoint step {newest} in {self.store.directory} is newer than the "
                      f"last record of {self.metrics_path} (generation {logged}): resuming "
                      "from the newest checkpoint the log covers", stacklevel=2)
        return self.load_latest(at_most=logged)

    def continue_from(self, state, generations: int, progress=sys.stderr, on_stop=None):
        """Continue from :meth:`restore`'s ``state`` until ``generations`` (metrics lines
        past it dropped); from generation 0 when it is None (stopped before its first
        checkpoint: nothing to lose)."""
        if state is None:
            if progress is not None:
                print(f"{self.folder} has no checkpoint yet: starting it from generation 0",
                      file=progress)
            return self.start(generations, progress, on_stop)
        if self.writes:
            run_folder.truncate_metrics(self.metrics_path, int(state.generation))
        return self.evolve(state, generations, progress, on_stop)

    def resume(self, generations: int, progress=sys.stderr, on_stop=None):
        """Continue from the newest readable checkpoint until ``generations``."""
        return self.continue_from(self.restore(), generations, progress, on_stop)

    def evolve(self, state, generations: int, progress=sys.stderr, on_stop=None):
        """Run until ``state.generation == generations``; checkpoint every k and at the end.
        SIGINT / SIGTERM: finish the current generation, save, call ``on_stop``, return."""
        with GracefulExit(progress) as stop:
            return self._evolve(state, generations, progress, stop, on_stop)

    def _evolve(self, state, generations: int, progress, stop: GracefulExit, on_stop):
        every = self.checkpoint_every
        start, t_start = int(state.generation), time.perf_counter()
        state = self.algorithm.place(state)
        while int(state.generation) < generations and not stop.requested:
            t0 = time.perf_counter()
            state, metrics = self.generation(self.calls.ask(state))
            jax.block_until_ready(state)
            seconds = time.perf_counter() - t0
            self.log(metrics, seconds)
            gen = int(state.generation)
            if progress is not None:
                eta = (time.perf_counter() - t_start) / (gen - start) * (generations - gen)
                print(run_folder.progress_line(metrics, generations, seconds, eta),
                      file=progress, flush=True)
            if gen % every == 0 or gen == generations or stop.requested:
                self.save(state)
        if stop.requested:
            if progress is not None:
                print(f"stopped by signal at generation {int(state.generation)}; checkpoint "
                      f"saved, resume with `antjax evolve --resume {self.folder}`",
                      file=progress, flush=True)
            if on_stop is not None:
                on_stop(stop.signum)
        return state
