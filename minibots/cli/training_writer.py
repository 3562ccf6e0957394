"""How `minibots train` writes its run directory: started or resumed under the directory's
lock, checkpointed, and what the directory keeps when the training stops or fails."""

from __future__ import annotations

import shutil
from pathlib import Path

from .. import rundir
from ..errors import MinibotsError


class TrainingWriter:
    """The run directory of one training, from its start (or resume) to its release."""

    def __init__(self, out: Path):
        self.out = Path(out)
        self.lock = None
        self.state = None
        self.backend = None                  # training.driver.Backend of the config
        self.created = False                 # this process made the directory
        self.checkpointed: int | None = None  # the episodes of the checkpoint on disk

    def start(self, config: Path, overrides: list[str], runs: list[int] | None,
              overwrite: bool) -> None:
        """Check everything that can be checked, then create the directory, locked."""
        from ..config import load_config
        from ..training import check_backend, start_state

        state = start_state(load_config(config, overrides), runs)
        self.backend = check_backend(state.config)
        self.lock = rundir.start_run(self.out, state, overwrite)
        self.state, self.created = state, True

    def resume(self) -> None:
        """Lock the directory, then load and check its checkpoint."""
        from ..training import check_backend

        self.lock = rundir.lock_run(self.out)
        state = rundir.load_checkpoint(self.out)
        self.backend = check_backend(state.config)
        rundir.check_space(self.out, state.q.nbytes)
        self.state, self.checkpointed = state, state.episodes_done

    def plan(self) -> list[str]:
        """What the training will do, said before it starts: its budget (an empty config
        trains the paper's), and that the kernels compile first if they are not cached."""
        from ..doctor import ENTRY_POINTS, cache_state

        c, state = self.state.config, self.state
        runs = len(state.runs)
        done = (f", from episode {state.episodes_done:,}" if state.episodes_done else "")
        lines = [f"train: scenario {c.scenario.name}, {c.algorithm} Q, {runs} run"
                 f"{'s' if runs > 1 else ''} x {c.train.episodes:,} episodes{done}, then "
                 f"{c.eval.episodes:,} test episodes per run, into {self.out}"]
        if self.backend.precompiled and len(cache_state()[1]) < len(ENTRY_POINTS):
            lines.append("train: compiling the kernels first (once after installing, about "
                         "40 s)")
        return lines

    def train(self, progress):
        """Train (or finish training and test) with checkpoints into the directory."""
        from ..training import train

        result = train(self.state.config, progress=progress, resume=self.state,
                       checkpoint=self._checkpoint, backend=self.backend)
        if result.interrupted:   # a stop during the final test writes no checkpoint
            rundir.set_status(self.out, "interrupted")
        return result

    def _checkpoint(self, result) -> None:
        rundir.write_checkpoint(self.out, result)
        self.checkpointed = result.episodes_done

    def kept(self, failed: bool = False) -> str | None:
        """What the directory keeps, and how to go on; None if nothing was written yet.
        After a failure a directory without a checkpoint is removed, and one with a
        checkpoint is marked interrupted (if the disk still lets it)."""
        if self.checkpointed is not None:
            total = self.state.config.train.episodes
            whole = self.checkpointed == total
            what = ("the whole training" if whole else
                    f"the checkpoint after {self.checkpointed:,} of {total:,} episodes")
            then = " (it runs only the final test)" if whole else ""
            if failed:
                try:
                    rundir.set_status(self.out, "interrupted")
                except (OSError, MinibotsError):
                    pass   # the summary may stay 'running': --resume reads the checkpoint
            return (f"{self.out} keeps {what}; resume with: minibots train --resume "
                    f"{self.out}{then}")
        if not self.created:
            return None
        if failed:
            shutil.rmtree(self.out, ignore_errors=True)
            return f"nothing was kept ({self.out} is removed)"
        return (f"{self.out} has no checkpoint yet; start again with --overwrite")

    def release(self) -> None:
        """Release the directory's lock (if held)."""
        if self.lock is not None:
            self.lock.release()
