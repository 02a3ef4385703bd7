"""Simulations a study has already run, looked up before running them again.

A simulation's result is a pure function of what it is given: the task and its environment, the
simulator settings, and the weights it reads (base, target and, on the timed schedule, the
onsets). Runs of one seed draw the same genomes wherever their draws coincide, and for random
search they always do: random search at E = 3 evaluates every genome random search at E = 4 does,
in three of its four environments (the quadruped's light of environment e is where it is at any
E), and every treatment of one genome shape starts from the same generation 0. So each run of a
study appends what it simulated to `simcache/seed<S>/<run>.bin` in the study directory and, before
simulating, looks up what the runs of its seed have written, those still running included.

A hit gives the bits the simulation would: the key covers every input, and one hit in
`VERIFY_EVERY` (chosen by key, so the same ones every time) is simulated again and compared; a
difference stops the run naming the cache file. A run's files do not depend on the cache (its
`simulations` column counts what the run asked for, as without it); the study log says how many
came from it. The cache is local (git-ignored), and deleting it only makes runs slower.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import os
from pathlib import Path

import numpy as np

from ..sim import BatchResult, SimConfig
from ..tasks import Task

FOLDER = "simcache"
VERIFY_EVERY = 1000
#: one record: the simulation's key, its fitness and fault, and a check of the three, so that a
#: record torn by a crash (or any damage) is dropped, never believed
RECORD = np.dtype([("key", "V16"), ("fitness", "<f8"), ("fault", "u1"), ("check", "V7")])


class CacheMismatch(RuntimeError):
    """A cached result differed from the simulation run again: the cache is not to be trusted."""


def _check(key: bytes, fitness: np.float64, fault: np.uint8) -> bytes:
    return hashlib.blake2b(key + fitness.tobytes() + fault.tobytes(), digest_size=7).digest()


class SimCache:
    """The simulation cache of one run of a study (`run` at E = `envs` of `task`, its seed's
    folder `folder`); `evaluator(inner)` is `inner` with the cache in front."""

    def __init__(self, folder, run: str, task: Task, envs: int, verify_every: int = VERIFY_EVERY):
        self.folder = Path(folder)
        self.own = self.folder / f"{run}.bin"
        self.verify_every = verify_every
        self.world = f"devcomp-simcache-1\0{task.name}\0{task.world_key(envs)}\0".encode()
        self.known: dict[bytes, tuple[float, bool]] = {}
        self.read_to: dict[Path, int] = {}
        self.hits = 0  # simulations answered from the cache and not run (those verified were run)
        self.dropped = 0  # damaged records skipped
        self._trim()

    def evaluator(self, inner):
        return functools.partial(self.evaluate, inner)

    def evaluate(self, inner, bases, targets, env, config: SimConfig, threads=None, **extra) -> BatchResult:
        bases, targets = np.ascontiguousarray(bases, float), np.ascontiguousarray(targets, float)
        env = np.broadcast_to(np.asarray(env, np.int32), (len(bases),))
        timings = extra.get("timings")
        keys = self._keys(bases, targets, env, config, timings)
        self._read()
        known = [self.known.get(k) for k in keys]
        hit = np.array([k is not None for k in known], dtype=bool)
        verify = hit & np.array([int.from_bytes(k[:4], "little") % self.verify_every == 0 for k in keys], dtype=bool)
        run = ~hit | verify
        fitness = np.array([np.nan if k is None else k[0] for k in known], dtype=float)
        faults = np.array([k is not None and k[1] for k in known], dtype=bool)
        if run.any():
            more = {"timings": np.asarray(timings)[run]} if timings is not None else {}
            got_fitness, got_faults = (
                np.asarray(a) for a in inner(bases[run], targets[run], env[run], config=config, threads=threads, **more)
            )
            rows = np.flatnonzero(run)
            checked = verify[rows]
            if checked.any():
                same = (got_fitness[checked].view(np.int64) == fitness[rows[checked]].view(np.int64)) & (
                    got_faults[checked] == faults[rows[checked]]
                )
                if not same.all():
                    raise CacheMismatch(
                        f"{self.folder}: a cached simulation differs from the same simulation run again; "
                        f"delete {self.folder} (the cache only saves time) and report this"
                    )
            fitness[rows], faults[rows] = got_fitness, got_faults
            self._write([keys[i] for i in rows[~checked]], got_fitness[~checked], got_faults[~checked])
        self.hits += int((hit & ~verify).sum())
        return BatchResult(fitness, faults)

    def _keys(self, bases, targets, env, config: SimConfig, timings) -> list[bytes]:
        # every input of a simulation: the settings (each field's repr is exact), the shape and
        # the bytes of the weights it reads
        head = self.world + repr(sorted(dataclasses.asdict(config).items())).encode() + repr(bases.shape[1:]).encode()
        t = None if timings is None else np.ascontiguousarray(timings, float)
        keys = []
        for i in range(len(bases)):
            h = hashlib.blake2b(head, digest_size=16)
            h.update(env[i].tobytes())
            h.update(bases[i].tobytes())
            h.update(targets[i].tobytes())
            if t is not None:
                h.update(t[i].tobytes())
            keys.append(h.digest())
        return keys

    def _read(self) -> None:
        """What the seed's runs have appended since the last look (whole records whose check holds)."""
        if not self.folder.is_dir():
            return
        for path in sorted(self.folder.glob("*.bin")):
            start = self.read_to.get(path, 0)
            try:
                with open(path, "rb") as f:
                    f.seek(start)
                    data = f.read()
            except OSError:
                continue
            whole = len(data) // RECORD.itemsize * RECORD.itemsize
            self.read_to[path] = start + whole
            records = np.frombuffer(data[:whole], dtype=RECORD)
            for r in records:
                key, fitness, fault = bytes(r["key"]), np.float64(r["fitness"]), np.uint8(r["fault"])
                if bytes(r["check"]) != _check(key, fitness, fault) or fault > 1:
                    self.dropped += 1
                    continue
                self.known[key] = (float(fitness), bool(fault))

    def _write(self, keys, fitness, faults) -> None:
        if not keys:
            return
        records = np.zeros(len(keys), dtype=RECORD)
        for i, key in enumerate(keys):
            f, u = np.float64(fitness[i]), np.uint8(faults[i])
            records[i] = (key, f, u, _check(key, f, u))
            self.known[key] = (float(f), bool(u))
        self.folder.mkdir(parents=True, exist_ok=True)
        try:
            with open(self.own, "ab") as out:
                out.write(records.tobytes())
        except OSError:
            return  # a full disk: the run goes on, only slower next time
        # our own records are known already: skip them when the file is read again
        size = self.own.stat().st_size
        if self.read_to.get(self.own, 0) + records.nbytes == size:
            self.read_to[self.own] = size

    def _trim(self) -> None:
        """Cut our own file back to whole records before we append to it: a run killed in the middle
        of a write leaves a torn record at its end, and every record appended after it would be out
        of step and dropped. Only this run writes this file, so cutting it is safe."""
        try:
            size = self.own.stat().st_size
            if size % RECORD.itemsize:
                os.truncate(self.own, size - size % RECORD.itemsize)
        except OSError:
            pass  # no file yet (or an unwritable disk, which `_write` meets too)
