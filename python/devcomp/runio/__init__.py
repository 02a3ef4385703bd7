"""The files of a run directory, one module per kind, behind this facade (`runio.X` names them all).

- `files`: the file names, atomic writes, and the NPZ and JSON encodings;
- `config`: config.json, the run's identity (`RunConfig`, `run_identity`) and its directory's name (`run_name`);
- `checkpoint`: checkpoint.npz and the state of a run it holds (`RunState`);
- `champion`: champion.npz (`Champion`) and champions.npz;
- `tables`: generations.csv;
- `lock`: one writer per run directory (`RunLock`);
- `provenance`: provenance.json, what code on what machine made each attempt (not a result file);
- `errors`: what goes wrong (`RunDirError`, `WriteError`) and the line a command prints about it.

docs/evolution.md lists what each file holds, docs/failures.md what each failure leaves behind.
"""

from .champion import Champion, champion_bytes, champions_bytes, read_champion, read_champions
from .checkpoint import CHECKPOINT_FORMAT, TRAIT_PREFIX, RunState, checkpoint_bytes, read_checkpoint, read_population
from .config import (
    DEFAULT_CHECKPOINT_EVERY,
    RUN_FORMAT,
    RunConfig,
    config_bytes,
    method_names,
    read_config,
    run_identity,
    run_name,
    variant_methods,
    variant_name,
)
from .errors import DamagedFileError, RunDirError, WriteError, describe_os_error, quote, remedy
from .files import (
    CHAMPION,
    CHAMPIONS,
    CHECKPOINT,
    CONFIG,
    LOCK,
    RESULT_FILES,
    TABLE,
    atomic_write,
    atomic_write_with,
    existing_results,
    json_bytes,
    npz_bytes,
    output_dir,
    read_json,
    read_npz,
)
from .lock import RunLock
from .provenance import PROVENANCE, append_attempt, read_provenance
from .tables import csv_bytes, read_csv, read_table

__all__ = [
    "CHAMPION",
    "CHAMPIONS",
    "CHECKPOINT",
    "CHECKPOINT_FORMAT",
    "CONFIG",
    "DEFAULT_CHECKPOINT_EVERY",
    "LOCK",
    "PROVENANCE",
    "RESULT_FILES",
    "RUN_FORMAT",
    "TABLE",
    "TRAIT_PREFIX",
    "Champion",
    "DamagedFileError",
    "RunConfig",
    "RunDirError",
    "RunLock",
    "RunState",
    "WriteError",
    "append_attempt",
    "atomic_write",
    "atomic_write_with",
    "champion_bytes",
    "champions_bytes",
    "checkpoint_bytes",
    "config_bytes",
    "csv_bytes",
    "describe_os_error",
    "existing_results",
    "json_bytes",
    "method_names",
    "npz_bytes",
    "output_dir",
    "quote",
    "read_champion",
    "read_champions",
    "read_checkpoint",
    "read_config",
    "read_csv",
    "read_json",
    "read_npz",
    "read_provenance",
    "read_population",
    "read_table",
    "remedy",
    "run_identity",
    "run_name",
    "variant_methods",
    "variant_name",
]
