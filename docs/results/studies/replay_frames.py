"""A run champion replayed to the bit, and a strip of frames of its walk, for the results pages.

    python docs/results/studies/replay_frames.py RUN_DIR OUT.png [--env E] [--frames 5]

Runs `python -m devcomp.replay RUN_DIR --env E` into a temporary directory (it re-simulates every
simulation of the champion and exits 1 unless each equals its record to the bit), prints what it
printed, and puts evenly spaced frames of its animation side by side in OUT.png, with the
trajectories figure beside it as OUT-trajectories.png. A MuJoCo task renders headless
(MUJOCO_GL=egl, docs/tasks.md).
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from PIL import Image


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("run_dir", type=Path)
    p.add_argument("out", type=Path)
    p.add_argument("--env", default=None, help="the environment index to animate (default: the first)")
    p.add_argument("--frames", type=int, default=5)
    args = p.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        command = [sys.executable, "-m", "devcomp.replay", str(args.run_dir), "--out", tmp]
        if args.env is not None:
            command += ["--animate", args.env]
        env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
        done = subprocess.run(command, capture_output=True, text=True, env=env)
        sys.stdout.write(done.stdout)
        sys.stderr.write(done.stderr)
        if done.returncode != 0:
            sys.exit(done.returncode)  # not reproduced to the bit, or not replayable: nothing drawn
        (gif,) = Path(tmp).glob("walk-*.gif")
        with Image.open(gif) as animation:
            n = animation.n_frames
            picks = sorted({round(k * (n - 1) / (args.frames - 1)) for k in range(args.frames)})
            frames = []
            for k in picks:
                animation.seek(k)
                frames.append(animation.convert("RGB"))
        width, height = frames[0].size
        strip = Image.new("RGB", (width * len(frames), height), "white")
        for k, frame in enumerate(frames):
            strip.paste(frame, (k * width, 0))
        args.out.parent.mkdir(parents=True, exist_ok=True)
        strip.save(args.out, optimize=True)
        shutil.copyfile(Path(tmp) / "trajectories.png", args.out.with_name(args.out.stem + "-trajectories.png"))
    print(f"wrote {args.out} ({len(frames)} frames of {gif.name}) and its trajectories")


if __name__ == "__main__":
    main()
